//! The held-out SEDS protocol (the seed's Fig. 3 use): a SEDS model learnt from all demonstrations
//! but one, then GP-MDS over it from the held-out demonstration alone.
//!
//! For a data set with demonstrations `1..K` and a held-out `k`:
//! 1. SEDS ([`crate::seds::Seds::fit`], the given [`SedsParams`]) on every `subsample`-th normalised
//!    sample of the `K - 1` others (as [`super::fit_base`] does with all of them);
//! 2. GP-MDS over it trained on demonstration `k` only ([`super::train_gpmds`]) with the protocol's own
//!    length scale ([`super::EvalParams::held_out_length_scale`]) and start rule
//!    ([`super::EvalParams::held_out_start_rest_ratio`]), after the optional [`Anchors`] from
//!    the others ([`super::EvalParams::held_out_anchors`], off by default);
//! 3. every demonstration reproduced by both systems ([`super::reproduce`], horizon
//!    `horizon_factor T_j`): DTWD of demonstration `k` (the **held-out** score), mean DTWD over the
//!    others (the **others** score), and the [`ReachStats`] of all `K` reproductions.
//!
//! A data set passes the three tests of issue 11 when, with means over the held-out choices:
//! held-out DTWD improves (`gpmds < seds`), the others stay within `1.2 seds + 0.5` data units, and no
//! fewer reproductions reach fairly than with SEDS alone.

use super::{
    BaseChoice, CheckedEvalParams, EvalParams, Evaluation, ReachStats, Trained, assess, dtwd, fit_base,
    offer_demonstrations, reproduce, train_into,
};
use crate::dynamics::{BaseDynamics, Dynamics};
use crate::error::{Error, Result};
use crate::model::GpMds;
use crate::recorded::Demonstration2;
use crate::scaling::Scaled;
use crate::seds::SedsParams;

/// Relative tolerance of the "others stay" test: GP-MDS's DTWD `<= OTHERS_FACTOR * seds + OTHERS_SLACK`.
pub const OTHERS_FACTOR: f64 = 1.2;
/// Absolute tolerance of the "others stay" test, data units (0.5 mm for LASA).
pub const OTHERS_SLACK: f64 = 0.5;

/// What GP-MDS holds before the held-out demonstration is offered (issue 11, "Held-out: anchors" in
/// EVALUATION.md). SEDS was fitted to the other demonstrations, so their samples are the base's own
/// training data, known wherever the held-out protocol stands for the seed's Fig. 3 use.
///
/// An *anchor* is a GP row `(u, theta = 0)` ([`GpMds::insert_trained`], no selection) at a
/// normalised sample `u` of another demonstration: `M(u) = I`, so the posterior mean is pulled to the
/// identity where the base is taken to be right, and the held-out correction cannot spread there at
/// full strength. Each other demonstration's anchors form one stroke of their own, so the funnel's skip
/// rule (no funnel row within its offset of another stroke's row) applies to them. Cost: one O(M^2)
/// insertion per anchor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Anchors {
    /// Nothing: GP-MDS learns from the held-out demonstration alone (the committed protocol).
    #[default]
    Off,
    /// theta = 0 at every `n`-th sample (`n >= 1`) of each other demonstration (`n = 5`: the samples
    /// SEDS was fitted to).
    Every(usize),
    /// theta = 0 at every `subsample`-th sample of the first and of the last `fraction` (in `(0, 0.5]`)
    /// of each other demonstration's samples (where LASA's starts fan out and failures begin).
    Ends(f64),
    /// The other demonstrations offered first as ordinary demonstrations ([`super::train_gpmds`]'s
    /// strokes: selection, funnel and rest rule as usual, so their rows carry the modulation from
    /// SEDS to the recorded velocity), then the held-out one.
    Offer,
}

impl Anchors {
    /// Errors: [`Error::OutOfRange`] for `Every(0)` or an `Ends` fraction outside `(0, 0.5]`. O(1).
    pub fn check(&self) -> Result<()> {
        match *self {
            Anchors::Every(0) => Err(Error::OutOfRange { what: "anchor step", value: 0.0, allowed: ">= 1" }),
            Anchors::Ends(f) if !(f > 0.0 && f <= 0.5) => {
                Err(Error::OutOfRange { what: "anchor end fraction", value: f, allowed: "(0, 0.5]" })
            }
            _ => Ok(()),
        }
    }

