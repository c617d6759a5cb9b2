//! The convergence map: which starts of a 2-D field reach the attractor, and why the others do not,
//! computed by a resumable job that spreads its rollouts over many calls (e.g. frames).
//!
//! A map covers a rectangle with `nx x ny` cells and judges each cell from its centre with the
//! stability diagnostic ([`crate::stability::classify`]: fixed-step RK4 rollout, the cycle rule of
//! [`crate::stability::is_cycle`]), splitting its `Timeout` into two cases a learner should tell apart:
//!
//! * [`CellVerdict::Stall`]: the start ended nearly at rest away from the attractor — over the last
//!   `stall_window` of the horizon it travelled less than `stall_distance`. A reshaped field
//!   `M(x) f(x)` with full-rank `M` has no equilibria other than `x*`, so on the exact model this is a
//!   zone slowed to a crawl; on an interpolated field (the app's render grid) it can also be a spot where
//!   interpolated gains of opposite directions cancel.
//! * [`CellVerdict::TooSlow`]: still moving at the horizon (long detours, slow spirals, speed-floored
//!   zones).
//!
//! **Horizon.** Times are relative to the base system's own time scale `T`
//! ([`base_time_scale`]: the longest time the base needs to reach the attractor ball from the
//! rectangle's corners and edge midpoints). A start fails if the reshaped flow needs more than
//! `horizon_factor * T`, i.e. several times what the original system needs from anywhere in view;
//! the RK4 step is `T / steps_per_scale`.
//!
//! **Cost.** One rollout per cell: at most `ceil(horizon_factor * steps_per_scale) + 1` RK4 steps of 4
//! field evaluations, plus O(len) for the cycle and stall rules; a start that reaches stops early (about
//! its time to reach divided by the step). [`ConvergenceJob::advance`] runs whole rollouts until the
//! caller's budget says stop, so one call costs at most one rollout more than the budget. Memory:
//! one byte-sized verdict per cell plus one reused rollout buffer (3 numbers per step).
//!
//! [`ConvergenceTracker`] keys jobs (e.g. on the model revision): a new key restarts the job while the
//! last finished map stays available, so a display never flickers between passes.

use serde::Serialize;

use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::geometry::{Rect, ensure_planar};
use crate::integrate::{Method, Rollout, RolloutParams, distance, rollout_into};
use crate::stability::{StabilityParams, ValidStabilityParams, Verdict, classify};

/// What happened to the start at a cell's centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CellVerdict {
    /// Entered the attractor ball within the horizon.
    Reached,
    /// Caught on a closed loop that makes no progress towards the attractor.
    Cycle,
    /// Ended nearly at rest away from the attractor (see the module docs).
    Stall,
    /// Still moving at the horizon, neither a cycle nor at rest.
    TooSlow,
    /// Escaped, produced non-finite values, or the step collapsed.
    Diverged,
}

impl CellVerdict {
    /// Every verdict, in legend order.
    pub const ALL: [CellVerdict; 5] = [
        CellVerdict::Reached,
        CellVerdict::Cycle,
        CellVerdict::Stall,
        CellVerdict::TooSlow,
        CellVerdict::Diverged,
    ];

    /// Whether the start failed to reach the attractor.
    pub fn fails(self) -> bool {
        self != CellVerdict::Reached
    }

    /// Short lower-case label.
    pub fn label(self) -> &'static str {
        match self {
            CellVerdict::Reached => "reached",
            CellVerdict::Cycle => "cycle",
            CellVerdict::Stall => "stall",
            CellVerdict::TooSlow => "too slow",
            CellVerdict::Diverged => "diverged",
        }
    }
}

/// Cells per verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct VerdictCounts {
    /// Reached the attractor.
    pub reached: usize,
    /// Caught in a cycle.
    pub cycle: usize,
    /// Ended at rest elsewhere.
    pub stall: usize,
    /// Still moving at the horizon.
    pub too_slow: usize,
    /// Diverged.
    pub diverged: usize,
}

impl VerdictCounts {
    /// Total cells counted.
    pub fn total(&self) -> usize {
        self.reached + self.failing()
    }

    /// Cells that did not reach the attractor.
    pub fn failing(&self) -> usize {
        self.cycle + self.stall + self.too_slow + self.diverged
    }

