//! # gpmds — Gaussian Process Modulated Dynamical Systems
//!
//! (crate docs are written in full with the model; see README.md meanwhile)

pub mod dynamics;
pub mod error;
pub mod field;
pub mod geometry;
pub mod grid;
pub mod integrate;
pub mod stability;

pub use error::{Error, Result};