    /// Puts the anchors from `others` into `model` (normalised units about `attractor`); returns
    /// the number of GP rows it holds afterwards. Errors: those of the insertions and offers.
    fn insert(
        &self,
        model: &mut GpMds,
        others: &[Demonstration2],
        attractor: [f64; 2],
        params: &CheckedEvalParams,
    ) -> Result<usize> {
        let p = params.get();
        let zero = vec![0.0; model.modulation().theta_len()];
        let anchor_at = |model: &mut GpMds, x: &[f64; 2]| {
            let u = [(x[0] - attractor[0]) / p.scale, (x[1] - attractor[1]) / p.scale];
            model.insert_trained(&u, &zero)
        };
        match *self {
            Anchors::Off => {}
            Anchors::Every(n) => {
                for demo in others {
                    model.begin_stroke();
                    for x in demo.pos.iter().step_by(n) {
                        anchor_at(model, x)?;
                    }
                }
            }
            Anchors::Ends(fraction) => {
                for demo in others {
                    model.begin_stroke();
                    let len = demo.pos.len();
                    let end = (fraction * len as f64).ceil() as usize;
                    for (i, x) in demo.pos.iter().enumerate().step_by(p.subsample) {
                        if i < end || i + end >= len {
                            anchor_at(model, x)?;
                        }
                    }
                }
            }
            Anchors::Offer => {
                offer_demonstrations(model, others, attractor, params)?;
            }
        }
        Ok(model.len())
    }
}

/// The result of one held-out choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldOutRun {
    /// Index of the held-out demonstration (0-based).
    pub held_out: usize,
    /// DTWD of the held-out demonstration's reproduction by SEDS.
    pub held_out_seds: f64,
    /// The same by SEDS + GP-MDS.
    pub held_out_gpmds: f64,
    /// Mean DTWD of the other demonstrations' reproductions by SEDS.
    pub others_seds: f64,
    /// The same by SEDS + GP-MDS.
    pub others_gpmds: f64,
    /// Reach statistics of all `K` reproductions by SEDS.
    pub reach_seds: ReachStats,
    /// The same by SEDS + GP-MDS.
    pub reach_gpmds: ReachStats,
    /// Samples offered to GP-MDS (from the held-out demonstration).
    pub collected: usize,
    /// GP rows the held-out demonstration added (its selected samples and their funnel rows, net of
    /// rows it displaced); the [`Anchors`] are not counted.
    pub selected: usize,
    /// GP rows before the held-out demonstration was offered ([`Anchors`]; 0 when off).
    pub anchors: usize,
}

/// Held-out runs of one data set, their means and the three tests.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOutSummary {
    /// One entry per held-out choice.
    pub runs: Vec<HeldOutRun>,
    /// Mean over the runs of [`HeldOutRun::held_out_seds`].
    pub held_out_seds: f64,
    /// Mean over the runs of [`HeldOutRun::held_out_gpmds`].
    pub held_out_gpmds: f64,
    /// Mean over the runs of [`HeldOutRun::others_seds`].
    pub others_seds: f64,
    /// Mean over the runs of [`HeldOutRun::others_gpmds`].
    pub others_gpmds: f64,
    /// Reach statistics summed over the runs, SEDS.
    pub reach_seds: ReachStats,
    /// Reach statistics summed over the runs, SEDS + GP-MDS.
    pub reach_gpmds: ReachStats,
}

impl HeldOutSummary {
    /// Means and sums over `runs`. Errors: [`Error::TooFewPoints`] for no runs. O(runs).
    pub fn new(runs: Vec<HeldOutRun>) -> Result<Self> {
        if runs.is_empty() {
            return Err(Error::TooFewPoints { what: "held-out runs", needed: 1, got: 0 });
        }
        let n = runs.len() as f64;
        let mean = |f: fn(&HeldOutRun) -> f64| runs.iter().map(f).sum::<f64>() / n;
        let (mut reach_seds, mut reach_gpmds) = (ReachStats::default(), ReachStats::default());
        for r in &runs {
            reach_seds.merge(&r.reach_seds);
            reach_gpmds.merge(&r.reach_gpmds);
        }
        Ok(Self {
            held_out_seds: mean(|r| r.held_out_seds),
            held_out_gpmds: mean(|r| r.held_out_gpmds),
            others_seds: mean(|r| r.others_seds),
            others_gpmds: mean(|r| r.others_gpmds),
            reach_seds,
            reach_gpmds,
            runs,
        })
    }

