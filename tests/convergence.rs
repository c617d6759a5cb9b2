//! The convergence map: verdicts per cell, the resumable job and the keyed tracker.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod test_fields;

use gpmds::convergence::{
    CellVerdict, ConvergenceJob, ConvergenceParams, ConvergenceTracker, base_time_scale,
};
use gpmds::dynamics::{Dynamics, LinearDynamics, Preset, PresetDynamics};
use gpmds::geometry::Rect;

fn square() -> Rect {
    Rect::new([-2.0, -1.5], [2.0, 1.5]).unwrap()
}

fn job(rect: Rect, n: usize, time_scale: f64) -> ConvergenceJob {
    ConvergenceJob::new(rect, n, n, time_scale, &ConvergenceParams::default().check().unwrap()).unwrap()
}

#[test]
fn every_cell_of_a_stable_base_reaches_and_the_horizon_follows_its_time_scale() {
    let mut systems: Vec<Box<dyn Dynamics>> =
        vec![Box::new(LinearDynamics::planar(1.0, 0.5, [0.2, 0.1]).unwrap())];
    for p in Preset::ALL {
        systems.push(Box::new(PresetDynamics::new(p, [0.2, 0.1]).unwrap()));
    }
    for sys in &systems {
        let t = base_time_scale(sys.as_ref(), &square(), 0.05).unwrap();
        let mut job = job(square(), 12, t);
        let progress = job.advance(sys.as_ref(), |_| true);
        assert!(progress.finished() && progress.total == 144);
        let map = job.map().unwrap();
        assert_eq!(map.counts().reached, 144, "{:?}", map.counts());
        assert!((map.horizon() - 3.0 * t).abs() < 1e-12);
    }
    // A slower base has a longer time scale, in proportion.
    let fast = LinearDynamics::planar(2.0, 0.0, [0.0, 0.0]).unwrap();
    let slow = LinearDynamics::planar(0.5, 0.0, [0.0, 0.0]).unwrap();
    let (tf, ts) =
        (base_time_scale(&fast, &square(), 0.05).unwrap(), base_time_scale(&slow, &square(), 0.05).unwrap());
    assert!((ts / tf - 4.0).abs() < 0.1, "{tf} {ts}");
    // ln(|corner| / r) / rate for a node (up to where the last adaptive step ends).
    assert!((tf - (2.5f64 / 0.05).ln() / 2.0).abs() < 0.03, "{tf}");
}

#[test]
fn cells_around_a_limit_cycle_are_marked_cycle() {
    // Hopf: unstable focus at c (the declared attractor), stable limit cycle of radius 1 around it.
    let hopf = test_fields::Hopf { c: [0.0, 0.0] };
    let rect = Rect::new([-1.6, -1.6], [1.6, 1.6]).unwrap();
    let mut job = job(rect, 8, 4.0);
    job.advance(&hopf, |_| true);
    let map = job.map().unwrap();
    // Every cell centre is off the focus and outside the ball: all are drawn onto the cycle.
    assert_eq!(map.counts().cycle, 64, "{:?}", map.counts());
    assert_eq!(map.verdict_at([0.3, 0.3]), Some(CellVerdict::Cycle));
    assert_eq!(map.verdict_at([5.0, 0.0]), None);
}

#[test]
fn a_spurious_node_stalls_and_a_slow_spiral_is_too_slow() {
    // Stable nodes at x = 0 (the attractor) and x = 2, a saddle at x = 1 between them.
    let extra = test_fields::Extra { c: [0.0, 0.0], three: true };
    let rect = Rect::new([-0.5, -0.5], [2.5, 0.5]).unwrap();
    let mut nodes =
        ConvergenceJob::new(rect, 6, 2, 5.0, &ConvergenceParams::default().check().unwrap()).unwrap();
    nodes.advance(&extra, |_| true);
    let map = nodes.map().unwrap();
    for j in 0..2 {
        assert_eq!(map.verdict(0, j), Some(CellVerdict::Reached));
        assert_eq!(map.verdict(5, j), Some(CellVerdict::Stall), "x = 2.25 ends at rest at x = 2");
    }
    // Per turn |x| shrinks by exp(-0.05 * 2 pi) ~ 0.73: it converges, just not within 3 T.
    let spiral = LinearDynamics::planar(0.05, 20f64.atan(), [0.0, 0.0]).unwrap();
    let mut slow = job(square(), 4, 8.0);
    slow.advance(&spiral, |_| true);
    let counts = slow.map().unwrap().counts();
    assert_eq!(counts.too_slow, 16, "{counts:?}");
    assert_eq!(counts.failing(), 16);
}

