//! What the 3-D view computes from a 3-D model without drawing: trajectories from a set of starts,
//! each marked by whether it passes through the reshaped region, and the influence surface, a level
//! set of the GP's predictive variance on a coarse grid ([`crate::surface`]). Both are rebuilt a bit
//! per frame ([`Scene::update`] with a time budget); the last complete set stays shown meanwhile.
//!
//! Definitions:
//! * a trajectory is **reshaped** if at one of its points the modulation differs from the identity by
//!   more than [`RESHAPED_ANGLE`] of rotation or [`RESHAPED_SPEED`] of speed factor;
//! * the **influence surface** is `{x : var(x) = ALTERED_VARIANCE sigma_f^2}`, with `var` the GP's
//!   latent predictive variance; inside it the GP has data (the dynamics may be altered), outside the
//!   motion is the base's. Nodes beyond the kernel's cut-off radius of every training point take
//!   `var = sigma_f^2` without a solve (exact up to the cut-off's bound).

pub mod camera;
pub mod fig1;

use glam::DVec3;
use serde::Serialize;

use crate::clock;
use crate::dynamics::Dynamics as _;
use crate::error::{Error, Result};
use crate::integrate::{Method, Outcome, RolloutParams, ValidRolloutParams, rollout};
use crate::model::GpMds;
use crate::surface::{TriMesh, VolumeBuild, level_set};

/// Rotation (radians) above which a trajectory point counts as reshaped (3 degrees).
pub const RESHAPED_ANGLE: f64 = 3.0 * std::f64::consts::PI / 180.0;
/// Speed-factor change `|kappa|` above which a trajectory point counts as reshaped.
pub const RESHAPED_SPEED: f64 = 0.05;
/// The influence surface's level, as a fraction of the prior variance `sigma_f^2`.
pub const ALTERED_VARIANCE: f64 = 0.5;
/// Most grid nodes per axis of the variance volume.
pub const MAX_NODES_PER_AXIS: usize = 24;
/// Polyline points closer than this (world units) to the previous kept one are dropped for drawing.
const KEEP_SPACING: f64 = 0.01;

/// One trajectory of the reshaped flow, decimated for drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory3 {
    /// Points in time order (the start first; kept points at least 0.01 apart, and the last).
    pub points: Vec<DVec3>,
    /// Whether it passes through the reshaped region (see the module docs).
    pub reshaped: bool,
    /// How the rollout ended.
    pub outcome: Outcome,
}

/// What [`Scene::update`] reports for the status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SceneStatus {
    /// Trajectories shown.
    pub trajectories: usize,
    /// Of those, reshaped ones.
    pub reshaped: usize,
    /// Of those, ones that reached the attractor.
    pub reached: usize,
    /// Triangles of the shown influence surface.
    pub surface_triangles: usize,
    /// Fraction of the rebuild in progress done (1 when nothing is being rebuilt).
    pub progress: f64,
}

/// The 3-D view in `gpmdsStatus()` (`spatial`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpatialReport {
    /// The camera.
    pub camera: camera::CameraStatus,
    /// Samples offered in the 3-D session.
    pub collected: usize,
    /// Samples in its GP.
    pub selected: usize,
    /// Its strokes.
    pub strokes: usize,
    /// Trajectories and surface shown.
    pub scene: SceneStatus,
    /// Surface triangles drawn last frame (after slicing).
    pub drawn_triangles: usize,
    /// Primitives depth-sorted and painted last frame.
    pub primitives: usize,
    /// The orbit benchmark, when one runs.
    pub orbit_bench: Option<OrbitReport>,
}

/// The orbit benchmark (`?bench=orbit`): frame CPU times while the camera turns around a settled
/// scene of `m` GP points.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct OrbitReport {
    /// GP size of the scene.
    pub m: usize,
    /// Frames measured so far.
    pub frames: usize,
    /// Median frame CPU time (ms).
    pub p50: Option<f32>,
    /// 95th percentile frame CPU time (ms).
    pub p95: Option<f32>,
    /// Largest frame CPU time (ms).
    pub max: Option<f32>,
    /// Longest scene step of a frame while the scene was built after loading (wall ms): what
    /// rebuilding trajectories and surface adds to a frame at most.
    pub build_max: Option<f32>,
    /// After the orbit, one more stroke (a spiral copy) is offered: the GP size then, the longest
    /// scene step of a frame while the scene was rebuilt for it (wall ms), and the frames it took.
    pub stroke_m: usize,
    /// See [`OrbitReport::stroke_m`].
    pub stroke_build_max: Option<f32>,
    /// See [`OrbitReport::stroke_m`].
    pub stroke_frames: usize,
    /// All frames measured.
    pub done: bool,
}

