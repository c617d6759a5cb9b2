//! Scoring GP-MDS against its base on a set of planar demonstrations (one LASA shape, or synthetic
//! data): fit the base, train GP-MDS on subsampled demonstrations, reproduce every demonstration from
//! its start point, and compute the trajectory metrics of [`crate::metrics`] for both systems.
//!
//! Everything is reported in the demonstrations' units. Models are trained in normalised coordinates
//! `u = (x - x*) / s` ([`EvalParams::scale`] = `s`) and wrapped in [`Scaled`] so velocities, rollouts and
//! metrics are computed in data units (time is unchanged by the change of units).
//!
//! Pipeline, for demonstrations `k = 1..K` with samples `(t_{k,i}, x_{k,i}, xdot_{k,i})`:
//! 1. [`fit_base`]: the linear system `u' = -rate u` (one `rate` for every data set) or SEDS
//!    ([`crate::seds::Seds::fit`]) on every `subsample`-th normalised sample;
//! 2. [`train_gpmds`]: each demonstration is one stroke ([`GpMds::begin_stroke`], with its median sample
//!    speed as the rest rule's reference, [`GpMds::set_stroke_speed`]); every `subsample`-th
//!    sample is offered to [`GpMds::offer`] in time order (collected), the selection keeps some (selected);
//! 3. [`score`]: Vrmse and e_dot on *all* samples; each demonstration is reproduced by an RK4
//!    [`rollout`] from `x_{k,0}` with the demonstration's mean time step `dt_k`, horizon
//!    `horizon_factor * T_k` (`T_k` its duration; 3 by default), stopping in the ball
//!    `|x - x*| <= reach_radius`; the fair reach criterion of [`reach`] (time to reach / `T_k`, reached
//!    within `fair_factor * T_k`); DTWD = `dtw_distance(reproduction, demonstration) / N_k` over the
//!    reproduction *up to reaching* (or to the horizon), the mean aligned point distance (data units);
//!    SEA = [`swept_error_area`] between the demonstration and the reproduction *at the same times*
//!    `t_0 + i dt_k`, `i < N_k` (a reproduction that stopped early is held at its last point); each
//!    metric is averaged over the demonstrations;
//! 4. [`displaced`] (optional, [`EvalParams::displaced`]): convergence from starts around the
//!    demonstration starts and on a grid, with counts of cycles, stalls and too-slow starts;
//! 5. [`heldout`] (separate, costly): SEDS from all demonstrations but one, GP-MDS from that one.
//!
//! No clock is read here (the core runs in browsers): callers time [`fit_base`] and [`train_gpmds`].

pub mod displaced;
pub mod heldout;
pub mod reach;
mod table;

pub use crate::convergence::{CellVerdict, VerdictCounts};
pub use displaced::{Convergence, DisplacedParams, Integrator};
pub use heldout::{Anchors, HeldOutRun, HeldOutSummary, held_out, held_out_evaluation};
pub use reach::ReachStats;
pub use table::{
    DisplacedRow, HeldOutRow, MEAN_LABEL, ShapeRow, Targets, convergence_table, csv_header, held_out_table,
    markdown_table, mean_row, reach_table, targets,
};

use crate::dynamics::{BaseDynamics, Dynamics, LinearDynamics};
use crate::error::{Error, Result, ensure_positive};
use crate::gp::GpParams;
use crate::integrate::{Method, Outcome, RolloutParams, rollout};
use crate::metrics::{dtw_distance, edot, swept_error_area, vrmse};
use crate::model::{FunnelParams, GpMds, ModelSettings};
use crate::recorded::Demonstration2;
use crate::scaling::Scaled;
use crate::seds::{Seds, SedsParams, TrainingSet};

/// Which original dynamics GP-MDS reshapes.
#[derive(Debug, Clone, PartialEq)]
pub enum BaseChoice {
    /// `u' = -rate (u - u*)` in normalised units (`rate` finite, > 0), the same for every data set.
    Linear {
        /// Contraction rate, 1/s.
        rate: f64,
    },
    /// SEDS fitted to the same subsampled demonstrations.
    Seds(SedsParams),
}