#[test]
fn an_unfinished_job_reports_progress_and_resuming_gives_the_batch_result() {
    let sys = LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap();
    let t = base_time_scale(&sys, &square(), 0.05).unwrap();
    let mut batch = job(square(), 10, t);
    batch.advance(&sys, |_| true);
    let batch = batch.into_map().unwrap();

    let mut resumed = job(square(), 10, t);
    assert_eq!(resumed.advance(&sys, |_| false).done, 0, "a spent budget does nothing");
    let first = resumed.advance_steps(&sys, 300);
    assert!(first.done >= 1 && !first.finished(), "{first:?}");
    assert!(resumed.map().is_none());
    assert!((0.0..1.0).contains(&first.fraction()));
    let mut calls = 1;
    while !resumed.advance_steps(&sys, 300).finished() {
        calls += 1;
    }
    assert!(calls > 3, "the budget should split the work: {calls} calls");
    let resumed = resumed.into_map().unwrap();
    assert_eq!(resumed, batch, "incremental equals batch");
    assert!(batch.steps() > 300);
}

#[test]
fn the_tracker_keeps_the_last_map_while_a_new_key_computes_and_restarts_on_change() {
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    let hopf = test_fields::Hopf { c: [0.0, 0.0] };
    let mut tracker: ConvergenceTracker<u64> = ConvergenceTracker::default();
    assert!(tracker.needs(&1));
    tracker.restart(1, job(square(), 6, 4.0));
    assert!(!tracker.needs(&1), "a job for the key runs");
    while !tracker.advance(&sys, |_| true).unwrap().finished() {}
    assert_eq!(tracker.shown().map(|(k, m)| (*k, m.counts().reached)), Some((1, 36)));
    assert_eq!(tracker.progress(), None);
    assert_eq!(tracker.advance(&sys, |_| true), None, "idle");

    assert!(tracker.needs(&2));
    tracker.restart(2, job(square(), 6, 4.0));
    let p = tracker.advance(&hopf, |s| s < 10).unwrap();
    assert!(!p.finished());
    assert_eq!(tracker.shown().map(|(k, _)| *k), Some(1), "the old map stays until the new one is done");
    // The key changes again mid-pass: restart from scratch.
    assert!(tracker.needs(&3));
    tracker.restart(3, job(square(), 6, 4.0));
    assert_eq!(tracker.progress().unwrap().done, 0);
    while !tracker.advance(&hopf, |_| true).unwrap().finished() {}
    let (key, map) = tracker.shown().unwrap();
    assert_eq!((*key, map.counts().cycle), (3, 36));
    assert_eq!(tracker.passes(), 2);
    assert!(!tracker.needs(&3));
    // Back to a shown key while another runs: the job is dropped.
    tracker.restart(4, job(square(), 6, 4.0));
    assert!(!tracker.needs(&3));
    assert_eq!(tracker.progress(), None);
}

#[test]
fn invalid_settings_are_refused() {
    let ok = ConvergenceParams::default();
    for bad in [
        ConvergenceParams { horizon_factor: 0.5, ..ok },
        ConvergenceParams { steps_per_scale: 3, ..ok },
        ConvergenceParams { attractor_radius: 0.0, ..ok },
        ConvergenceParams { stall_window: 0.0, ..ok },
        ConvergenceParams { cycle_progress: 1.0, ..ok },
        ConvergenceParams { stall_distance: f64::NAN, ..ok },
    ] {
        assert!(bad.check().is_err(), "{bad:?}");
    }
    let p = ok.check().unwrap();
    assert!(ConvergenceJob::new(square(), 0, 3, 1.0, &p).is_err());
    assert!(ConvergenceJob::new(square(), 3, 3, f64::INFINITY, &p).is_err());
    let repeller = test_fields::Repeller { c: [0.0, 0.0] };
    assert!(base_time_scale(&repeller, &square(), 0.05).is_err());
}
