//! What the interactive app runs around the model, frame by frame, without drawing anything: the
//! examples, the loaded demonstrations and their feeder, jobs spread over frames (live GP
//! hyperparameters, SEDS), the scripted benchmarks, frame timings and the status the app publishes.
//! The egui side (the `gpmds-app` crate in `app/`) draws these and handles input.

pub mod bench;
pub mod bench_script;
pub mod demo_metrics;
pub mod demos;
pub mod examples;
pub mod exit_after;
pub mod frame_parts;
pub mod params_change;
pub mod seds_job;
pub mod status;
