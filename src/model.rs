//! The GP-MDS model: original dynamics, the GP over modulation parameters, selection, guards and budget.
//!
//! `xdot = M(x) f(x)`, `M(x) = g(1 + beta kappa_hat(x)) R(beta theta_hat_rot(x))`, where `theta_hat` is
//! the GP mean (kept inside its targets' envelope as [`ModelSettings::envelope`] asks: by default
//! `kappa_hat` at or above the slowest nearby target's, [`Envelope`]), `beta` the attractor blend and
//! `g` the speed floor of [`crate::guards`].

use std::collections::VecDeque;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::dynamics::{BaseDynamics, Dynamics};
use crate::error::{Error, Result, ensure_finite, ensure_len};
use crate::gp::{GaussianProcess, GpParams, GridMeans};
use crate::guards::GuardParams;
use crate::modulation::Modulation;
use crate::selection::{Decision, Reason, SelectionParams};

mod compact;
mod funnel;
pub use compact::check_tolerance as check_compact_tolerance;
mod params_job;
pub use funnel::{DEFAULT_MAX_DEVIATION, FunnelParams};
pub use params_job::GpParamsJob;

/// Largest theta length (3-D: axis-angle + kappa).
const MAX_THETA: usize = 4;

/// How to make room when the training set is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PruneRule {
    /// Remove the oldest training point within `2 l` of the new sample (new corrections replace old
    /// ones locally); if none is that close, the oldest point overall. O(M D).
    OldestNearby,
    /// Remove the oldest training point (first in, first out). O(1) to choose.
    Oldest,
}

/// A cap on the training-set size M.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Budget {
    /// Largest M (>= 1).
    pub max_points: usize,
    /// What to remove when full.
    pub rule: PruneRule,
}

/// Rejects samples that disagree with the recent samples of their own stroke.
///
/// The candidate's target is compared with the median of the last `window` accepted-or-rejected
/// (non-outlier) targets of the stroke: rejected if its rotation differs by more than `max_angle`
/// (radians) or its `ln(1 + kappa)` by more than `max_log_speed`. Needs 3 earlier targets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutlierParams {
    /// Neighbours considered (>= 3).
    pub window: usize,
    /// Largest rotation difference to the neighbours' median, radians.
    pub max_angle: f64,
    /// Largest difference of `ln(1 + kappa)` to the neighbours' median.
    pub max_log_speed: f64,
}

impl Default for OutlierParams {
    fn default() -> Self {
        Self { window: 5, max_angle: 60f64.to_radians(), max_log_speed: 3f64.ln() }
    }
}

/// How a target's rotation picks one of its equivalent values.
///
/// A 2-D angle `phi` and `phi + 2 k pi` give the same direction, and a 3-D axis-angle vector `r` and
/// `(|r| + 2 k pi) r / |r|` the same rotation, but the GP averages the *numbers*: two nearby targets
/// 3.1 and -3.1 rad (the same direction, almost) average to 0, the opposite one, with a steep ramp
/// between them. The rule decides which representative enters the training set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum AngleBranch {
    /// The principal value (`(-pi, pi]`, 3-D `|r| <= pi`), unless its angle is within
    /// [`BRANCH_OVERLAP`] of pi and the representative on the other side of the seam (`phi -+ 2 pi`,
    /// 3-D the flipped axis) is nearer the *local target mean* at `x`: the kernel-weighted mean of the
    /// training targets near `x` ([`GaussianProcess::local_target_mean_into`]), used when their
    /// weight `sum_i exp(-|x - x_i|^2 / (2 l^2))` is at least [`BRANCH_MIN_WEIGHT`].
    ///
    /// Guarantees: every target's angle is at most `pi + BRANCH_OVERLAP`, so the GP mean, which decays
    /// to 0 beyond the data and is blended to 0 at the attractor, never turns the flow through more
    /// than that on its way back to the base flow (a full turn there makes vortices: measured on LASA
    /// CShape, where an unbounded nearest-neighbour rule put 214 of 217 targets near 2 pi); and
    /// demonstrations that hover about the seam (moving against `f`, as LASA's Leaf_1 and CShape do at
    /// their starts) get targets on one side of it instead of +-pi mixed, which the GP would average to
    /// 0, the opposite direction. A demonstration that really winds past `pi + BRANCH_OVERLAP`
    /// relative to `f` gets a seam there: the topologically forced place where nearby targets differ by
    /// 2 pi. O(neighbours).
    #[default]
    LocalTargets,
    /// The representative nearest the GP's posterior mean at `x` (the rule before issue 11). The mean
    /// decays towards 0 between and beyond the data, so neighbouring targets can end up 2 pi apart.
    NearestPrediction,
    /// Always the principal value. Nearby targets on either side of the seam at pi differ by ~2 pi.
    /// Safe at the data's edge (angles at most pi) but blind to neighbours.
    Principal,
}

/// How far past pi a target's rotation angle may go to stay on its neighbours' branch
/// (see [`AngleBranch::LocalTargets`]). pi / 3 holds the spread of LASA demonstrations about the seam.
pub const BRANCH_OVERLAP: f64 = std::f64::consts::FRAC_PI_3;

/// Least local-target weight (see [`AngleBranch::LocalTargets`]) that makes neighbours choose a
/// target's branch: one training point at 2 l (`exp(-2)`), or several farther away.
pub const BRANCH_MIN_WEIGHT: f64 = 0.135;

/// Newer demonstrations replace conflicting older ones nearby.
///
/// When a sample is accepted, the nearest training point of an *earlier* stroke within
/// `radius * l` of it whose rotation differs from the new target's by more than `min_angle` is
/// removed (one per accepted sample, reported as [`Decision::pruned`]). Without it, two crossing strokes
/// put very different targets a few hundredths of `l` apart, and the nearly interpolating GP
/// (`sigma_n << sigma_f`) answers with ramps and overshoots many radians high around the crossing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConflictParams {
    /// Search radius as a multiple of the length scale `l`, in `(0, 5]`.
    pub radius: f64,
    /// Least rotation difference (radians, in `[0, pi]`) that counts as a conflict.
    pub min_angle: f64,
}