/// Evaluation settings; one setting is meant for every data set. Validate with [`EvalParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct EvalParams {
    /// Original dynamics.
    pub base: BaseChoice,
    /// GP-MDS settings, in normalised units (length scale, guard radii, speeds divided by `scale`).
    pub model: ModelSettings,
    /// Data units per normalised unit `s` (finite, > 0).
    pub scale: f64,
    /// Offer every `subsample`-th sample (>= 1).
    pub subsample: usize,
    /// Rollouts stop within this distance of `x*`, data units (finite, > 0).
    pub reach_radius: f64,
    /// Rollout horizon as a multiple of the demonstration's duration (finite, > 0).
    pub horizon_factor: f64,
    /// A reproduction reaches *fairly* if it reaches within this multiple of the demonstration's
    /// duration (finite, > 0; see [`reach`]).
    pub fair_factor: f64,
    /// The displaced-start protocol run by [`assess`] (`None`: skipped).
    pub displaced: Option<DisplacedParams>,
    /// What the held-out protocol puts into GP-MDS before the held-out demonstration
    /// ([`Anchors`]; [`Anchors::Off`] by default). The main protocol ignores it.
    pub held_out_anchors: Anchors,
    /// GP length scale of the held-out protocol, normalised units (finite, > 0): it replaces
    /// `model.gp.length_scale` there, so the funnel's offset (a multiple of `l`) follows it. The main
    /// protocol ignores it. Default [`HELD_OUT_LENGTH_SCALE`].
    pub held_out_length_scale: f64,
    /// [`ModelSettings::start_rest_ratio`] of the held-out protocol (in `[0, 1]`; 0 = off): it replaces
    /// `model.start_rest_ratio` there. The main protocol ignores it. Default
    /// [`HELD_OUT_START_REST_RATIO`].
    pub held_out_start_rest_ratio: f64,
    /// Path length at the start of each demonstration that is not offered to GP-MDS, data units
    /// (finite, >= 0; 0 = off, the default): samples before the demonstration has moved this far from
    /// its first sample (summing the offered samples' steps) are skipped and not counted as collected.
    pub start_trim: f64,
    /// After all demonstrations are offered, offer each sample once more as a repair
    /// ([`GpMds::offer_repair`]: where the base points within J2 of the sample and the reshaped flow no
    /// longer does, a row without funnel rows). Default true; false gives the one-pass model of
    /// session 25 and before (EVALUATION.md, "A repair pass").
    pub repair: bool,
    /// After the demonstrations (and the repair pass), remove the rows the model without them
    /// predicts within this fraction of the selection thresholds ([`GpMds::compact`], in `(0, 1]`), in
    /// both protocols. Default `None` (off): it trades the direction-error target for fewer rows
    /// (EVALUATION.md, "Compaction").
    pub compact: Option<f64>,
}

/// Default [`EvalParams::held_out_length_scale`]: 0.075 (3.75 mm at `scale = 50`), the order of
/// LASA's spacing between demonstrations (2-5 mm). A correction learnt from one demonstration over a
/// base that already reproduces its neighbours must stay within that spacing; with the main
/// protocol's 10 mm it turns the neighbours' flow too (EVALUATION.md, "Held-out: a length scale on the
/// demonstrations' spacing").
pub const HELD_OUT_LENGTH_SCALE: f64 = 0.075;

/// Default [`EvalParams::held_out_start_rest_ratio`]: 0.8. A held-out demonstration corrects a base
/// that already brings its neighbours' starts onto their paths; the rows of its own acceleration from
/// rest (slow, turning) turned those neighbours away (Trapezoid, Line, Multi_Models_2), so until it
/// first moves at 0.8 of its median speed it is not learnt (EVALUATION.md, "Held-out: the start of a
/// correction"). The main protocol must learn the starts and keeps the rule off.
pub const HELD_OUT_START_REST_RATIO: f64 = 0.8;

