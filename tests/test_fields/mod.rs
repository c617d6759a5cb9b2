//! Test fields shared by the integration tests.
#![allow(dead_code)]

use gpmds::dynamics::Dynamics;

/// Hopf normal form `r' = r (1 - r^2)`, `theta' = 1` around `c`: an unstable focus at `c` (declared
/// the "attractor") and a stable limit cycle of radius 1.
pub struct Hopf {
    pub c: [f64; 2],
}

impl Dynamics for Hopf {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &self.c
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let (u, v) = (x[0] - self.c[0], x[1] - self.c[1]);
        let g = 1.0 - (u * u + v * v);
        out[0] = u * g - v;
        out[1] = v * g + u;
    }
}

/// `xdot = (-(x - a)(x - a - 1)(x - a - 2) k, -(y - b))` with `k = 1` if `three` else
/// `xdot = ((x - a)(x - a - 1), -(y - b))`: a stable node at `(a, b)` plus a saddle at `(a + 1, b)`
/// (and, with `three`, a stable node at `(a + 2, b)`).
pub struct Extra {
    pub c: [f64; 2],
    pub three: bool,
}

impl Dynamics for Extra {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &self.c
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let u = x[0] - self.c[0];
        out[0] = if self.three { -u * (u - 1.0) * (u - 2.0) } else { u * (u - 1.0) };
        out[1] = -(x[1] - self.c[1]);
    }
}

/// `xdot = x - c`: the declared attractor repels.
pub struct Repeller {
    pub c: [f64; 2],
}

impl Dynamics for Repeller {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &self.c
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        out[0] = x[0] - self.c[0];
        out[1] = x[1] - self.c[1];
    }
}

/// NaN everywhere except at the attractor.
pub struct Broken;

impl Dynamics for Broken {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &[0.0, 0.0]
    }
    fn velocity_into(&self, _x: &[f64], out: &mut [f64]) {
        out[0] = f64::NAN;
        out[1] = 0.0;
    }
}
