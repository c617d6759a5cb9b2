//! Rollouts: numerical solutions of `xdot = f(x)` from a start point until the attractor ball is reached,
//! the time horizon passes, or something goes wrong.
//!
//! Two integrators share one driver: classical fixed-step RK4 (global error O(h^4)) and the adaptive
//! Dormand–Prince 5(4) pair with local error control ("RK45", FSAL: 6 field evaluations per attempted
//! step). Both record every accepted step, so a rollout is also a polyline for drawing.

use crate::dynamics::Dynamics;
use crate::error::{Error, Result, ensure_finite, ensure_len, ensure_positive};
use crate::kernel::sq_dist;

/// Which integrator a rollout uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classical RK4 with the fixed step [`RolloutParams::step`] (the last step is shortened to land on
    /// the horizon). 4 field evaluations per step.
    Rk4,
    /// Dormand–Prince 5(4) with error control: a step is accepted when
    /// `sqrt(mean_i (e_i / (atol + rtol max(|y_i|, |y'_i|)))^2) <= 1`, where `e` is the difference of
    /// the embedded 5th- and 4th-order solutions; [`RolloutParams::step`] is the first and largest step.
    Dopri5 {
        /// Relative tolerance (> 0).
        rtol: f64,
        /// Absolute tolerance (> 0).
        atol: f64,
    },
}

/// Plain rollout settings (e.g. from sliders). Only the validated form from [`RolloutParams::check`] is
/// accepted by [`rollout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutParams {
    /// Integrator.
    pub method: Method,
    /// RK4: the time step; Dopri5: the initial and maximal step. Finite, > 0.
    pub step: f64,
    /// Stop with [`Outcome::Timeout`] at this time. Finite, > 0.
    pub horizon: f64,
    /// Stop with [`Outcome::StepCap`] after this many attempted steps (>= 1).
    pub max_steps: usize,
    /// Stop with [`Outcome::Reached`] once a step ends within (or passes through) the ball
    /// `|x - x*| <= attractor_radius`. Finite, >= 0.
    pub attractor_radius: f64,
    /// Stop with [`Outcome::Diverged`] once `|x - x*| > escape_radius`. > `attractor_radius`
    /// (may be infinite).
    pub escape_radius: f64,
}

impl Default for RolloutParams {
    /// RK4, `step = 0.01`, `horizon = 60`, `max_steps = 20_000`, `attractor_radius = 1e-3`,
    /// `escape_radius = 1e6`.
    fn default() -> Self {
        Self {
            method: Method::Rk4,
            step: 0.01,
            horizon: 60.0,
            max_steps: 20_000,
            attractor_radius: 1e-3,
            escape_radius: 1e6,
        }
    }
}

/// [`RolloutParams`] that passed [`RolloutParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRolloutParams(RolloutParams);

impl ValidRolloutParams {
    /// The checked settings.
    pub fn get(&self) -> &RolloutParams {
        &self.0
    }
}

impl RolloutParams {
    /// Validates the ranges documented on each field. Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<ValidRolloutParams> {
        ensure_positive("rollout step", self.step)?;
        ensure_positive("rollout horizon", self.horizon)?;
        if let Method::Dopri5 { rtol, atol } = self.method {
            ensure_positive("Dopri5 rtol", rtol)?;
            ensure_positive("Dopri5 atol", atol)?;
        }
        if self.max_steps == 0 {
            return Err(Error::OutOfRange { what: "rollout max_steps", value: 0.0, allowed: ">= 1" });
        }
        if !(self.attractor_radius >= 0.0 && self.attractor_radius.is_finite()) {
            return Err(Error::OutOfRange {
                what: "attractor_radius",
                value: self.attractor_radius,
                allowed: "finite and >= 0",
            });
        }
        if self.escape_radius.is_nan() || self.escape_radius <= self.attractor_radius {
            return Err(Error::OutOfRange {
                what: "escape_radius",
                value: self.escape_radius,
                allowed: "> attractor_radius",
            });
        }
        Ok(ValidRolloutParams(*self))
    }
}

/// Why a rollout stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// The trajectory entered the attractor ball.
    Reached,
    /// The horizon passed first.
    Timeout,
    /// `max_steps` steps were attempted first.
    StepCap,
    /// The state left the escape radius, or the adaptive step collapsed (`h < 1e-12 max(1, |t|)`).
    Diverged,
    /// The field returned a NaN or infinite velocity (or the state became non-finite).
    NonFinite,
}

/// A recorded trajectory: `len()` points `x(t_k)` (the start first, at `t_0 = 0`) and the outcome.
/// Points are stored flat, `dim` numbers each.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    dim: usize,
    points: Vec<f64>,
    times: Vec<f64>,
    outcome: Outcome,
}