impl Default for EvalParams {
    /// The setting used for the LASA evaluation (see EVALUATION.md): linear base with rate 1.5,
    /// [`ModelSettings::default`] except the length scale l = 0.2 (10 mm at `scale = 50`) and the
    /// funnel on ([`FunnelParams::default`]), every 5th sample, reach radius 1, horizon and fair
    /// factor 3x the demonstration's duration, the displaced-start protocol with
    /// [`DisplacedParams::default`]; the held-out protocol at l = [`HELD_OUT_LENGTH_SCALE`] with the
    /// start rule at [`HELD_OUT_START_REST_RATIO`], no start trim, the repair pass on.
    fn default() -> Self {
        let defaults = ModelSettings::default();
        let gp = GpParams { length_scale: 0.2, ..defaults.gp };
        Self {
            base: BaseChoice::Linear { rate: 1.5 },
            model: ModelSettings { gp, funnel: Some(FunnelParams::default()), ..defaults },
            scale: 50.0,
            subsample: 5,
            reach_radius: 1.0,
            horizon_factor: 3.0,
            fair_factor: 3.0,
            displaced: Some(DisplacedParams::default()),
            held_out_anchors: Anchors::Off,
            held_out_length_scale: HELD_OUT_LENGTH_SCALE,
            held_out_start_rest_ratio: HELD_OUT_START_REST_RATIO,
            start_trim: 0.0,
            repair: true,
            compact: None,
        }
    }
}

/// [`EvalParams`] that passed [`EvalParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedEvalParams(EvalParams);

impl CheckedEvalParams {
    /// The validated settings.
    pub fn get(&self) -> &EvalParams {
        &self.0
    }
}

impl EvalParams {
    /// Checks every range documented on the fields (and the model and SEDS settings). Errors:
    /// [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<CheckedEvalParams> {
        match &self.base {
            BaseChoice::Linear { rate } => ensure_positive("linear base rate", *rate)?,
            BaseChoice::Seds(p) => {
                p.check()?;
            }
        }
        self.model.check()?;
        ensure_positive("evaluation scale", self.scale)?;
        ensure_positive("reach radius", self.reach_radius)?;
        ensure_positive("horizon factor", self.horizon_factor)?;
        ensure_positive("fair reach factor", self.fair_factor)?;
        if let Some(d) = &self.displaced {
            d.check()?;
        }
        if self.subsample == 0 {
            return Err(Error::OutOfRange { what: "subsample", value: 0.0, allowed: ">= 1" });
        }
        self.held_out_anchors.check()?;
        ensure_positive("held-out length scale", self.held_out_length_scale)?;
        ModelSettings { start_rest_ratio: self.held_out_start_rest_ratio, ..self.model }.check()?;
        crate::error::ensure_non_negative("start trim", self.start_trim)?;
        if let Some(t) = self.compact {
            crate::model::check_compact_tolerance(t)?;
        }
        Ok(CheckedEvalParams(self.clone()))
    }
}

/// Every `subsample`-th `(x, xdot)` of every demonstration, normalised: `((x - x*) / s, xdot / s)`.
/// O(total samples / subsample).
pub fn normalised_samples(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
) -> Vec<Vec<([f64; 2], [f64; 2])>> {
    let p = params.get();
    demos
        .iter()
        .map(|d| {
            d.pos
                .iter()
                .zip(&d.vel)
                .step_by(p.subsample)
                .map(|(x, v)| {
                    let u = [(x[0] - attractor[0]) / p.scale, (x[1] - attractor[1]) / p.scale];
                    (u, [v[0] / p.scale, v[1] / p.scale])
                })
                .collect()
        })
        .collect()
}

/// Step 1: the base system in data units, attractor `x*`. Linear: O(1); SEDS: the cost of
/// [`Seds::fit`] on the subsampled data. Errors: too few samples, SEDS failures.
pub fn fit_base(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
) -> Result<Scaled<BaseDynamics>> {
    let p = params.get();
    let base = match &p.base {
        BaseChoice::Linear { rate } => BaseDynamics::Linear(LinearDynamics::planar(*rate, 0.0, [0.0, 0.0])?),
        BaseChoice::Seds(seds) => {
            let pairs: Vec<_> = normalised_samples(demos, attractor, params).concat();
            let data = TrainingSet::from_pairs(&pairs, [0.0, 0.0])?;
            let (model, _) = Seds::fit(&data, &seds.check()?)?;
            BaseDynamics::Seds(model)
        }
    };
    Scaled::new(base, p.scale, attractor.to_vec())
}

/// A GP-MDS model trained on demonstrations, in data units, with its selection counts.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The reshaped system (wraps the [`GpMds`] in normalised units).
    pub model: Scaled<GpMds>,
    /// Samples offered to the model.
    pub collected: usize,
    /// Samples the selection kept (the training-set size M).
    pub selected: usize,
}

