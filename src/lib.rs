//! # gpmds — Gaussian Process Modulated Dynamical Systems
//!
//! (crate docs are written in full with the model; see README.md meanwhile)

pub mod demo_csv;
pub mod dynamics;
pub mod error;
pub mod lasa;
pub mod mat;
pub mod metrics;
pub mod recorded;

pub use error::{Error, Result};