    /// The count for `v`.
    pub fn of(&self, v: CellVerdict) -> usize {
        match v {
            CellVerdict::Reached => self.reached,
            CellVerdict::Cycle => self.cycle,
            CellVerdict::Stall => self.stall,
            CellVerdict::TooSlow => self.too_slow,
            CellVerdict::Diverged => self.diverged,
        }
    }

    /// `reached / total` in percent, 100 for none. O(1).
    pub fn converged_percent(&self) -> f64 {
        let total = self.total();
        if total == 0 { 100.0 } else { 100.0 * self.reached as f64 / total as f64 }
    }

    /// Adds another set's counts. O(1).
    pub fn merge(&mut self, other: &Self) {
        self.reached += other.reached;
        self.cycle += other.cycle;
        self.stall += other.stall;
        self.too_slow += other.too_slow;
        self.diverged += other.diverged;
    }

    /// Counts one verdict. O(1).
    pub fn add(&mut self, v: CellVerdict) {
        match v {
            CellVerdict::Reached => self.reached += 1,
            CellVerdict::Cycle => self.cycle += 1,
            CellVerdict::Stall => self.stall += 1,
            CellVerdict::TooSlow => self.too_slow += 1,
            CellVerdict::Diverged => self.diverged += 1,
        }
    }
}

/// Plain settings of a convergence map; validate with [`ConvergenceParams::check`]. Lengths are in world
/// units, times in units of the base time scale `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceParams {
    /// Horizon in units of `T`: finite, >= 1.
    pub horizon_factor: f64,
    /// RK4 steps per `T`: >= 10.
    pub steps_per_scale: usize,
    /// Radius of the attractor ball that counts as reached: finite, > 0.
    pub attractor_radius: f64,
    /// `eps` of the cycle rule: finite, > 0.
    pub cycle_radius: f64,
    /// Largest relative progress over a closing loop still called a cycle, in `[0, 1)`.
    pub cycle_progress: f64,
    /// Fraction of the horizon at its end over which a stall is judged, in `(0, 1]`.
    pub stall_window: f64,
    /// Path length over that window below which a start is at rest: finite, > 0.
    pub stall_distance: f64,
}

impl Default for ConvergenceParams {
    /// Horizon `3 T` in 120 steps per `T`; ball 0.05 (the default guards' `blend_inner`, inside which
    /// `M = I`); cycle radius 0.01 with 5 % progress; stall: under 0.02 over the last quarter.
    fn default() -> Self {
        Self {
            horizon_factor: 3.0,
            steps_per_scale: 120,
            attractor_radius: 0.05,
            cycle_radius: 0.01,
            cycle_progress: 0.05,
            stall_window: 0.25,
            stall_distance: 0.02,
        }
    }
}

/// [`ConvergenceParams`] that passed [`ConvergenceParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidConvergenceParams(ConvergenceParams);

impl ValidConvergenceParams {
    /// The checked settings.
    pub fn get(&self) -> &ConvergenceParams {
        &self.0
    }
}

impl ConvergenceParams {
    /// Checks the ranges documented on each field. Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<ValidConvergenceParams> {
        let out = |what, value, allowed| Err(Error::OutOfRange { what, value, allowed });
        if !(self.horizon_factor >= 1.0 && self.horizon_factor.is_finite()) {
            return out("horizon_factor", self.horizon_factor, "finite and >= 1");
        }
        if self.steps_per_scale < 10 {
            return out("steps_per_scale", self.steps_per_scale as f64, ">= 10");
        }
        for (what, value) in [
            ("attractor_radius", self.attractor_radius),
            ("cycle_radius", self.cycle_radius),
            ("stall_distance", self.stall_distance),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return out(what, value, "finite and > 0");
            }
        }
        if !(0.0..1.0).contains(&self.cycle_progress) {
            return out("cycle_progress", self.cycle_progress, "in [0, 1)");
        }
        if !(self.stall_window > 0.0 && self.stall_window <= 1.0) {
            return out("stall_window", self.stall_window, "in (0, 1]");
        }
        Ok(ValidConvergenceParams(*self))
    }
}