/// A rebuild in progress: trajectories first, then the volume, then its level set.
#[derive(Debug)]
struct Build {
    fingerprint: u64,
    trajectories: Vec<Trajectory3>,
    volume: VolumeBuild,
    /// The level `ALTERED_VARIANCE sigma_f^2`.
    iso: f64,
    /// Wall time of the last rollout (ms), to plan the next.
    last_rollout_ms: f64,
}

/// The 3-D view's derived data for one model (see the module docs). Rebuilt when the caller's
/// fingerprint (model revision plus anything else that changes what is shown) changes.
#[derive(Debug, Default)]
pub struct Scene {
    shown: Option<u64>,
    trajectories: Vec<Trajectory3>,
    mesh: TriMesh,
    mesh_revision: u64,
    build: Option<Build>,
}

/// Settings of the rollouts drawn in the 3-D view: RK4, step 0.03 (a frame's worth of work at
/// M = 500 in the browser), horizon 20, reach ball 0.01.
fn rollout_params() -> Result<ValidRolloutParams> {
    RolloutParams {
        method: Method::Rk4,
        step: 0.03,
        horizon: 20.0,
        max_steps: 1000,
        attractor_radius: 0.01,
        escape_radius: 50.0,
    }
    .check()
}

impl Scene {
    /// The last complete trajectories.
    pub fn trajectories(&self) -> &[Trajectory3] {
        &self.trajectories
    }

    /// The last complete influence surface (empty before the first, or without data).
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Bumped whenever [`Scene::mesh`] changes (for caches of its projections or slices).
    pub fn mesh_revision(&self) -> u64 {
        self.mesh_revision
    }

    /// Whether the shown data belong to `fingerprint` and nothing is being rebuilt.
    pub fn is_current(&self, fingerprint: u64) -> bool {
        self.shown == Some(fingerprint) && self.build.is_none()
    }

    /// Drops everything (a new session).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Advances the rebuild for `model` (3-D) with trajectories from `starts`, the volume over the
    /// box `bounds`, spending about `budget_ms` (at least one trajectory or 16 volume nodes per call,
    /// so it always progresses). A build started for an older fingerprint is finished first, then a
    /// new one starts, so the picture changes in whole steps while the model keeps changing.
    /// Errors: [`Error::DimensionMismatch`] unless the model is 3-D. Cost per trajectory: one
    /// rollout, O(steps * neighbours); per volume node: O(M^2) near data, O(1) beyond the cut-off.
    pub fn update(
        &mut self,
        model: &GpMds,
        fingerprint: u64,
        starts: &[[f64; 3]],
        bounds: ([f64; 3], [f64; 3]),
        budget_ms: f64,
    ) -> Result<SceneStatus> {
        let dim = model.base().dim();
        if dim != 3 {
            return Err(Error::DimensionMismatch { what: "3-D scene model", expected: 3, got: dim });
        }
        let deadline = clock::now_ms() + budget_ms;
        if self.build.is_none() && self.shown != Some(fingerprint) {
            self.build = Some(start_build(model, fingerprint, bounds)?);
        }
        let params = rollout_params()?;
        if let Some(build) = self.build.as_mut() {
            // Predictive: after the first rollout of a call, none starts that would end past the
            // deadline if it took as long as the previous one.
            let mut first = true;
            while build.trajectories.len() < starts.len() {
                let t0 = clock::now_ms();
                if !first && t0 + build.last_rollout_ms > deadline {
                    break;
                }
                let start = starts[build.trajectories.len()];
                build.trajectories.push(trajectory(model, start, &params));
                build.last_rollout_ms = clock::now_ms() - t0;
                first = false;
                if clock::now_ms() >= deadline {
                    break;
                }
            }
            if build.trajectories.len() >= starts.len() {
                let gp = model.gp();
                let prior = gp.params().signal_std.powi(2);
                let mut probe = [0.0; 4];
                while !build.volume.advance(16, |x| variance(model, x, prior, &mut probe))
                    && clock::now_ms() < deadline
                {}
            }
        }
        if let Some(build) =
            self.build.take_if(|b| b.trajectories.len() >= starts.len() && b.volume.progress() >= 1.0)
        {
            let Build { fingerprint: built_for, trajectories, volume, iso, .. } = build;
            self.trajectories = trajectories;
            // Normals of the level set point away from the data, toward high variance.
            self.mesh = volume.finish().map(|v| level_set(&v, iso)).transpose()?.unwrap_or_default();
            self.mesh_revision += 1;
            self.shown = Some(built_for);
        }
        Ok(self.status(starts.len()))
    }