impl Default for ConflictParams {
    /// `radius = 0.5` (half a length scale), `min_angle = 60 degrees`.
    fn default() -> Self {
        Self { radius: 0.5, min_angle: 60f64.to_radians() }
    }
}

/// Which parts of the GP's mean the model keeps inside the *target envelope*
/// ([`GaussianProcess::target_envelope_into`]) before the guards.
///
/// The GP is nearly interpolating (`sigma_n << sigma_f`); where neighbouring targets differ a lot
/// (a demonstration that speeds up from a slow start, funnel rows beside it, strokes side by side with
/// different speeds) its weights grow large with alternating signs, and beyond the data their tails no
/// longer cancel: the mean overshoots every target nearby. For `kappa` that means slow-downs the data
/// never asked for: on LASA over SEDS the displaced starts that stall or run too slowly end where the
/// raw `kappa` mean is -0.6 to -5 (the speed floor then holds the flow at 0.1 of SEDS's) while the
/// targets near them average -0.15 to +1.6 (EVALUATION.md, "Speed overshoot beyond the data").
/// Clamping a component to `[lo(x), hi(x)]` keeps the prediction between the base (0) and the
/// strongest nearby target, discounted by its kernel correlation with `x`: on the data it changes
/// nothing the targets ask for, far from it the modulation still decays to the identity.
///
/// The default, [`Envelope::SlowDown`], bounds only what stalls a flow: `1 + kappa(x) >= 1 + lo(x)`,
/// i.e. the speed factor is never below the slowest nearby target's, discounted towards 1 (the
/// base's speed) with the kernel correlation. With every nearby target a speed-up the reshaped flow
/// is never slower than the base; in direction-only mode (`kappa = 0` targets) it changes nothing.
/// Chosen on all 30 LASA shapes against `Speed` and `Full` (EVALUATION.md, "Speed overshoot beyond
/// the data"): over SEDS it takes the displaced starts from 97.7% to 99.8% (speed-learning), and no
/// target count of the main or held-out protocol goes down. Sessions saved before it existed load
/// with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Envelope {
    /// The GP mean as it is (the seed's model).
    Off,
    /// `kappa` kept at or above the envelope's lower end `lo(x)`: no slow-down beyond what the data
    /// nearby asks for; speed-ups and the rotation unchanged. The default.
    #[default]
    SlowDown,
    /// `kappa` (the speed factor `1 + kappa`) clamped to its envelope; the rotation unchanged.
    Speed,
    /// Every component clamped to its envelope (2-D: `phi` and `kappa`; 3-D: each axis-angle
    /// component and `kappa`).
    Full,
}

/// Everything configurable about a model. Validate with [`ModelSettings::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModelSettings {
    /// GP hyperparameters.
    pub gp: GpParams,
    /// Selection thresholds.
    pub selection: SelectionParams,
    /// Stability guards.
    pub guards: GuardParams,
    /// Optional training-set cap.
    pub budget: Option<Budget>,
    /// Optional outlier rejection.
    pub outliers: Option<OutlierParams>,
    /// Velocities below this norm cannot define a rotation (world units / s).
    pub min_speed: f64,
    /// Samples slower than `rest_ratio |f(x)|` are *at rest* and carry no information (see
    /// [`crate::selection`]); 0 switches the rule off. In `[0, 1)`.
    #[serde(default = "default_rest_ratio")]
    pub rest_ratio: f64,
    /// Samples slower than `stroke_rest_ratio v` are at rest too, where `v` is the stroke's reference
    /// speed when the caller knows it ([`GpMds::set_stroke_speed`]: a recorded demonstration's median
    /// speed); 0 switches this part off. In `[0, 1)`. Sessions saved before it existed load with
    /// [`DEFAULT_STROKE_REST_RATIO`].
    #[serde(default = "default_stroke_rest_ratio")]
    pub stroke_rest_ratio: f64,
    /// A stroke's first samples, until one moves at `start_rest_ratio v` or faster (`v` the stroke's
    /// reference speed, as for `stroke_rest_ratio`), are at rest too: the acceleration from rest at the
    /// start of a recorded correction, where the pen turns before it settles on its path. 0 (the
    /// default) switches the rule off; no reference speed, no rule. In `[0, 1]`. The held-out protocol
    /// of `gpmds-eval` uses 0.8 (EVALUATION.md, "Held-out: the start of a correction").
    #[serde(default)]
    pub start_rest_ratio: f64,
    /// Which representative of a target's rotation enters the training set.
    #[serde(default)]
    pub branch: AngleBranch,
    /// Optional replacement of conflicting older points by newer strokes (off by default: it helps
    /// over the linear base on LASA and on crossing strokes, but hurts over SEDS; EVALUATION.md).
    #[serde(default)]
    pub conflicts: Option<ConflictParams>,
    /// Optional funnel: virtual samples beside each demonstrated one that make demonstrations attract
    /// their neighbourhood ([`FunnelParams`]). Sessions saved before it existed load without it.
    #[serde(default)]
    pub funnel: Option<FunnelParams>,
    /// Which components of the GP mean stay inside the target envelope ([`Envelope`]; default
    /// [`Envelope::SlowDown`]). Sessions saved before it existed load with the default.
    #[serde(default)]
    pub envelope: Envelope,
}

/// The default [`ModelSettings::rest_ratio`] (sessions saved before it existed load with it).
pub const DEFAULT_REST_RATIO: f64 = 0.2;