impl Trained {
    /// Training inputs in data units, in insertion order. O(M).
    pub fn training_points(&self) -> Vec<[f64; 2]> {
        let m = self.model.inner();
        let (s, c) = (self.model.scale(), self.model.offset());
        (0..m.len())
            .map(|i| {
                let x = m.training_point(i).0;
                [c[0] + s * x[0], c[1] + s * x[1]]
            })
            .collect()
    }
}

/// Step 2: trains GP-MDS over `base` (from [`fit_base`]); one stroke per demonstration, every
/// `subsample`-th sample offered in time order. Cost: one [`GpMds::offer`] per offered sample,
/// O(M^2) per selected one.
pub fn train_gpmds(
    base: &Scaled<BaseDynamics>,
    demos: &[Demonstration2],
    params: &CheckedEvalParams,
) -> Result<Trained> {
    let p = params.get();
    let attractor = [base.offset()[0], base.offset()[1]];
    let mut model = GpMds::new(base.inner().clone(), p.model)?;
    let collected = train_into(&mut model, demos, attractor, params)?;
    let selected = model.len();
    Ok(Trained { model: Scaled::new(model, p.scale, attractor.to_vec())?, collected, selected })
}

/// [`offer_demonstrations`], then the compaction of [`EvalParams::compact`] if asked for: what both
/// protocols train with. Returns the number offered. Cost: theirs.
pub(crate) fn train_into(
    model: &mut GpMds,
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
) -> Result<usize> {
    let collected = offer_demonstrations(model, demos, attractor, params)?;
    if let Some(tolerance) = params.get().compact {
        model.compact(tolerance)?;
    }
    Ok(collected)
}

/// The offering part of [`train_gpmds`] on an existing model: one stroke per demonstration (with its
/// median speed), every `subsample`-th normalised sample offered in time order; then, with
/// [`EvalParams::repair`], the same samples once more, one stroke per demonstration, each through
/// [`GpMds::offer_repair`]. Returns the number offered in the first pass. Cost: one [`GpMds::offer`]
/// (and one repair test) per offered sample, O(M^2) per selected one.
pub(crate) fn offer_demonstrations(
    model: &mut GpMds,
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
) -> Result<usize> {
    let p = params.get();
    let trim = p.start_trim / p.scale;
    // Each demonstration's offered samples (after the trim) and its median speed, for both passes.
    let strokes: Vec<_> = normalised_samples(demos, attractor, params)
        .into_iter()
        .map(|stroke| {
            let speed = median_speed(&stroke);
            let skip = start_trimmed(&stroke, trim);
            (stroke.into_iter().skip(skip).collect::<Vec<_>>(), speed)
        })
        .collect();
    let mut collected = 0;
    for (stroke, speed) in &strokes {
        model.begin_stroke();
        model.set_stroke_speed(*speed);
        for (u, v) in stroke {
            model.offer(u, v)?;
            collected += 1;
        }
    }
    if p.repair {
        for (stroke, speed) in &strokes {
            model.begin_stroke();
            model.set_stroke_speed(*speed);
            for (u, v) in stroke {
                model.offer_repair(u, v)?;
            }
        }
    }
    Ok(collected)
}

/// How many of a stroke's first samples lie less than `trim` (path length over the samples' steps,
/// same units) from its first sample ([`EvalParams::start_trim`]); 0 when `trim` is 0. O(n).
fn start_trimmed(stroke: &[([f64; 2], [f64; 2])], trim: f64) -> usize {
    if trim <= 0.0 {
        return 0;
    }
    let mut walked = 0.0;
    let steps = stroke.windows(2).map(|w| crate::integrate::distance(&w[0].0, &w[1].0));
    1 + steps
        .take_while(|&s| {
            walked += s;
            walked < trim
        })
        .count()
}

/// Median of `|xdot|` over a stroke's samples (0 for none). O(n log n).
fn median_speed(stroke: &[([f64; 2], [f64; 2])]) -> f64 {
    crate::demonstration::median_speed(stroke.iter().map(|(_, v)| v.as_slice()))
}