impl Rollout {
    /// An empty rollout to be filled by [`rollout_into`] (its buffers are then reused).
    pub fn empty(dim: usize) -> Self {
        Self { dim, points: Vec::new(), times: Vec::new(), outcome: Outcome::Timeout }
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of recorded points (>= 1 after a rollout).
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether no point is recorded (only for [`Rollout::empty`]).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// All points, flat: point `k` is `points()[k * dim..(k + 1) * dim]`.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// Point `k`, `None` past the end.
    pub fn point(&self, k: usize) -> Option<&[f64]> {
        self.points.get(k * self.dim..(k + 1) * self.dim)
    }

    /// Iterator over the points.
    pub fn iter_points(&self) -> std::slice::ChunksExact<'_, f64> {
        self.points.chunks_exact(self.dim.max(1))
    }

    /// The last point, `None` if empty.
    pub fn last(&self) -> Option<&[f64]> {
        self.len().checked_sub(1).and_then(|k| self.point(k))
    }

    /// Times `t_k` of the points (strictly increasing).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Why the rollout stopped.
    pub fn outcome(&self) -> Outcome {
        self.outcome
    }
}

/// Integrates `xdot = f(x)` from `start` (length `field.dim()`, finite) with validated `params`.
///
/// Cost: RK4 takes at most `min(max_steps, ceil(horizon / step))` steps of 4 field evaluations;
/// Dopri5 takes at most `max_steps` attempts of 6 evaluations (7 for the first). Memory: `dim + 1`
/// numbers per accepted step plus `9 dim` scratch numbers. Errors: [`Error::DimensionMismatch`],
/// [`Error::NonFinite`] for a bad start (a bad *velocity* is an [`Outcome::NonFinite`], not an error).
///
/// ```
/// use gpmds::dynamics::LinearDynamics;
/// use gpmds::integrate::{rollout, Outcome, RolloutParams};
/// let sys = LinearDynamics::planar(1.0, 0.5, [0.0, 0.0]).unwrap();
/// let params = RolloutParams::default().check().unwrap();
/// let r = rollout(&sys, &[1.0, 1.0], &params).unwrap();
/// assert_eq!(r.outcome(), Outcome::Reached);
/// ```
pub fn rollout<D: Dynamics + ?Sized>(
    field: &D,
    start: &[f64],
    params: &ValidRolloutParams,
) -> Result<Rollout> {
    let mut out = Rollout::empty(field.dim());
    rollout_into(field, start, params, &mut out)?;
    Ok(out)
}

/// [`rollout`] into an existing [`Rollout`], reusing its buffers (no allocation once they are large
/// enough, apart from the `9 dim` scratch numbers). On error `out` is left empty.
pub fn rollout_into<D: Dynamics + ?Sized>(
    field: &D,
    start: &[f64],
    params: &ValidRolloutParams,
    out: &mut Rollout,
) -> Result<()> {
    let d = field.dim();
    out.dim = d;
    out.points.clear();
    out.times.clear();
    out.outcome = Outcome::Timeout;
    ensure_len("rollout start", start, d)?;
    ensure_finite("rollout start", start)?;
    let attractor = field.attractor();
    ensure_len("attractor", attractor, d)?;
    let p = params.get();

    out.points.extend_from_slice(start);
    out.times.push(0.0);
    if distance(start, attractor) <= p.attractor_radius {
        out.outcome = Outcome::Reached;
        return Ok(());
    }

    let mut s = Scratch::new(d);
    s.y.copy_from_slice(start);
    let mut t = 0.0;
    let mut h = p.step;
    let mut steps = 0usize;
    let mut have_k1 = false;
    out.outcome = loop {
        let remaining = p.horizon - t;
        if remaining <= 1e-12 * p.horizon {
            break Outcome::Timeout;
        }
        if steps >= p.max_steps {
            break Outcome::StepCap;
        }
        steps += 1;
        let h_try = h.min(remaining);
        let step = match p.method {
            Method::Rk4 => s.rk4(field, h_try).map(|()| Some(h_try)),
            Method::Dopri5 { rtol, atol } => {
                if !have_k1 {
                    field.velocity_into(&s.y, &mut s.k[0]);
                    have_k1 = true;
                }
                s.dopri5(field, h_try, rtol, atol).map(|(accepted, h_next)| {
                    h = h_next.min(p.step);
                    accepted.then_some(h_try)
                })
            }
        };
        let Ok(step) = step else {
            break Outcome::NonFinite;
        };
        let Some(taken) = step else {
            if h < 1e-12 * t.abs().max(1.0) {
                break Outcome::Diverged;
            }
            continue;
        };
        let reached = segment_distance(&s.y, &s.y_new, attractor) <= p.attractor_radius;
        t += taken;
        std::mem::swap(&mut s.y, &mut s.y_new);
        if matches!(p.method, Method::Dopri5 { .. }) {
            // FSAL: the last stage was evaluated at the new point.
            s.k.swap(0, 6);
        }
        out.points.extend_from_slice(&s.y);
        out.times.push(t);
        if reached {
            break Outcome::Reached;
        }
        let dist = distance(&s.y, attractor);
        if dist.is_nan() || dist > p.escape_radius {
            break if dist.is_finite() { Outcome::Diverged } else { Outcome::NonFinite };
        }
    };
    Ok(())
}

