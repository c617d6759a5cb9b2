//! # gpmds — Gaussian Process Modulated Dynamical Systems
//!
//! (crate docs are written in full with the model; see README.md meanwhile)

#[cfg(feature = "app")]
pub mod app;
pub mod dynamics;
pub mod error;

pub use error::{Error, Result};