    /// Held-out DTWD improved: `held_out_gpmds < held_out_seds`.
    pub fn held_out_improved(&self) -> bool {
        self.held_out_gpmds < self.held_out_seds
    }

    /// The others stayed: `others_gpmds <= OTHERS_FACTOR * others_seds + OTHERS_SLACK`.
    pub fn others_kept(&self) -> bool {
        self.others_gpmds <= OTHERS_FACTOR * self.others_seds + OTHERS_SLACK
    }

    /// No fewer reproductions reached fairly with GP-MDS than with SEDS alone.
    pub fn reach_kept(&self) -> bool {
        self.reach_gpmds.fair >= self.reach_seds.fair
    }
}

/// One held-out run (steps 1–3 of the module docs) for demonstration `k` (0-based), with `seds` as
/// the base's settings and everything else from `params` (its own base choice is ignored).
///
/// Cost: one SEDS fit on `(K - 1) N / subsample` samples (about 130 ms for a LASA shape), one
/// [`train_gpmds`] on `N / subsample` samples, `2K` reproductions and their DTWs (O(N^2) each).
/// Errors: `k >= K`, fewer than 2 demonstrations, and those of the steps.
pub fn held_out_run(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
    seds: &SedsParams,
    k: usize,
) -> Result<HeldOutRun> {
    if demos.len() < 2 {
        return Err(Error::TooFewPoints {
            what: "demonstrations for a held-out run",
            needed: 2,
            got: demos.len(),
        });
    }
    let (params, base, trained, anchors) = held_out_systems(demos, attractor, params, seds, k)?;
    let fair = params.get().fair_factor;
    let score = |field: &dyn Dynamics| -> Result<(f64, f64, ReachStats)> {
        let (mut held_out, mut others, mut reach) = (0.0, 0.0, ReachStats::default());
        for (j, demo) in demos.iter().enumerate() {
            let rep = reproduce(field, demo, &params)?;
            reach.add(&rep, fair);
            let d = dtwd(&rep, demo)?;
            if j == k {
                held_out = d;
            } else {
                others += d;
            }
        }
        Ok((held_out, others / (demos.len() - 1) as f64, reach))
    };
    let (held_out_seds, others_seds, reach_seds) = score(&base)?;
    let (held_out_gpmds, others_gpmds, reach_gpmds) = score(&trained.model)?;
    Ok(HeldOutRun {
        held_out: k,
        held_out_seds,
        held_out_gpmds,
        others_seds,
        others_gpmds,
        reach_seds,
        reach_gpmds,
        collected: trained.collected,
        selected: trained.selected,
        anchors,
    })
}

/// The systems of one held-out run for a figure: SEDS from all demonstrations but `k`, GP-MDS over
/// it from demonstration `k`, and both reproducing all `K` demonstrations ([`super::assess`], no
/// displaced starts). Same cost and errors as [`held_out_run`].
pub fn held_out_evaluation(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
    seds: &SedsParams,
    k: usize,
) -> Result<Evaluation> {
    let no_displaced = EvalParams { displaced: None, ..params.get().clone() }.check()?;
    let (params, base, trained, _) = held_out_systems(demos, attractor, &no_displaced, seds, k)?;
    assess(base, trained, demos, &params)
}