fn default_rest_ratio() -> f64 {
    DEFAULT_REST_RATIO
}

/// The default [`ModelSettings::stroke_rest_ratio`]: 0.4 of the stroke's median speed. A recorded
/// demonstration's start (the pen setting off, often after a short hook the other way) is slow against
/// the stroke but not always against the base (a SEDS base is slow there too). Chosen on all 30 LASA
/// shapes with the funnel's deviation bound, against 0.2 (the rule before; EVALUATION.md,
/// "Held-out: where the funnel's rows hurt"); 0.4 against the base as well cost the linear base
/// fidelity at slow parts.
pub const DEFAULT_STROKE_REST_RATIO: f64 = 0.4;

fn default_stroke_rest_ratio() -> f64 {
    DEFAULT_STROKE_REST_RATIO
}

impl Default for ModelSettings {
    fn default() -> Self {
        Self {
            gp: GpParams { length_scale: 0.1, signal_std: 1.0, noise_std: 0.05 },
            selection: SelectionParams::default(),
            guards: GuardParams::default(),
            budget: None,
            outliers: None,
            min_speed: 1e-6,
            rest_ratio: DEFAULT_REST_RATIO,
            stroke_rest_ratio: DEFAULT_STROKE_REST_RATIO,
            start_rest_ratio: 0.0,
            branch: AngleBranch::LocalTargets,
            conflicts: None,
            funnel: None,
            envelope: Envelope::SlowDown,
        }
    }
}

impl ModelSettings {
    /// Validates every part.
    pub fn check(self) -> Result<Self> {
        self.gp.check()?;
        self.selection.check()?;
        self.guards.check()?;
        if let Some(b) = self.budget
            && (b.max_points == 0 || b.max_points > 1_000_000)
        {
            return Err(Error::OutOfRange {
                what: "max_points",
                value: b.max_points as f64,
                allowed: "1..=1e6",
            });
        }
        if let Some(o) = self.outliers
            && (o.window < 3
                || o.window > 1000
                || o.max_angle.is_nan()
                || o.max_angle <= 0.0
                || o.max_log_speed.is_nan()
                || o.max_log_speed <= 0.0)
        {
            return Err(Error::OutOfRange {
                what: "outlier params",
                value: o.window as f64,
                allowed: "window 3..=1000, positive tolerances",
            });
        }
        if !(self.min_speed > 0.0 && self.min_speed.is_finite()) {
            return Err(Error::OutOfRange {
                what: "min_speed",
                value: self.min_speed,
                allowed: "finite and > 0",
            });
        }
        if let Some(c) = self.conflicts
            && !(c.radius > 0.0 && c.radius <= 5.0 && (0.0..=std::f64::consts::PI).contains(&c.min_angle))
        {
            return Err(Error::OutOfRange {
                what: "conflict radius",
                value: c.radius,
                allowed: "radius in (0, 5], min_angle in [0, pi]",
            });
        }
        if let Some(f) = self.funnel {
            f.check()?;
        }
        if !(0.0..1.0).contains(&self.rest_ratio) {
            return Err(Error::OutOfRange {
                what: "rest_ratio",
                value: self.rest_ratio,
                allowed: "0 <= rest_ratio < 1",
            });
        }
        if !(0.0..1.0).contains(&self.stroke_rest_ratio) {
            return Err(Error::OutOfRange {
                what: "stroke_rest_ratio",
                value: self.stroke_rest_ratio,
                allowed: "0 <= stroke_rest_ratio < 1",
            });
        }
        if !(0.0..=1.0).contains(&self.start_rest_ratio) {
            return Err(Error::OutOfRange {
                what: "start_rest_ratio",
                value: self.start_rest_ratio,
                allowed: "0 <= start_rest_ratio <= 1",
            });
        }
        Ok(self)
    }
}

/// Where a GP row came from: its stroke, and whether the funnel made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Origin {
    stroke: u64,
    funnel: bool,
}

/// Modulation fields on a regular 2-D grid (effective, i.e. after the guards).
#[derive(Debug, Clone, PartialEq)]
pub struct ModulationGrid {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Node (0, 0).
    pub origin: [f64; 2],
    /// Spacing.
    pub step: [f64; 2],
    /// Effective rotation angle per node (row-major, `j * nx + i`).
    pub phi: Vec<f64>,
    /// Effective kappa per node.
    pub kappa: Vec<f64>,
    /// GP influence `a(x)^T 1` per node (about 1 on the data, 0 far away).
    pub influence: Vec<f64>,
}

/// A GP-MDS model. Implements [`Dynamics`] with the reshaped flow.
///
/// ```
/// use gpmds::dynamics::{BaseDynamics, Dynamics, LinearDynamics};
/// use gpmds::model::{GpMds, ModelSettings};
/// let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
/// let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
/// // Demonstrate an upward velocity where the base flow points left.
/// let d = model.offer(&[0.5, 0.0], &[0.0, 0.5]).unwrap();
/// assert!(d.accepted);
/// let v = model.velocity(&[0.5, 0.0]);
/// assert!(v[1] > 0.4 && v[0].abs() < 0.1);
/// // Far away the original flow is unchanged.
/// assert_eq!(model.velocity(&[-3.0, 2.0]), vec![3.0, -2.0]);
/// ```
#[derive(Debug, Clone)]
pub struct GpMds {
    base: BaseDynamics,
    settings: ModelSettings,
    modulation: Modulation,
    gp: GaussianProcess,
    /// Insertion sequence number of each GP row (for age-based pruning).
    ages: Vec<u64>,
    next_age: u64,
    /// Where each GP row came from (conflict replacement, the funnel's skip rule), and the current
    /// stroke's number.
    strokes: Vec<Origin>,
    stroke: u64,
    /// Reference speed of the current stroke for the rest rule, when the caller knows it.
    stroke_speed: Option<f64>,
    /// Whether a sample of the current stroke has moved at `start_rest_ratio` times its reference
    /// speed ([`ModelSettings::start_rest_ratio`]): the stroke's start is over.
    stroke_moving: bool,
    /// Recent targets of the current stroke (outlier test).
    recent: VecDeque<[f64; MAX_THETA]>,
    revision: u64,
}

