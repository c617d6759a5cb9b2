//! The held-out SEDS protocol (the seed's Fig. 3 use): a SEDS model learnt from all demonstrations
//! but one, then GP-MDS over it from the held-out demonstration alone.
//!
//! For a data set with demonstrations `1..K` and a held-out `k`:
//! 1. SEDS ([`crate::seds::Seds::fit`], the given [`SedsParams`]) on every `subsample`-th normalised
//!    sample of the `K - 1` others (as [`super::fit_base`] does with all of them);
//! 2. GP-MDS over it trained on demonstration `k` only ([`super::train_gpmds`]);
//! 3. every demonstration reproduced by both systems ([`super::reproduce`], horizon
//!    `horizon_factor T_j`): DTWD of demonstration `k` (the **held-out** score), mean DTWD over the
//!    others (the **others** score), and the [`ReachStats`] of all `K` reproductions.
//!
//! A data set passes the three tests of issue 11 when, with means over the held-out choices:
//! held-out DTWD improves (`gpmds < seds`), the others stay within `1.2 seds + 0.5` data units, and no
//! fewer reproductions reach fairly than with SEDS alone.

use super::{
    BaseChoice, CheckedEvalParams, EvalParams, Evaluation, ReachStats, Trained, assess, dtwd, fit_base,
    reproduce, train_gpmds,
};
use crate::dynamics::{BaseDynamics, Dynamics};
use crate::error::{Error, Result};
use crate::recorded::Demonstration2;
use crate::scaling::Scaled;
use crate::seds::SedsParams;

/// Relative tolerance of the "others stay" test: GP-MDS's DTWD `<= OTHERS_FACTOR * seds + OTHERS_SLACK`.
pub const OTHERS_FACTOR: f64 = 1.2;
/// Absolute tolerance of the "others stay" test, data units (0.5 mm for LASA).
pub const OTHERS_SLACK: f64 = 0.5;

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
    /// Samples it selected.
    pub selected: usize,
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
    let (params, base, trained) = held_out_systems(demos, attractor, params, seds, k)?;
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
    let (params, base, trained) = held_out_systems(demos, attractor, &no_displaced, seds, k)?;
    assess(base, trained, demos, &params)
}

/// Steps 1 and 2 of the module docs for held-out demonstration `k`: the settings with `seds` as the
/// base, SEDS fitted on the others and GP-MDS trained over it on demonstration `k`. Errors: `k`
/// out of range, and those of the steps.
fn held_out_systems(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    params: &CheckedEvalParams,
    seds: &SedsParams,
    k: usize,
) -> Result<(CheckedEvalParams, Scaled<BaseDynamics>, Trained)> {
    let Some(held) = demos.get(k) else {
        return Err(Error::IndexOutOfBounds { index: k, len: demos.len() });
    };
    let params = EvalParams { base: BaseChoice::Seds(seds.clone()), ..params.get().clone() }.check()?;
    let others: Vec<Demonstration2> =
        demos.iter().enumerate().filter(|&(j, _)| j != k).map(|(_, d)| d.clone()).collect();
    let base = fit_base(&others, attractor, &params)?;
    let trained = train_gpmds(&base, std::slice::from_ref(held), &params)?;
    Ok((params, base, trained))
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