/// Steps 1 and 2 of the module docs for held-out demonstration `k`: the settings with `seds` as the
/// base, SEDS fitted on the others and GP-MDS trained over it on demonstration `k` after the
/// [`Anchors`] of the settings, and the number of GP rows those took. [`Trained::selected`] counts the
/// held-out demonstration's rows only. Errors: `k` out of range, and those of the steps.
fn held_out_systems(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
    seds: &SedsParams,
    k: usize,
) -> Result<(CheckedEvalParams, Scaled<BaseDynamics>, Trained, usize)> {
    let Some(held) = demos.get(k) else {
        return Err(Error::IndexOutOfBounds { index: k, len: demos.len() });
    };
    let params = EvalParams { base: BaseChoice::Seds(seds.clone()), ..params.get().clone() }.check()?;
    let others: Vec<Demonstration2> =
        demos.iter().enumerate().filter(|&(j, _)| j != k).map(|(_, d)| d.clone()).collect();
    let base = fit_base(&others, attractor, &params)?;
    let p = params.get();
    let mut settings = p.model;
    settings.gp.length_scale = p.held_out_length_scale;
    settings.start_rest_ratio = p.held_out_start_rest_ratio;
    let mut model = GpMds::new(base.inner().clone(), settings)?;
    let anchors = p.held_out_anchors.insert(&mut model, &others, attractor, &params)?;
    let collected = train_into(&mut model, std::slice::from_ref(held), attractor, &params)?;
    let selected = model.len().saturating_sub(anchors);
    let model = Scaled::new(model, p.scale, attractor.to_vec())?;
    Ok((params, base, Trained { model, collected, selected }, anchors))
}