/// One reproduction: the rollout's points (data units, at times `i dt`) and why it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Reproduction {
    /// Points, the demonstration's start first.
    pub points: Vec<[f64; 2]>,
    /// Why the rollout stopped ([`Outcome::Reached`] = entered the reach ball).
    pub outcome: Outcome,
    /// Time at which it stopped (the time to reach if it reached), seconds.
    pub time: f64,
    /// The reproduced demonstration's duration `T_k`, seconds.
    pub duration: f64,
}

/// Metrics of one system on a set of demonstrations (means over the demonstrations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    /// Velocity RMSE ([`vrmse`]), data units / s.
    pub vrmse: f64,
    /// Mean directional error ([`edot`]), in [0, 2].
    pub edot: f64,
    /// DTW distance per demonstration sample, data units.
    pub dtwd: f64,
    /// Swept error area, data units².
    pub sea: f64,
    /// Reach counts and times of the reproductions (one per demonstration).
    pub reach: ReachStats,
}

impl Scores {
    /// Reproductions that reached the attractor ball within the horizon.
    pub fn reached(&self) -> usize {
        self.reach.reached
    }

    /// Reproductions run (one per demonstration).
    pub fn rollouts(&self) -> usize {
        self.reach.rollouts
    }

    /// Whether every reproduction reached the attractor.
    pub fn all_reached(&self) -> bool {
        self.reach.reached == self.reach.rollouts
    }
}

/// Reproduces `demo` with `field` (data units) from its first point: RK4 at the demonstration's mean
/// step `dt = (t_last - t_0) / (N - 1)`, horizon `horizon_factor (t_last - t_0)`, reach ball
/// `reach_radius`. Cost: at most `horizon_factor (N - 1) + 1` RK4 steps. Errors: fewer than 2 samples.
pub fn reproduce(
    field: &dyn Dynamics,
    demo: &Demonstration2,
    params: &CheckedEvalParams,
) -> Result<Reproduction> {
    let p = params.get();
    let (Some(first), Some(t0), Some(t1)) = (demo.pos.first(), demo.t.first(), demo.t.last()) else {
        return Err(Error::TooFewPoints { what: "demonstration samples", needed: 2, got: demo.len() });
    };
    let n = demo.len();
    if n < 2 {
        return Err(Error::TooFewPoints { what: "demonstration samples", needed: 2, got: n });
    }
    let duration = t1 - t0;
    let dt = duration / (n - 1) as f64;
    let horizon = p.horizon_factor * duration;
    let rollout_params = RolloutParams {
        method: Method::Rk4,
        step: dt,
        horizon,
        max_steps: (horizon / dt).ceil() as usize + 2,
        attractor_radius: p.reach_radius,
        escape_radius: f64::INFINITY,
    }
    .check()?;
    let r = rollout(field, first, &rollout_params)?;
    let points = r.iter_points().map(|q| [q[0], q[1]]).collect();
    let time = r.times().last().copied().unwrap_or(0.0);
    Ok(Reproduction { points, outcome: r.outcome(), time, duration })
}

/// DTWD of one reproduction: `dtw_distance(points, demo) / N` (all recorded points, i.e. up to
/// reaching or the horizon), data units. Cost O(len * N). Errors: an empty side.
pub fn dtwd(rep: &Reproduction, demo: &Demonstration2) -> Result<f64> {
    Ok(dtw_distance(&rep.points, &demo.pos)? / demo.len() as f64)
}

/// Step 3: scores `field` on `demos` (see the module docs for the definitions) and returns the
/// reproductions. Cost: O(sum N_k) field evaluations for Vrmse/e_dot, one [`reproduce`] per
/// demonstration and O(N_k * len) for each DTW.
pub fn score(
    field: &dyn Dynamics,
    demos: &[Demonstration2],
    params: &CheckedEvalParams,
) -> Result<(Scores, Vec<Reproduction>)> {
    let vrmse = vrmse(demos, field)?;
    let edot = edot(demos, field)?;
    let mut reproductions = Vec::with_capacity(demos.len());
    let (mut dtw_sum, mut sea, mut reach) = (0.0, 0.0, ReachStats::default());
    for demo in demos {
        let rep = reproduce(field, demo, params)?;
        dtw_sum += dtwd(&rep, demo)?;
        sea += swept_error_area(&same_times(&rep.points, demo.len()), &demo.pos)?;
        reach.add(&rep, params.get().fair_factor);
        reproductions.push(rep);
    }
    let k = demos.len() as f64;
    let scores = Scores { vrmse, edot, dtwd: dtw_sum / k, sea: sea / k, reach };
    Ok((scores, reproductions))
}