impl GpMds {
    /// A model with no training data over `base` (2-D or 3-D). Settings are checked.
    pub fn new(base: BaseDynamics, settings: ModelSettings) -> Result<Self> {
        let settings = settings.check()?;
        let modulation = Modulation::for_dim(base.dim())?;
        let gp = GaussianProcess::new(base.dim(), modulation.theta_len(), settings.gp)?;
        Ok(Self {
            base,
            settings,
            modulation,
            gp,
            ages: Vec::new(),
            next_age: 0,
            strokes: Vec::new(),
            stroke: 0,
            stroke_speed: None,
            stroke_moving: false,
            recent: VecDeque::new(),
            revision: 0,
        })
    }

    /// The original dynamics.
    pub fn base(&self) -> &BaseDynamics {
        &self.base
    }

    /// Current settings.
    pub fn settings(&self) -> &ModelSettings {
        &self.settings
    }

    /// The underlying GP over theta.
    pub fn gp(&self) -> &GaussianProcess {
        &self.gp
    }

    /// The modulation family (2-D or 3-D).
    pub fn modulation(&self) -> Modulation {
        self.modulation
    }

    /// Number of training points M.
    pub fn len(&self) -> usize {
        self.gp.len()
    }

    /// True without training points.
    pub fn is_empty(&self) -> bool {
        self.gp.is_empty()
    }