    fn status(&self, starts: usize) -> SceneStatus {
        let progress = self.build.as_ref().map_or(1.0, |b| {
            let done = b.trajectories.len() as f64 / starts.max(1) as f64;
            0.3 * done.min(1.0) + 0.7 * b.volume.progress()
        });
        SceneStatus {
            trajectories: self.trajectories.len(),
            reshaped: self.trajectories.iter().filter(|t| t.reshaped).count(),
            reached: self.trajectories.iter().filter(|t| t.outcome == Outcome::Reached).count(),
            surface_triangles: self.mesh.triangles.len(),
            progress,
        }
    }
}

/// A new build for `model` over `bounds`: grid spacing about half the length scale, between 8 and
/// [`MAX_NODES_PER_AXIS`] nodes per axis.
fn start_build(model: &GpMds, fingerprint: u64, bounds: ([f64; 3], [f64; 3])) -> Result<Build> {
    let gp = model.gp().params();
    let step = 0.5 * gp.length_scale;
    let dims: [usize; 3] = std::array::from_fn(|k| {
        let extent = bounds.1[k] - bounds.0[k];
        ((extent / step).ceil() as usize + 1).clamp(8, MAX_NODES_PER_AXIS)
    });
    let volume = VolumeBuild::new(DVec3::from_array(bounds.0), DVec3::from_array(bounds.1), dims)?;
    let iso = ALTERED_VARIANCE * gp.signal_std.powi(2);
    Ok(Build { fingerprint, trajectories: Vec::new(), volume, iso, last_rollout_ms: 0.0 })
}

/// The GP's latent predictive variance at `x`: `prior` where no training point is within the
/// cut-off radius (the fast local mean finds none), the exact `sigma_f^2 - k^T K^-1 k` otherwise.
fn variance(model: &GpMds, x: DVec3, prior: f64, probe: &mut [f64; 4]) -> f64 {
    let gp = model.gp();
    let x = x.to_array();
    let out = &mut probe[..gp.output_dim().min(4)];
    match gp.local_target_mean_into(&x, out) {
        Ok(weight) if weight > 0.0 => gp.predict(&x).map_or(prior, |p| p.variance),
        _ => prior,
    }
}

/// The rollout of `model` from `start`, decimated, with its reshaped flag.
fn trajectory(model: &GpMds, start: [f64; 3], params: &ValidRolloutParams) -> Trajectory3 {
    let Ok(r) = rollout(model, &start, params) else {
        return Trajectory3 {
            points: vec![DVec3::from_array(start)],
            reshaped: false,
            outcome: Outcome::NonFinite,
        };
    };
    let n = model.modulation().theta_len();
    let mut theta = [0.0; 4];
    let mut reshaped = false;
    let mut points: Vec<DVec3> = Vec::new();
    let count = r.len();
    for (k, p) in r.iter_points().enumerate() {
        if !reshaped && model.theta_at(p, &mut theta[..n]).is_ok() {
            let angle = DVec3::new(theta[0], theta[1], theta[2]).length();
            reshaped = angle > RESHAPED_ANGLE || theta[n - 1].abs() > RESHAPED_SPEED;
        }
        let p = DVec3::new(p[0], p[1], p[2]);
        let far = points.last().is_none_or(|q| q.distance(p) >= KEEP_SPACING);
        if far || k + 1 == count {
            points.push(p);
        }
    }
    Trajectory3 { points, reshaped, outcome: r.outcome() }
}

#[cfg(test)]
mod tests;