/// [`held_out_run`] for every `k` in `which` (all demonstrations if `None`), summarised. Cost: one run
/// per choice. Errors: those of the runs, no choice.
pub fn held_out(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
    seds: &SedsParams,
    which: Option<&[usize]>,
) -> Result<HeldOutSummary> {
    let all: Vec<usize> = (0..demos.len()).collect();
    let ks = which.unwrap_or(&all);
    let runs = ks.iter().map(|&k| held_out_run(demos, attractor, params, seds, k)).collect::<Result<_>>()?;
    HeldOutSummary::new(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seds::ComponentCount;

    /// Three straight-in demonstrations plus one that bends by a quarter turn before coming in.
    fn demos() -> Vec<Demonstration2> {
        let n = 200;
        let t: Vec<f64> = (0..n).map(|i| 2.0 * i as f64 / (n - 1) as f64).collect();
        let straight = |a: f64| {
            let pos = t.iter().map(|&t| {
                let r = 1.0 - t / 2.0;
                [r * a.cos(), r * a.sin()]
            });
            Demonstration2::from_positions(t.clone(), pos.collect()).unwrap()
        };
        let curl = {
            let pos = t.iter().map(|&t| {
                let s = t / 2.0;
                let (r, a) = (1.0 - s, -1.0 + 1.6 * s);
                [r * a.cos(), r * a.sin()]
            });
            Demonstration2::from_positions(t.clone(), pos.collect()).unwrap()
        };
        vec![straight(0.5), straight(0.8), straight(1.1), curl]
    }

    fn setting() -> (CheckedEvalParams, SedsParams) {
        let params = EvalParams { scale: 1.0, reach_radius: 0.02, ..EvalParams::default() }.check().unwrap();
        let seds =
            SedsParams { components: ComponentCount::Fixed(1), max_iterations: 40, ..SedsParams::default() };
        (params, seds)
    }

    #[test]
    fn the_held_out_demonstration_is_learnt_and_the_others_kept() {
        let demos = demos();
        let (params, seds) = setting();
        let run = held_out_run(&demos, [0.0, 0.0], &params, &seds, 3).unwrap();
        assert_eq!(run.held_out, 3);
        assert_eq!(run.collected, 40, "every 5th of the held-out demonstration's 200 samples");
        assert!(run.selected >= 1 && run.selected < run.collected);
        assert_eq!((run.reach_seds.rollouts, run.reach_gpmds.rollouts), (4, 4));
        assert!(
            run.held_out_gpmds < 0.7 * run.held_out_seds,
            "held-out {} vs SEDS {}",
            run.held_out_gpmds,
            run.held_out_seds
        );
        let s = HeldOutSummary::new(vec![run]).unwrap();
        assert!(s.held_out_improved());
        assert!(s.others_kept(), "others {} vs SEDS {}", s.others_gpmds, s.others_seds);
    }

    #[test]
    fn the_held_out_model_has_the_protocol_s_own_length_scale() {
        let demos = demos();
        let (params, seds) = setting();
        let with = |l| EvalParams { held_out_length_scale: l, ..params.get().clone() }.check().unwrap();
        let (_, _, narrow, _) = held_out_systems(&demos, [0.0, 0.0], &with(0.05), &seds, 3).unwrap();
        let (_, _, wide, _) = held_out_systems(&demos, [0.0, 0.0], &with(0.3), &seds, 3).unwrap();
        assert_eq!(narrow.model.inner().settings().gp.length_scale, 0.05);
        assert_eq!(wide.model.inner().settings().gp.length_scale, 0.3);
        assert_eq!(params.get().model.gp.length_scale, 0.2, "the main protocol's is untouched");
        assert!(
            narrow.selected > wide.selected,
            "a narrower kernel covers less per row: {} vs {} rows",
            narrow.selected,
            wide.selected
        );
    }

    #[test]
    fn the_held_out_demonstration_s_acceleration_from_rest_is_not_learnt() {
        let mut demos = demos();
        // The curl again, setting off from rest: its path parameter grows as t^2 over the first
        // quarter of its duration, then at a constant rate.
        let n = 200;
        let t: Vec<f64> = (0..n).map(|i| 2.0 * i as f64 / (n - 1) as f64).collect();
        let path = |t: f64| {
            let s = if t < 0.5 { t * t } else { t - 0.25 } / 1.75;
            let (r, a) = (1.0 - s, -1.0 + 1.6 * s);
            [r * a.cos(), r * a.sin()]
        };
        demos[3] = Demonstration2::from_positions(t.clone(), t.iter().map(|&t| path(t)).collect()).unwrap();
        let (params, seds) = setting();
        let with = |r| EvalParams { held_out_start_rest_ratio: r, ..params.get().clone() }.check().unwrap();
        let (_, _, off, _) = held_out_systems(&demos, [0.0, 0.0], &with(0.0), &seds, 3).unwrap();
        let (_, _, on, _) = held_out_systems(&demos, [0.0, 0.0], &with(0.8), &seds, 3).unwrap();
        assert_eq!(on.model.inner().settings().start_rest_ratio, 0.8);
        assert_eq!(params.get().model.start_rest_ratio, 0.0, "the main protocol's rule is off");
        assert_eq!(params.get().held_out_start_rest_ratio, super::super::HELD_OUT_START_REST_RATIO);
        // Until the pen reaches 0.8 of its median speed (t = 0.4 at the latest here) nothing of the
        // start is learnt; without the rule, rows are learnt there.
        let start = path(0.0);
        let near_start = |tr: &Trained| {
            tr.training_points().iter().filter(|p| (p[0] - start[0]).hypot(p[1] - start[1]) < 0.08).count()
        };
        assert!(near_start(&off) > 0, "without the rule the start is learnt");
        assert_eq!(near_start(&on), 0, "with it, the start is at rest");
        assert!(on.selected < off.selected, "{} vs {} rows", on.selected, off.selected);
        assert_eq!(on.collected, off.collected, "the start is offered (and judged at rest)");
        assert!(EvalParams { held_out_start_rest_ratio: 1.5, ..params.get().clone() }.check().is_err());
    }

    #[test]
    fn the_figure_evaluation_matches_the_run() {
        let demos = demos();
        let (params, seds) = setting();
        let eval = held_out_evaluation(&demos, [0.0, 0.0], &params, &seds, 3).unwrap();
        let run = held_out_run(&demos, [0.0, 0.0], &params, &seds, 3).unwrap();
        assert_eq!(eval.gpmds_reproductions.len(), demos.len());
        assert_eq!((eval.trained.collected, eval.trained.selected), (run.collected, run.selected));
        assert!(eval.gpmds_convergence.is_none(), "figures skip the displaced starts");
        let held = dtwd(&eval.gpmds_reproductions[3], &demos[3]).unwrap();
        assert!((held - run.held_out_gpmds).abs() < 1e-9, "{held} vs {}", run.held_out_gpmds);
        assert!(held_out_evaluation(&demos, [0.0, 0.0], &params, &seds, 4).is_err());
    }

    #[test]
    fn anchors_enter_the_gp_before_the_held_out_demonstration() {
        let demos = demos();
        let (params, seds) = setting();
        let with =
            |anchors| EvalParams { held_out_anchors: anchors, ..params.get().clone() }.check().unwrap();
        let (_, _, plain, none) = held_out_systems(&demos, [0.0, 0.0], &params, &seds, 3).unwrap();
        assert_eq!(none, 0);
        assert_eq!(plain.selected, plain.model.inner().len());
        // Every 5th of the three others' 200 samples: 3 x 40 rows at their positions, theta = 0.
        let (_, _, trained, anchors) =
            held_out_systems(&demos, [0.0, 0.0], &with(Anchors::Every(5)), &seds, 3).unwrap();
        let model = trained.model.inner();
        assert_eq!(anchors, 120);
        assert_eq!(model.len(), anchors + trained.selected);
        assert!(trained.selected >= 1, "the held-out demonstration still adds rows");
        let expected = demos[..3].iter().flat_map(|d| d.pos.iter().step_by(5));
        for (i, x) in expected.enumerate() {
            let (u, theta) = model.training_point(i);
            assert_eq!(u, x.as_slice(), "anchor {i} at its sample (scale 1, attractor 0)");
            assert!(theta.iter().all(|&t| t == 0.0), "anchor {i}: theta {theta:?}");
        }
        assert!((anchors..model.len()).any(|i| model.training_point(i).1[0] != 0.0));
        // The first and last 15% (30 of 200 samples) at every 5th sample: 6 + 6 per demonstration.
        let (_, _, _, ends) =
            held_out_systems(&demos, [0.0, 0.0], &with(Anchors::Ends(0.15)), &seds, 3).unwrap();
        assert_eq!(ends, 3 * 12);
        // Offered as demonstrations: the selection keeps some, each with its SEDS-to-data target.
        let (_, _, offered, rows) =
            held_out_systems(&demos, [0.0, 0.0], &with(Anchors::Offer), &seds, 3).unwrap();
        assert!((1..120).contains(&rows), "{rows} rows from the others");
        assert!((0..rows).any(|i| offered.model.inner().training_point(i).1[0] != 0.0));
        let run = held_out_run(&demos, [0.0, 0.0], &with(Anchors::Every(5)), &seds, 3).unwrap();
        assert_eq!((run.anchors, run.selected), (120, trained.selected));
        assert!(EvalParams { held_out_anchors: Anchors::Every(0), ..params.get().clone() }.check().is_err());
        assert!(EvalParams { held_out_anchors: Anchors::Ends(0.6), ..params.get().clone() }.check().is_err());
    }

    #[test]
    fn summaries_average_runs_and_apply_the_tests() {
        let reach = |fair| ReachStats { rollouts: 4, reached: fair, fair, ..ReachStats::default() };
        let run = |k, h: f64, o: f64, fair| HeldOutRun {
            held_out: k,
            held_out_seds: 2.0,
            held_out_gpmds: h,
            others_seds: 1.0,
            others_gpmds: o,
            reach_seds: reach(4),
            reach_gpmds: reach(fair),
            collected: 10,
            selected: 3,
            anchors: 0,
        };
        let s = HeldOutSummary::new(vec![run(0, 1.0, 1.4, 4), run(1, 2.0, 1.6, 4)]).unwrap();
        assert!((s.held_out_gpmds - 1.5).abs() < 1e-12 && (s.others_gpmds - 1.5).abs() < 1e-12);
        assert!(s.held_out_improved() && s.others_kept() && s.reach_kept());
        assert_eq!((s.reach_gpmds.fair, s.reach_gpmds.rollouts), (8, 8));
        let worse = HeldOutSummary::new(vec![run(0, 2.5, 1.8, 3)]).unwrap();
        assert!(!worse.held_out_improved() && !worse.others_kept() && !worse.reach_kept());
        assert!(HeldOutSummary::new(Vec::new()).is_err());
        let (params, seds) = setting();
        assert!(held_out_run(&demos(), [0.0, 0.0], &params, &seds, 4).is_err());
        assert!(held_out_run(&demos()[..1], [0.0, 0.0], &params, &seds, 0).is_err());
    }
}