    /// A counter that changes whenever the reshaped flow may have changed; cache render data on it.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    fn bump(&mut self) {
        self.revision = self.revision.wrapping_add(1);
    }

    /// Starts a new stroke: clears the outlier test's neighbourhood.
    pub fn begin_stroke(&mut self) {
        self.recent.clear();
        self.stroke += 1;
        self.stroke_speed = None;
        self.stroke_moving = false;
    }

    /// Sets the current stroke's reference speed `v` (for instance the median speed of its samples,
    /// when the whole stroke is known in advance, as for a recorded demonstration): until the next
    /// [`GpMds::begin_stroke`], samples slower than `stroke_rest_ratio v`
    /// ([`ModelSettings::stroke_rest_ratio`]) are at rest as well as those slower than
    /// `rest_ratio |f(x)|`. This catches the rest and the start hook at a demonstration's start where
    /// the base is slow too (a SEDS base fitted to demonstrations that start at rest), and with
    /// [`ModelSettings::start_rest_ratio`] the stroke's acceleration from rest. Live strokes,
    /// whose speed is not known ahead, leave it unset. A non-finite or non-positive `v` unsets it. O(1).
    pub fn set_stroke_speed(&mut self, v: f64) {
        self.stroke_speed = (v.is_finite() && v > 0.0).then_some(v);
    }

    /// Ends a stroke (or any batch of insertions, such as a load): re-solves the GP weights canonically
    /// ([`GaussianProcess::refresh_weights`]), dropping the rank-one drift of the adds. The weights of a
    /// model at rest are thus a bitwise function of its factor, with no trace of how the adds were
    /// grouped: a replay of the same operations, or a reload of a model built by adds, reproduces it bit
    /// for bit, and undoing back to here is one O(M^2) solve. Bumps the revision if it re-solved.
    /// O(M^2 (P + 1) / 2), nothing when already canonical.
    pub fn end_stroke(&mut self) {
        if self.gp.refresh_weights() {
            self.bump();
        }
    }

    /// Whether training row `i` was made by the funnel (not by a demonstrated sample). False out of range.
    pub fn is_funnel_row(&self, i: usize) -> bool {
        self.strokes.get(i).is_some_and(|o| o.funnel)
    }

    /// Training input `i` and its target theta.
    pub fn training_point(&self, i: usize) -> (&[f64], &[f64]) {
        (self.gp.input(i), self.gp.target(i))
    }

    fn distance_to_attractor(&self, x: &[f64]) -> f64 {
        crate::kernel::sq_dist(x, self.base.attractor()).sqrt()
    }

    /// Raw GP mean theta at `x` (no guards) into `theta` (length `theta_len`). O(neighbours).
    fn raw_theta(&self, x: &[f64], theta: &mut [f64]) -> Result<f64> {
        self.gp.predict_mean_into(x, theta)
    }

    /// Effective theta at `x` (GP mean, clamped to the target envelope as
    /// [`ModelSettings::envelope`] asks, then blend and speed floor) into `theta`; returns the
    /// influence. O(neighbours).
    pub fn theta_at(&self, x: &[f64], theta: &mut [f64]) -> Result<f64> {
        ensure_len("state", x, self.base.dim())?;
        let influence = self.raw_theta(x, theta)?;
        self.clamp_to_envelope(x, theta)?;
        self.settings.guards.apply(theta, self.distance_to_attractor(x));
        Ok(influence)
    }

    /// Clamps the components of a GP mean `theta` at `x` that [`ModelSettings::envelope`] names to
    /// their target envelope ([`GaussianProcess::target_envelope_into`]). Nothing for
    /// [`Envelope::Off`]. O(neighbours).
    fn clamp_to_envelope(&self, x: &[f64], theta: &mut [f64]) -> Result<()> {
        let n = theta.len();
        let first = match self.settings.envelope {
            Envelope::Off => return Ok(()),
            // `lo <= 0`: a mean that is no slow-down needs no envelope (the common case away from
            // slow parts of the data, and everywhere beyond its reach).
            Envelope::SlowDown if theta.last().is_none_or(|&kappa| kappa >= 0.0) => return Ok(()),
            Envelope::SlowDown | Envelope::Speed => n.saturating_sub(1),
            Envelope::Full => 0,
        };
        let (mut lo, mut hi) = ([0.0; MAX_THETA], [0.0; MAX_THETA]);
        self.gp.target_envelope_into(x, &mut lo[..n], &mut hi[..n])?;
        if self.settings.envelope == Envelope::SlowDown {
            hi[..n].fill(f64::INFINITY);
        }
        for c in first..n {
            theta[c] = theta[c].clamp(lo[c], hi[c]);
        }
        Ok(())
    }

    /// Offers one demonstrated sample `(x, xdot)`; it enters the GP if the current model predicts it
    /// badly (see [`crate::selection`]). Returns the decision record. Cost: O(neighbours) for the
    /// decision, plus O(M^2) when accepted (O(M^2) more when a conflicting point is replaced or the budget
    /// prunes: at most one removal per call). Errors (wrong length,
    /// non-finite values, numerical failure) leave the model unchanged.
    pub fn offer(&mut self, x: &[f64], xdot: &[f64]) -> Result<Decision> {
        self.check_sample(x, xdot)?;
        self.offer_sample(x, xdot, true)
    }

    /// Errors unless `x` and `xdot` have the state's length and finite values. O(D).
    fn check_sample(&self, x: &[f64], xdot: &[f64]) -> Result<()> {
        let d = self.base.dim();
        ensure_len("state", x, d)?;
        ensure_len("velocity", xdot, d)?;
        ensure_finite("state", x)?;
        ensure_finite("velocity", xdot)
    }

    /// Offers `(x, xdot)` again as a **repair**, after the demonstrations it belongs to were offered: only
    /// when the base alone points within `J2_max` of `xdot` and the reshaped flow `M(x) f(x)` no longer does
    /// (the angle between the vectors), i.e. where rows learnt later from other samples turned the flow
    /// away from a sample the base already reproduced. Such a sample is judged as by
    /// [`GpMds::offer`] (rest rule, branch, J1/J2) but the funnel takes no part: it brings no funnel
    /// rows and displaces none, since a repair restores a direction and does not make the demonstration
    /// attract its neighbourhood. `None` (and nothing
    /// changes) when it is not such a sample, or when `J2` is switched off. The seed judges every sample
    /// once, against the model of its moment; on LASA over SEDS one repair pass over the seven
    /// demonstrations takes e_dot below the base from 26 to 30 of 30 shapes (speed-learning) and from 23
    /// to 30 (direction-only), for about 4% more rows (EVALUATION.md, "A repair pass"). Errors as
    /// [`GpMds::offer`]. Cost O(neighbours), plus O(M^2) when accepted.
    pub fn offer_repair(&mut self, x: &[f64], xdot: &[f64]) -> Result<Option<Decision>> {
        self.check_sample(x, xdot)?;
        let d = self.base.dim();
        let Some(j2_max) = self.settings.selection.j2_max else { return Ok(None) };
        let (mut f, mut reshaped) = ([0.0; 3], [0.0; 3]);
        self.base.velocity_into(x, &mut f[..d]);
        self.velocity_into(x, &mut reshaped[..d]);
        let (Some(base_error), Some(error)) =
            (angle_between(&f[..d], xdot), angle_between(&reshaped[..d], xdot))
        else {
            return Ok(None);
        };
        if base_error > j2_max || error <= j2_max {
            return Ok(None);
        }
        self.offer_sample(x, xdot, false).map(Some)
    }

    /// [`GpMds::offer`] on a checked sample ([`GpMds::check_sample`]), with the funnel's part (its rows,
    /// and the earlier strokes' funnel rows an accepted sample displaces) when `funnel` is set.
    fn offer_sample(&mut self, x: &[f64], xdot: &[f64], funnel: bool) -> Result<Decision> {
        if self.distance_to_attractor(x) <= self.settings.guards.blend_inner {
            return Ok(Decision::rejected(Reason::NearAttractor));
        }
        let n = self.modulation.theta_len();
        let f = self.base.velocity(x);
        let mut target = [0.0; MAX_THETA];
        if self.modulation.theta_from_pair(&f, xdot, self.settings.min_speed, &mut target[..n]).is_err() {
            return Ok(Decision::rejected(Reason::CannotCompare));
        }
        if self.still_starting(xdot) || self.is_at_rest(&f, xdot) {
            return Ok(Decision::rejected(Reason::AtRest));
        }
        if self.settings.selection.direction_only {
            target[n - 1] = 0.0;
        }
        let (j1, j2) = self.judge_errors(x, &mut target[..n])?;
        if self.is_outlier(&target) {
            return Ok(Decision {
                accepted: false,
                j1,
                j2,
                reason: Reason::Outlier,
                pruned: None,
                funnel: 0,
            });
        }
        self.remember(target);
        let reason =
            if self.gp.is_empty() { Reason::FirstPoint } else { self.settings.selection.judge(j1, j2) };
        let mut decision = Decision { accepted: false, j1, j2, reason, pruned: None, funnel: 0 };
        if reason.accepts() {
            let replaced = match self.conflicting_point(x, &target[..n])? {
                Some(i) => Some(i),
                None if funnel => self.displaced_funnel_row(x, &target[..n])?,
                None => None,
            };
            decision.pruned = match replaced {
                Some(i) => {
                    self.remove_point(i)?;
                    Some(i)
                }
                None => self.make_room(x)?,
            };
            self.push_trained(x, &target[..n], false)?;
            decision.accepted = true;
        }
        if decision.accepted && funnel {
            decision.funnel = self.offer_funnel(x, xdot, &target[..n])?;
        }
        Ok(decision)
    }

    /// Whether a demonstrated velocity is too slow, relative to the base velocity `f` there or to the
    /// stroke's reference speed `v`, to tell a direction: `|xdot| < rest_ratio |f|` or
    /// `|xdot| < stroke_rest_ratio v` (neither with a ratio of 0 or no reference speed). O(D).
    fn is_at_rest(&self, f: &[f64], xdot: &[f64]) -> bool {
        let s = &self.settings;
        norm(xdot) < s.rest_ratio * norm(f)
            || norm(xdot) < s.stroke_rest_ratio * self.stroke_speed.unwrap_or(0.0)
    }

    /// Whether `xdot` belongs to the current stroke's start ([`ModelSettings::start_rest_ratio`]):
    /// no sample of the stroke, this one included, has yet moved at `start_rest_ratio v`. Ends the
    /// start at the first that has. False without the rule or a reference speed. O(D).
    fn still_starting(&mut self, xdot: &[f64]) -> bool {
        let (ratio, Some(v)) = (self.settings.start_rest_ratio, self.stroke_speed) else { return false };
        if ratio <= 0.0 || self.stroke_moving {
            return false;
        }
        self.stroke_moving = norm(xdot) >= ratio * v;
        !self.stroke_moving
    }

    /// Moves `target` to its branch ([`ModelSettings::branch`]) and returns its errors `(J1, J2)` against
    /// the GP mean at `x`. O(neighbours).
    fn judge_errors(&self, x: &[f64], target: &mut [f64]) -> Result<(f64, f64)> {
        let n = target.len();
        let mut predicted = [0.0; MAX_THETA];
        self.raw_theta(x, &mut predicted[..n])?;
        self.choose_branch(x, target, &predicted[..n])?;
        self.errors_against(target, &predicted[..n])
    }

    /// The selection's errors `(J1, J2)` of `target` against a prediction `predicted` (both theta, same
    /// branch): `J1 = |kappa - kappa_hat| / (1 + kappa)`, `J2` the rotation distance. O(1).
    fn errors_against(&self, target: &[f64], predicted: &[f64]) -> Result<(f64, f64)> {
        let n = target.len();
        let j1 = (target[n - 1] - predicted[n - 1]).abs() / (1.0 + target[n - 1]);
        Ok((j1, self.modulation.rotation_distance(target, predicted)?))
    }

    /// Offers the funnel's virtual samples beside the accepted sample `(x, xdot)` with target `sample`
    /// ([`ModelSettings::funnel`]); returns how many entered the GP (appended after the sample's row).
    /// A candidate whose target is more than [`FunnelParams::max_deviation`] from `sample` is skipped.
    /// O(M D) for the skip test, plus O(M^2) per row added.
    fn offer_funnel(&mut self, x: &[f64], xdot: &[f64], sample: &[f64]) -> Result<u8> {
        let Some(params) = self.settings.funnel else { return Ok(0) };
        let d = params.offset * self.settings.gp.length_scale;
        let mut candidates = [funnel::Candidate { x: [0.0; 3], xdot: [0.0; 3] }; funnel::MAX_CANDIDATES];
        let count = funnel::candidates(x, xdot, d, params.angle, self.settings.min_speed, &mut candidates);
        let (dim, n) = (self.base.dim(), self.modulation.theta_len());
        let mut added = 0;
        for c in &candidates[..count] {
            let (y, w) = (&c.x[..dim], &c.xdot[..dim]);
            let full = self.settings.budget.is_some_and(|b| self.gp.len() >= b.max_points);
            if full
                || self.distance_to_attractor(y) <= self.settings.guards.blend_inner
                || self.near_other_stroke(y, d)
            {
                continue;
            }
            let f = self.base.velocity(y);
            let mut target = [0.0; MAX_THETA];
            if self.modulation.theta_from_pair(&f, w, self.settings.min_speed, &mut target[..n]).is_err() {
                continue;
            }
            if self.settings.selection.direction_only {
                target[n - 1] = 0.0;
            }
            if self.modulation.rotation_distance(&target[..n], sample)? > params.max_deviation {
                continue; // the base turns away across the offset: the row would spread a large rotation
            }
            let (j1, j2) = self.judge_errors(y, &mut target[..n])?;
            if self.settings.selection.judge(j1, j2).accepts() {
                self.push_trained(y, &target[..n], true)?;
                added += 1;
            }
        }
        Ok(added)
    }

    /// Whether a training point of another stroke lies within `d` of `y`. O(M D).
    fn near_other_stroke(&self, y: &[f64], d: f64) -> bool {
        let d2 = d * d;
        (0..self.gp.len()).any(|i| {
            self.strokes[i].stroke != self.stroke && crate::kernel::sq_dist(y, self.gp.input(i)) <= d2
        })
    }

    /// Moves `target`'s rotation to the representative [`ModelSettings::branch`] asks for; `predicted`
    /// is the GP mean at `x`. O(neighbours).
    fn choose_branch(&self, x: &[f64], target: &mut [f64], predicted: &[f64]) -> Result<()> {
        match self.settings.branch {
            AngleBranch::Principal => Ok(()),
            AngleBranch::NearestPrediction => self.modulation.nearest_representative(target, predicted),
            AngleBranch::LocalTargets => {
                let n = target.len();
                let angle = target[..n - 1].iter().map(|v| v * v).sum::<f64>().sqrt();
                if angle <= std::f64::consts::PI - BRANCH_OVERLAP {
                    return Ok(()); // no representative other than the principal one is allowed
                }
                let mut local = [0.0; MAX_THETA];
                if self.gp.local_target_mean_into(x, &mut local[..n])? >= BRANCH_MIN_WEIGHT {
                    self.modulation.nearest_bounded_representative(target, &local[..n], BRANCH_OVERLAP)?;
                }
                Ok(())
            }
        }
    }

    /// The training point [`ModelSettings::conflicts`] replaces with a new target at `x`, if any.
    /// O(M D).
    fn conflicting_point(&self, x: &[f64], target: &[f64]) -> Result<Option<usize>> {
        let Some(c) = self.settings.conflicts else { return Ok(None) };
        self.nearest_differing_row(x, target, c.radius * self.settings.gp.length_scale, c.min_angle, |_| true)
    }

    /// The funnel row of an earlier stroke that a demonstrated target at `x` displaces, if any: the
    /// nearest within the funnel's offset `d` whose rotation differs from `target` by more than half the
    /// funnel's angle (a later demonstration passing where an earlier one's funnel turned the flow
    /// towards it). O(M D).
    fn displaced_funnel_row(&self, x: &[f64], target: &[f64]) -> Result<Option<usize>> {
        let Some(f) = self.settings.funnel else { return Ok(None) };
        let d = f.offset * self.settings.gp.length_scale;
        self.nearest_differing_row(x, target, d, 0.5 * f.angle, |o| o.funnel)
    }

    /// The row of another stroke nearest `x` within `radius`, passing `keep`, whose rotation differs
    /// from `target` by more than `min_angle`. O(M D).
    fn nearest_differing_row(
        &self,
        x: &[f64],
        target: &[f64],
        radius: f64,
        min_angle: f64,
        keep: impl Fn(Origin) -> bool,
    ) -> Result<Option<usize>> {
        let r2 = radius * radius;
        let mut best: Option<(f64, usize)> = None;
        for i in 0..self.gp.len() {
            let origin = self.strokes[i];
            let d2 = crate::kernel::sq_dist(x, self.gp.input(i));
            if d2 > r2 || origin.stroke == self.stroke || !keep(origin) || best.is_some_and(|(b, _)| b <= d2)
            {
                continue;
            }
            if self.modulation.rotation_distance(target, self.gp.target(i))? > min_angle {
                best = Some((d2, i));
            }
        }
        Ok(best.map(|(_, i)| i))
    }

    /// Appends a training point of the current stroke (a funnel row or not). O(M^2).
    fn push_trained(&mut self, x: &[f64], theta: &[f64], funnel: bool) -> Result<()> {
        self.gp.add_sample(x, theta)?;
        self.ages.push(self.next_age);
        self.strokes.push(Origin { stroke: self.stroke, funnel });
        self.next_age += 1;
        self.bump();
        Ok(())
    }

    fn remember(&mut self, target: [f64; MAX_THETA]) {
        if let Some(o) = self.settings.outliers {
            self.recent.push_back(target);
            while self.recent.len() > o.window {
                self.recent.pop_front();
            }
        }
    }

    fn is_outlier(&self, target: &[f64; MAX_THETA]) -> bool {
        let Some(o) = self.settings.outliers else { return false };
        if self.recent.len() < 3 {
            return false;
        }
        let n = self.modulation.theta_len();
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let log_speed = |t: &[f64; MAX_THETA]| (1.0 + t[n - 1]).max(1e-12).ln();
        let speed_median = median(self.recent.iter().map(log_speed).collect());
        let angle_dev = median(
            self.recent
                .iter()
                .map(|r| self.modulation.rotation_distance(&target[..n], &r[..n]).unwrap_or(0.0))
                .collect(),
        );
        angle_dev > o.max_angle || (log_speed(target) - speed_median).abs() > o.max_log_speed
    }

    /// Applies the budget before an insertion at `x`; returns the removed index.
    fn make_room(&mut self, x: &[f64]) -> Result<Option<usize>> {
        let Some(budget) = self.settings.budget else { return Ok(None) };
        if self.gp.len() < budget.max_points {
            return Ok(None);
        }
        let oldest = |idx: &mut dyn Iterator<Item = usize>| idx.min_by_key(|&i| self.ages[i]);
        let victim = match budget.rule {
            PruneRule::Oldest => oldest(&mut (0..self.gp.len())),
            PruneRule::OldestNearby => {
                let r2 = (2.0 * self.settings.gp.length_scale).powi(2);
                let mut near =
                    (0..self.gp.len()).filter(|&i| crate::kernel::sq_dist(x, self.gp.input(i)) <= r2);
                oldest(&mut near).or_else(|| oldest(&mut (0..self.gp.len())))
            }
        };
        let Some(victim) = victim else { return Ok(None) };
        self.remove_point(victim)?;
        Ok(Some(victim))
    }

    /// Removes training point `i`. O(M^2).
    pub fn remove_point(&mut self, i: usize) -> Result<()> {
        self.gp.remove_sample(i)?;
        self.ages.remove(i);
        self.strokes.remove(i);
        self.bump();
        Ok(())
    }

    /// Keeps the first `len` training points (exact undo of the last insertions; O(M^2) when `len` is the
    /// length at the end of a stroke, see [`GaussianProcess::truncate`]).
    pub fn truncate(&mut self, len: usize) {
        if len < self.gp.len() {
            self.gp.truncate(len);
            self.ages.truncate(len);
            self.strokes.truncate(len);
            self.bump();
        }
    }

    /// Removes all training data.
    pub fn clear(&mut self) {
        self.truncate(0);
        self.recent.clear();
    }

    /// Adds a training point directly, bypassing selection (used when loading a saved model).
    pub fn insert_trained(&mut self, x: &[f64], theta: &[f64]) -> Result<()> {
        self.push_trained(x, theta, false)
    }

    /// Replaces the GP hyperparameters (refactor, O(M^3 / 3)); unchanged on error.
    pub fn set_gp_params(&mut self, params: GpParams) -> Result<()> {
        self.gp.set_params(params)?;
        self.settings.gp = params;
        self.bump();
        Ok(())
    }

    /// Replaces the settings that do not need the training data rebuilt (selection, guards, budget,
    /// outliers, min_speed) and the GP params (refactor). Unchanged on error.
    pub fn set_settings(&mut self, settings: ModelSettings) -> Result<()> {
        let settings = settings.check()?;
        if settings.gp != self.settings.gp {
            self.gp.set_params(settings.gp)?;
        }
        self.settings = settings;
        self.bump();
        Ok(())
    }

    /// Effective modulation on a grid (2-D only), via the GP's separable grid path.
    /// O(M w^2) + O(nx ny); see [`GaussianProcess::grid_means`].
    pub fn modulation_grid(
        &self,
        origin: [f64; 2],
        step: [f64; 2],
        nx: usize,
        ny: usize,
    ) -> Result<ModulationGrid> {
        self.modulation_from_means(&self.gp.grid_means(origin, step, nx, ny)?)
    }

    /// Effective modulation from this model's GP means on a grid (from [`GaussianProcess::grid_means`],
    /// possibly kept current by [`GridMeans::add_rank_one`]): the target envelope
    /// ([`ModelSettings::envelope`]) and the stability guards applied per node, as [`GpMds::theta_at`]
    /// does. Errors: [`Error::DimensionMismatch`] unless the means have the 2-D model's three columns.
    /// O(nx ny) plus, with the default envelope, [`GaussianProcess::grid_envelope_low`]'s cost
    /// (O(nx ny neighbours) with `Speed` or `Full`).
    pub fn modulation_from_means(&self, means: &GridMeans) -> Result<ModulationGrid> {
        self.modulation_from_means_and_low(means, None)
    }

    /// [`GpMds::modulation_from_means`] with kappa's envelope lower end on the same grid already at hand
    /// (`low`, from [`GaussianProcess::grid_envelope_low`] or kept by
    /// [`crate::render::live_means::LiveMeans`]); used for [`Envelope::SlowDown`] when it has the
    /// grid's length, else computed. O(nx ny) with it.
    pub fn modulation_from_means_and_low(
        &self,
        means: &GridMeans,
        low: Option<&[f64]>,
    ) -> Result<ModulationGrid> {
        let GridMeans { nx, ny, origin, step, .. } = *means;
        let [phi_raw, kappa_raw, influence] = <[Vec<f64>; 3]>::try_from(means.columns.clone())
            .map_err(|c| Error::DimensionMismatch { what: "grid columns", expected: 3, got: c.len() })?;
        let mut phi = phi_raw;
        let mut kappa = kappa_raw;
        // The default envelope's lower end in one pass over the slow-down rows (the per-node path of
        // `theta_at` would cost O(neighbours) per node: 30-90 ms on a 200 x 200 grid of a LASA shape).
        let computed;
        let low = match (self.settings.envelope, low) {
            (Envelope::SlowDown, Some(low)) if low.len() == nx * ny => Some(low),
            (Envelope::SlowDown, _) => {
                computed = self.gp.grid_envelope_low(1, origin, step, nx, ny)?;
                Some(computed.as_slice())
            }
            _ => None,
        };
        let attractor = DVec2::from_slice(self.base.attractor());
        let (origin_v, step_v) = (DVec2::from(origin), DVec2::from(step));
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                let x = origin_v + DVec2::new(i as f64, j as f64) * step_v;
                let r = x.distance(attractor);
                let mut theta = [phi[k], kappa[k]];
                match &low {
                    Some(low) => theta[1] = theta[1].max(low[k]),
                    None => self.clamp_to_envelope(&x.to_array(), &mut theta)?,
                }
                self.settings.guards.apply(&mut theta, r);
                phi[k] = theta[0];
                kappa[k] = theta[1];
            }
        }
        Ok(ModulationGrid { nx, ny, origin, step, phi, kappa, influence })
    }

    /// Replaces the original dynamics (same dimension), re-deriving nothing: callers that want the
    /// training targets recomputed against the new base replay their demonstrations (see
    /// [`crate::session::Session`]).
    pub fn with_base(&self, base: BaseDynamics) -> Result<Self> {
        GpMds::new(base, self.settings)
    }
}