/// The base system's time scale over `rect`: the longest time it needs to reach the ball of `radius`
/// around its attractor from the 4 corners and 4 edge midpoints of `rect` (Dopri5, rtol 1e-6).
///
/// Cost: 8 adaptive rollouts (tens of steps each for the systems here). Errors:
/// [`Error::DimensionMismatch`] unless `base.dim() == 2`, [`Error::OutOfRange`] for a bad radius or
/// if a probe does not reach the ball within 1e4 time units (not a stable base).
pub fn base_time_scale<D: Dynamics + ?Sized>(base: &D, rect: &Rect, radius: f64) -> Result<f64> {
    ensure_planar("field dimension for a convergence map", base)?;
    let params = RolloutParams {
        method: Method::Dopri5 { rtol: 1e-6, atol: 1e-9 },
        step: 0.5,
        horizon: 1e4,
        max_steps: 20_000,
        attractor_radius: radius,
        escape_radius: f64::INFINITY,
    }
    .check()?;
    let mut buffer = Rollout::empty(2);
    let mut longest: f64 = 0.0;
    for (u, v) in
        [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.0, 0.5), (1.0, 1.0), (0.5, 1.0), (0.0, 1.0), (0.0, 0.5)]
    {
        rollout_into(base, &rect.lerp(u, v), &params, &mut buffer)?;
        let t = buffer.times().last().copied().unwrap_or(0.0);
        if buffer.outcome() != crate::integrate::Outcome::Reached {
            return Err(Error::OutOfRange {
                what: "base time to reach the attractor from the map's edge",
                value: t,
                allowed: "the base must reach the attractor ball within 1e4 time units",
            });
        }
        longest = longest.max(t);
    }
    // Every probe started inside the ball: any positive scale will do; take one step's worth.
    Ok(if longest > 0.0 { longest } else { 1.0 })
}

/// Where a job stands: cells judged out of all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Progress {
    /// Cells judged so far.
    pub done: usize,
    /// All cells.
    pub total: usize,
}

impl Progress {
    /// Whether every cell is judged.
    pub fn finished(&self) -> bool {
        self.done >= self.total
    }

    /// `done / total` in `[0, 1]` (1 for an empty map).
    pub fn fraction(&self) -> f64 {
        if self.total == 0 { 1.0 } else { self.done as f64 / self.total as f64 }
    }
}

/// A finished map: one verdict per cell, row-major from the bottom-left cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceMap {
    rect: Rect,
    nx: usize,
    ny: usize,
    verdicts: Vec<CellVerdict>,
    counts: VerdictCounts,
    horizon: f64,
    time_scale: f64,
    steps: u64,
}

impl ConvergenceMap {
    /// The rectangle the cells tile.
    pub fn rect(&self) -> &Rect {
        &self.rect
    }

