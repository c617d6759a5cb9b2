//! Native and web entry points of the gpmds app.
fn main() {}