/// Scratch space for one rollout: the state, the proposed state, the error estimate and 7 stages.
struct Scratch {
    y: Vec<f64>,
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    k: [Vec<f64>; 7],
}

/// Marker for a non-finite stage velocity.
struct NonFiniteStage;

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Table 5.2).
const DP_A: [[f64; 6]; 6] = [
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order weights minus embedded 4th-order weights.
const DP_E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

impl Scratch {
    fn new(d: usize) -> Self {
        Self {
            y: vec![0.0; d],
            y_new: vec![0.0; d],
            tmp: vec![0.0; d],
            k: std::array::from_fn(|_| vec![0.0; d]),
        }
    }

    /// Evaluates `k[stage] = f(tmp)` and checks it.
    fn eval<D: Dynamics + ?Sized>(&mut self, field: &D, stage: usize) -> Result<(), NonFiniteStage> {
        let Some(k) = self.k.get_mut(stage) else {
            return Err(NonFiniteStage);
        };
        field.velocity_into(&self.tmp, k);
        if k.iter().chain(&self.tmp).all(|v| v.is_finite()) { Ok(()) } else { Err(NonFiniteStage) }
    }

    /// One classical RK4 step of size `h` from `y` into `y_new`.
    fn rk4<D: Dynamics + ?Sized>(&mut self, field: &D, h: f64) -> Result<(), NonFiniteStage> {
        self.tmp.copy_from_slice(&self.y);
        self.eval(field, 0)?;
        for (stage, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
            for ((t, y), k) in self.tmp.iter_mut().zip(&self.y).zip(&self.k[stage - 1]) {
                *t = y + c * h * k;
            }
            self.eval(field, stage)?;
        }
        let [k1, k2, k3, k4, ..] = &self.k;
        for i in 0..self.y.len() {
            self.y_new[i] = self.y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        Ok(())
    }

    /// One Dormand–Prince attempt of size `h`; `k[0] = f(y)` on entry. Returns whether it was accepted
    /// and the next step size. On acceptance `y_new` holds the 5th-order solution and `k[6] = f(y_new)`.
    fn dopri5<D: Dynamics + ?Sized>(
        &mut self,
        field: &D,
        h: f64,
        rtol: f64,
        atol: f64,
    ) -> Result<(bool, f64), NonFiniteStage> {
        for (row, a) in DP_A.iter().enumerate() {
            let stage = row + 1;
            for i in 0..self.y.len() {
                let incr: f64 = (0..stage).map(|j| a[j] * self.k[j][i]).sum();
                self.tmp[i] = self.y[i] + h * incr;
            }
            self.eval(field, stage)?;
        }
        // The last row of DP_A is the 5th-order solution, so tmp = y_new and k[6] = f(y_new).
        self.y_new.copy_from_slice(&self.tmp);
        let d = self.y.len() as f64;
        let mut sum = 0.0;
        for i in 0..self.y.len() {
            let e: f64 = h * (0..7).map(|j| DP_E[j] * self.k[j][i]).sum::<f64>();
            let scale = atol + rtol * self.y[i].abs().max(self.y_new[i].abs());
            sum += (e / scale).powi(2);
        }
        let err = (sum / d).sqrt();
        if !err.is_finite() {
            return Err(NonFiniteStage);
        }
        let accepted = err <= 1.0;
        let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
        let factor = if accepted { factor } else { factor.min(1.0) };
        Ok((accepted, h * factor))
    }
}

/// Euclidean distance `|a - b|` of D-dimensional points (slices, like [`Dynamics`]; the kernel's
/// [`sq_dist`], then the root). O(D).
pub(crate) fn distance(a: &[f64], b: &[f64]) -> f64 {
    sq_dist(a, b).sqrt()
}

/// Distance from `c` to the segment `[a, b]`: `min_{s in [0,1]} |a + s (b - a) - c|`, D-dimensional
/// (slices: rollouts of any dimension; glam's fixed-size vectors do not apply). O(D).
pub(crate) fn segment_distance(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let mut ab2 = 0.0;
    let mut dot = 0.0;
    for i in 0..a.len() {
        let ab = b[i] - a[i];
        ab2 += ab * ab;
        dot += (c[i] - a[i]) * ab;
    }
    let s = if ab2 > 0.0 { (dot / ab2).clamp(0.0, 1.0) } else { 0.0 };
    a.iter().zip(b).zip(c).map(|((a, b), c)| (a + s * (b - a) - c).powi(2)).sum::<f64>().sqrt()
}
