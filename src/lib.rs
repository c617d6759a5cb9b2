//! # gpmds — Gaussian Process Modulated Dynamical Systems
//!
//! (crate docs are written in full with the model; see README.md meanwhile)

#[cfg(feature = "app")]
pub mod app;
pub mod cholesky;
pub mod demo_csv;
pub mod demonstration;
pub mod dynamics;
pub mod error;
pub mod gp;
pub mod guards;
pub mod io;
pub mod kernel;
pub mod lasa;
pub mod mat;
pub mod metrics;
pub mod model;
pub mod modulation;
pub mod recorded;
pub mod selection;
pub mod session;
pub mod spatial;

pub use error::{Error, Result};