    /// Cells per axis `(nx, ny)`.
    pub fn cells(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Verdicts, row-major: cell `(i, j)` (column `i` from the left, row `j` from the bottom) is entry
    /// `j * nx + i`.
    pub fn verdicts(&self) -> &[CellVerdict] {
        &self.verdicts
    }

    /// The verdict of cell `(i, j)`, `None` outside.
    pub fn verdict(&self, i: usize, j: usize) -> Option<CellVerdict> {
        (i < self.nx && j < self.ny).then(|| self.verdicts.get(j * self.nx + i).copied()).flatten()
    }

    /// The verdict of the cell containing `p`, `None` outside the rectangle.
    pub fn verdict_at(&self, p: [f64; 2]) -> Option<CellVerdict> {
        if !self.rect.contains(p) {
            return None;
        }
        let [u, v] = self.rect.unlerp(p);
        let i = ((u * self.nx as f64) as usize).min(self.nx - 1);
        let j = ((v * self.ny as f64) as usize).min(self.ny - 1);
        self.verdict(i, j)
    }

    /// Cells per verdict.
    pub fn counts(&self) -> VerdictCounts {
        self.counts
    }

    /// The horizon each start had (time units of the field).
    pub fn horizon(&self) -> f64 {
        self.horizon
    }

    /// The base time scale `T` the horizon was derived from.
    pub fn time_scale(&self) -> f64 {
        self.time_scale
    }

    /// RK4 steps taken over the whole map (the work it cost).
    pub fn steps(&self) -> u64 {
        self.steps
    }
}

/// A convergence map being computed: call [`ConvergenceJob::advance`] until it is finished, then take
/// the map with [`ConvergenceJob::map`].
#[derive(Debug, Clone)]
pub struct ConvergenceJob {
    map: ConvergenceMap,
    stability: ValidStabilityParams,
    stall_window: f64,
    stall_distance: f64,
    buffer: Rollout,
}

impl ConvergenceJob {
    /// A job over `nx x ny` cells tiling `rect`, with horizon and step relative to `time_scale` (see
    /// [`base_time_scale`]). O(nx ny) memory reserved. Errors: [`Error::TooFewPoints`] if `nx` or
    /// `ny` is 0, [`Error::OutOfRange`] for a time scale that is not finite and > 0.
    pub fn new(
        rect: Rect,
        nx: usize,
        ny: usize,
        time_scale: f64,
        params: &ValidConvergenceParams,
    ) -> Result<Self> {
        if nx == 0 || ny == 0 {
            return Err(Error::TooFewPoints {
                what: "convergence map cells per axis",
                needed: 1,
                got: nx.min(ny),
            });
        }
        if !(time_scale > 0.0 && time_scale.is_finite()) {
            return Err(Error::OutOfRange {
                what: "time_scale",
                value: time_scale,
                allowed: "finite and > 0",
            });
        }
        let p = params.get();
        let horizon = p.horizon_factor * time_scale;
        let step = time_scale / p.steps_per_scale as f64;
        let steps = (p.horizon_factor * p.steps_per_scale as f64).ceil() as usize + 1;
        let stability = StabilityParams {
            rollout: RolloutParams {
                method: Method::Rk4,
                step,
                horizon,
                max_steps: steps,
                attractor_radius: p.attractor_radius,
                escape_radius: 1e6 * (1.0 + rect.width().max(rect.height())),
            },
            cycle_radius: p.cycle_radius,
            cycle_progress: p.cycle_progress,
        }
        .check()?;
        Ok(Self {
            map: ConvergenceMap {
                rect,
                nx,
                ny,
                verdicts: Vec::with_capacity(nx * ny),
                counts: VerdictCounts::default(),
                horizon,
                time_scale,
                steps: 0,
            },
            stability,
            stall_window: p.stall_window,
            stall_distance: p.stall_distance,
            buffer: Rollout::empty(2),
        })
    }

    /// Cells judged so far out of all.
    pub fn progress(&self) -> Progress {
        Progress { done: self.map.verdicts.len(), total: self.map.nx * self.map.ny }
    }

    /// Counts over the cells judged so far.
    pub fn counts(&self) -> VerdictCounts {
        self.map.counts
    }

    /// The map once every cell is judged, else `None`.
    pub fn map(&self) -> Option<&ConvergenceMap> {
        self.progress().finished().then_some(&self.map)
    }

    /// The map once every cell is judged (consuming the job), else `None`.
    pub fn into_map(self) -> Option<ConvergenceMap> {
        self.progress().finished().then_some(self.map)
    }

    /// Judges cells in order while `keep_going(steps)` says so, where `steps` counts the RK4 steps this
    /// call has taken; it is asked before every cell (so `|_| false` does nothing). Returns the progress.
    ///
    /// Cost: whole rollouts (see the module docs), at most one past the point where `keep_going` turns
    /// false. A bad start (a non-2-D `field`) ends the cell as [`CellVerdict::Diverged`].
    pub fn advance<D: Dynamics + ?Sized>(
        &mut self,
        field: &D,
        mut keep_going: impl FnMut(u64) -> bool,
    ) -> Progress {
        let mut steps = 0u64;
        while !self.progress().finished() && keep_going(steps) {
            let k = self.map.verdicts.len();
            let (i, j) = (k % self.map.nx, k / self.map.nx);
            let start = self
                .map
                .rect
                .lerp((i as f64 + 0.5) / self.map.nx as f64, (j as f64 + 0.5) / self.map.ny as f64);
            let verdict = match rollout_into(field, &start, self.stability.rollout(), &mut self.buffer) {
                Ok(()) => self.judge(field.attractor()),
                Err(_) => CellVerdict::Diverged,
            };
            let taken = self.buffer.len().saturating_sub(1) as u64;
            steps += taken;
            self.map.steps += taken;
            self.map.counts.add(verdict);
            self.map.verdicts.push(verdict);
        }
        self.progress()
    }

    /// [`ConvergenceJob::advance`] until about `max_steps` RK4 steps are taken (at least one cell).
    pub fn advance_steps<D: Dynamics + ?Sized>(&mut self, field: &D, max_steps: u64) -> Progress {
        let mut first = true;
        self.advance(field, |steps| std::mem::take(&mut first) || steps < max_steps)
    }