/// Euclidean norm. O(D).
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

impl Dynamics for GpMds {
    fn dim(&self) -> usize {
        self.base.dim()
    }

    fn attractor(&self) -> &[f64] {
        self.base.attractor()
    }

    /// `M(x) f(x)`. O(neighbours) per call; a non-finite `x` yields the base velocity there.
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        let n = self.modulation.theta_len();
        let mut f = [0.0; 3];
        let d = self.base.dim();
        self.base.velocity_into(x, &mut f[..d]);
        let mut theta = [0.0; MAX_THETA];
        if self.theta_at(x, &mut theta[..n]).is_err()
            || self.modulation.modulate_into(&theta[..n], &f[..d], out).is_err()
        {
            out.copy_from_slice(&f[..d]);
        }
    }
}

/// The angle between two vectors of the same length, in `[0, pi]`; `None` when either is zero or not
/// finite. `atan2(|a x b|, a . b)`, accurate near 0 and pi.
fn angle_between(a: &[f64], b: &[f64]) -> Option<f64> {
    let dot: f64 = a.iter().zip(b).map(|(p, q)| p * q).sum();
    let cross = match (a, b) {
        ([a0, a1], [b0, b1]) => (a0 * b1 - a1 * b0).abs(),
        ([a0, a1, a2], [b0, b1, b2]) => DVec3::new(*a0, *a1, *a2).cross(DVec3::new(*b0, *b1, *b2)).length(),
        _ => return None,
    };
    let zero = |v: &[f64]| v.iter().all(|c| *c == 0.0);
    let angle = cross.atan2(dot);
    (angle.is_finite() && !zero(a) && !zero(b)).then_some(angle)
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod repair_tests;

#[cfg(test)]
mod branch_tests;

#[cfg(test)]
mod funnel_tests;

#[cfg(test)]
mod envelope_tests;