/// The first `n` points, the last one repeated if there are fewer. O(n).
fn same_times(points: &[[f64; 2]], n: usize) -> Vec<[f64; 2]> {
    let Some(&last) = points.last() else { return Vec::new() };
    points.iter().copied().chain(std::iter::repeat(last)).take(n).collect()
}

/// Base and GP-MDS scores of one data set, with the trained model and all reproductions (for plots).
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The base system, data units.
    pub base: Scaled<BaseDynamics>,
    /// The trained GP-MDS model.
    pub trained: Trained,
    /// Scores of the base alone.
    pub base_scores: Scores,
    /// Scores of GP-MDS.
    pub gpmds_scores: Scores,
    /// Reproductions by the base, one per demonstration.
    pub base_reproductions: Vec<Reproduction>,
    /// Reproductions by GP-MDS, one per demonstration.
    pub gpmds_reproductions: Vec<Reproduction>,
    /// Displaced-start convergence of the base (`None` if [`EvalParams::displaced`] is `None`).
    pub base_convergence: Option<Convergence>,
    /// Displaced-start convergence of GP-MDS.
    pub gpmds_convergence: Option<Convergence>,
}

/// Steps 1–3 in one call ([`fit_base`], [`train_gpmds`], [`score`] for both systems). Use the steps
/// directly to time training.
pub fn evaluate(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
) -> Result<Evaluation> {
    let base = fit_base(demos, attractor, params)?;
    let trained = train_gpmds(&base, demos, params)?;
    assess(base, trained, demos, params)
}

