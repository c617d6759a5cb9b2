//! # gpmds — Gaussian Process Modulated Dynamical Systems
//!
//! (crate docs are written in full with the model; see README.md meanwhile)

pub mod demonstration;
pub mod dynamics;
pub mod error;
pub mod modulation;

pub use error::{Error, Result};
pub mod cholesky;
pub mod gp;
pub mod guards;
pub mod kernel;
pub mod model;
pub mod selection;
pub mod spatial;