    /// The verdict of the rollout in the buffer.
    fn judge(&self, attractor: &[f64]) -> CellVerdict {
        let window = self.stall_window * self.stability.rollout().get().horizon;
        judge(&self.buffer, attractor, &self.stability, window, self.stall_distance)
    }
}

/// The verdict of a finished rollout: [`classify`]'s, with a timeout split into [`CellVerdict::Stall`]
/// (its path over the last `stall_window` time units is shorter than `stall_distance`) and
/// [`CellVerdict::TooSlow`]. O(len).
pub fn judge(
    rollout: &Rollout,
    attractor: &[f64],
    stability: &ValidStabilityParams,
    stall_window: f64,
    stall_distance: f64,
) -> CellVerdict {
    match classify(rollout, attractor, stability) {
        Verdict::Reached => CellVerdict::Reached,
        Verdict::Cycle => CellVerdict::Cycle,
        Verdict::Diverged => CellVerdict::Diverged,
        Verdict::Timeout if tail_length(rollout, stall_window) < stall_distance => CellVerdict::Stall,
        Verdict::Timeout => CellVerdict::TooSlow,
    }
}

/// Path length of `rollout` over its last `window` time units (the segment that straddles the
/// window's start counted whole). O(len), no allocation.
pub fn tail_length(rollout: &Rollout, window: f64) -> f64 {
    let times = rollout.times();
    let t_end = times.last().copied().unwrap_or(0.0);
    let from = times.partition_point(|&t| t < t_end - window).saturating_sub(1);
    (from + 1..rollout.len()).filter_map(|k| Some(distance(rollout.point(k - 1)?, rollout.point(k)?))).sum()
}

/// Keeps the last finished map for one key while a job for a newer key computes.
///
/// `K` identifies what a map was computed for (e.g. model revision, view, settings). O(1) per call
/// apart from [`ConvergenceTracker::advance`], which costs what [`ConvergenceJob::advance`] does.
#[derive(Debug, Clone)]
pub struct ConvergenceTracker<K> {
    shown: Option<(K, ConvergenceMap)>,
    job: Option<(K, ConvergenceJob)>,
    passes: u64,
}

impl<K> Default for ConvergenceTracker<K> {
    fn default() -> Self {
        Self { shown: None, job: None, passes: 0 }
    }
}

impl<K: PartialEq> ConvergenceTracker<K> {
    /// Whether a job for `key` should start: `false` when the running job is for `key`, or when the
    /// shown map is (then any job for another key is dropped, e.g. after an undo back to it).
    pub fn needs(&mut self, key: &K) -> bool {
        if self.job.as_ref().is_some_and(|(k, _)| k == key) {
            return false;
        }
        if self.shown.as_ref().is_some_and(|(k, _)| k == key) {
            self.job = None;
            return false;
        }
        true
    }

    /// Replaces any running job by `job` for `key`; the shown map stays until `job` finishes.
    pub fn restart(&mut self, key: K, job: ConvergenceJob) {
        self.job = Some((key, job));
    }

    /// Drops the running job (the shown map stays).
    pub fn cancel(&mut self) {
        self.job = None;
    }

    /// Advances the running job (see [`ConvergenceJob::advance`]); when it finishes, its map becomes the
    /// shown one. Returns the job's progress, `None` when no job runs.
    pub fn advance<D: Dynamics + ?Sized>(
        &mut self,
        field: &D,
        keep_going: impl FnMut(u64) -> bool,
    ) -> Option<Progress> {
        let (_, job) = self.job.as_mut()?;
        let progress = job.advance(field, keep_going);
        if progress.finished()
            && let Some((key, job)) = self.job.take()
            && let Some(map) = job.into_map()
        {
            self.shown = Some((key, map));
            self.passes += 1;
        }
        Some(progress)
    }

    /// The last finished map and its key.
    pub fn shown(&self) -> Option<(&K, &ConvergenceMap)> {
        self.shown.as_ref().map(|(k, m)| (k, m))
    }

    /// Progress of the running job, `None` when idle.
    pub fn progress(&self) -> Option<Progress> {
        self.job.as_ref().map(|(_, j)| j.progress())
    }

    /// Finished passes since creation.
    pub fn passes(&self) -> u64 {
        self.passes
    }
}