/// Steps 3 and 4 for both systems, packaged. Cost: two [`score`] calls and, if
/// [`EvalParams::displaced`] is set, two [`displaced::convergence`] calls.
pub fn assess(
    base: Scaled<BaseDynamics>,
    trained: Trained,
    demos: &[Demonstration2],
    params: &CheckedEvalParams,
) -> Result<Evaluation> {
    let (base_scores, base_reproductions) = score(&base, demos, params)?;
    let (gpmds_scores, gpmds_reproductions) = score(&trained.model, demos, params)?;
    let p = params.get();
    let converge = |field: &dyn Dynamics| {
        p.displaced.as_ref().map(|d| displaced::convergence(field, demos, p.reach_radius, d)).transpose()
    };
    let base_convergence = converge(&base)?;
    let gpmds_convergence = converge(&trained.model)?;
    Ok(Evaluation {
        base,
        trained,
        base_scores,
        gpmds_scores,
        base_reproductions,
        gpmds_reproductions,
        base_convergence,
        gpmds_convergence,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_times_pads_and_truncates() {
        let p = [[0.0, 0.0], [1.0, 1.0]];
        assert_eq!(same_times(&p, 3), vec![[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]);
        assert_eq!(same_times(&p, 1), vec![[0.0, 0.0]]);
        assert!(same_times(&[], 2).is_empty());
    }

    #[test]
    fn the_start_trim_skips_the_first_stretch_of_path() {
        let stroke: Vec<_> = (0..6).map(|i| ([i as f64 * 0.5, 0.0], [1.0, 0.0])).collect();
        assert_eq!(start_trimmed(&stroke, 0.0), 0);
        assert_eq!(start_trimmed(&stroke, 0.4), 1, "the first sample is at path length 0");
        assert_eq!(start_trimmed(&stroke, 1.0), 2, "a sample at exactly the trim is kept");
        assert_eq!(start_trimmed(&stroke, 1.2), 3);
        assert_eq!(start_trimmed(&stroke, 99.0), 6, "a short stroke is trimmed away");
    }

    #[test]
    fn trimmed_samples_are_neither_offered_nor_collected() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.02).collect();
        let pos = t.iter().map(|&t| [2.0 - t, 0.3 * (3.0 * t).sin()]).collect();
        let demo = Demonstration2::from_positions(t.clone(), pos).unwrap();
        let with = |trim| {
            let params =
                EvalParams { scale: 1.0, start_trim: trim, ..EvalParams::default() }.check().unwrap();
            let base = fit_base(std::slice::from_ref(&demo), [0.0, 0.0], &params).unwrap();
            let mut model = GpMds::new(base.inner().clone(), params.get().model).unwrap();
            let n =
                offer_demonstrations(&mut model, std::slice::from_ref(&demo), [0.0, 0.0], &params).unwrap();
            (n, model)
        };
        let (all, _) = with(0.0);
        let (trimmed, model) = with(0.5);
        assert_eq!(all, 20, "every 5th of 100 samples");
        assert!(trimmed < all && trimmed > 0, "{trimmed} of {all}");
        for i in 0..model.len() {
            let x = model.training_point(i).0;
            assert!(x[0] < 2.0 - 0.45, "row {i} at {x:?} lies in the trimmed first 0.5 of path");
        }
    }

    #[test]
    fn the_repair_pass_appends_rows_where_a_later_demonstration_turned_a_reproduced_one() {
        // Demonstration 1 runs straight at the attractor, as the linear base does; demonstration 2,
        // 0.1 beside it, weaves, and its rows turn the flow over demonstration 1.
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.02).collect();
        let straight = t.iter().map(|&t| [2.0 - t, 0.0]).collect();
        let weaving = t.iter().map(|&t| [2.0 - t, 0.1 + 0.3 * (3.0 * t).sin()]).collect();
        let demos = [
            Demonstration2::from_positions(t.clone(), straight).unwrap(),
            Demonstration2::from_positions(t.clone(), weaving).unwrap(),
        ];
        let trained = |repair| {
            let params = EvalParams { scale: 1.0, repair, ..EvalParams::default() }.check().unwrap();
            let base = fit_base(&demos, [0.0, 0.0], &params).unwrap();
            let mut model = GpMds::new(base.inner().clone(), params.get().model).unwrap();
            let n = offer_demonstrations(&mut model, &demos, [0.0, 0.0], &params).unwrap();
            (n, model)
        };
        let ((n1, one_pass), (n2, repaired)) = (trained(false), trained(true));
        assert_eq!(n1, n2, "the repair pass offers nothing new");
        assert!(repaired.len() > one_pass.len(), "{} rows, {} before", repaired.len(), one_pass.len());
        for i in 0..one_pass.len() {
            assert_eq!(repaired.training_point(i), one_pass.training_point(i), "row {i} of the first pass");
        }
        let mut on_straight = 0;
        for i in one_pass.len()..repaired.len() {
            let x = repaired.training_point(i).0;
            assert!(!repaired.is_funnel_row(i), "repair row {i} is a funnel row");
            let weave = 0.1 + 0.3 * (3.0 * (2.0 - x[0])).sin();
            assert!(
                x[1].abs() < 1e-12 || (x[1] - weave).abs() < 1e-9,
                "repair row {i} at {x:?} is no sample"
            );
            on_straight += usize::from(x[1].abs() < 1e-12);
        }
        assert!(on_straight > 0, "no repair on the straight demonstration");
    }

    #[test]
    fn invalid_settings_are_rejected() {
        let bad = [
            EvalParams { scale: 0.0, ..EvalParams::default() },
            EvalParams { subsample: 0, ..EvalParams::default() },
            EvalParams { reach_radius: f64::NAN, ..EvalParams::default() },
            EvalParams { horizon_factor: -1.0, ..EvalParams::default() },
            EvalParams { fair_factor: 0.0, ..EvalParams::default() },
            EvalParams {
                displaced: Some(DisplacedParams { ring_radius: -1.0, ..DisplacedParams::default() }),
                ..EvalParams::default()
            },
            EvalParams { base: BaseChoice::Linear { rate: 0.0 }, ..EvalParams::default() },
            EvalParams { held_out_length_scale: 0.0, ..EvalParams::default() },
            EvalParams { held_out_length_scale: f64::INFINITY, ..EvalParams::default() },
            EvalParams { start_trim: -1.0, ..EvalParams::default() },
            EvalParams { start_trim: f64::NAN, ..EvalParams::default() },
        ];
        for p in bad {
            assert!(p.check().is_err(), "{p:?}");
        }
        assert!(EvalParams::default().check().is_ok());
    }
}
