//! The angle-branch rule ([`AngleBranch`]): demonstrations that hover about the seam at pi get targets
//! on one side of it, targets stay within `pi + BRANCH_OVERLAP`, and the GP mean neither jumps between
//! grid nodes nor leaves the targets' range; the same for 3-D axis-angle targets.

use super::*;
use crate::dynamics::LinearDynamics;
use proptest::prelude::*;
use std::f64::consts::PI;

fn planar_model(branch: AngleBranch) -> GpMds {
    let settings = ModelSettings { branch, ..ModelSettings::default() };
    GpMds::new(BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap()), settings).unwrap()
}

/// A stroke along the ray at angle `heading` from 0.4 to 0.9, moving *away* from the attractor (the
/// demonstrated direction is anti-parallel to `f`) with a direction noise `noise[k]` (radians).
fn outward_stroke(heading: f64, noise: &[f64]) -> Vec<([f64; 2], [f64; 2])> {
    let n = noise.len();
    noise
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let r = 0.4 + 0.5 * k as f64 / (n - 1) as f64;
            let a = heading + e;
            ([r * heading.cos(), r * heading.sin()], [a.cos(), a.sin()])
        })
        .collect()
}

fn train(model: &mut GpMds, stroke: &[([f64; 2], [f64; 2])]) {
    model.begin_stroke();
    for (x, v) in stroke {
        model.offer(x, v).unwrap();
    }
    model.end_stroke();
}

fn phis(model: &GpMds) -> Vec<f64> {
    (0..model.len()).map(|i| model.training_point(i).1[0]).collect()
}

/// Largest jump of the raw GP mean's angle between neighbouring nodes of a grid with spacing `l / 2`
/// over `[-1, 1]^2`, and its largest magnitude.
fn mean_jump_and_reach(model: &GpMds) -> (f64, f64) {
    let h = model.settings().gp.length_scale / 2.0;
    let n = (2.0 / h) as usize + 1;
    let means = model.gp().grid_means([-1.0, -1.0], [h, h], n, n).unwrap();
    let phi = &means.columns[0];
    let mut jump = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let k = j * n + i;
            if i + 1 < n {
                jump = jump.max((phi[k + 1] - phi[k]).abs());
            }
            if j + 1 < n {
                jump = jump.max((phi[k + n] - phi[k]).abs());
            }
        }
    }
    (jump, phi.iter().fold(0.0, |m, p| m.max(p.abs())))
}

fn spread(v: &[f64]) -> f64 {
    v.iter().fold(f64::MIN, |a, &b| a.max(b)) - v.iter().fold(f64::MAX, |a, &b| a.min(b))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_stroke_against_the_flow_stays_on_one_branch(
        heading in -PI..PI,
        wobble in 0.0f64..0.3,
        waves in 0.5f64..3.0,
        phase in 0.0f64..std::f64::consts::TAU,
    ) {
        // A hand's stroke wobbles smoothly about the outward direction, across the seam at pi.
        let noise: Vec<f64> =
            (0..40).map(|k| wobble * (phase + waves * std::f64::consts::TAU * k as f64 / 39.0).sin()).collect();
        let stroke = outward_stroke(heading, &noise);
        let mut local = planar_model(AngleBranch::LocalTargets);
        train(&mut local, &stroke);
        let targets = phis(&local);
        prop_assert!(targets.len() >= 2);
        // One branch: the targets spread no more than the demonstrated directions (0.6 rad) do.
        prop_assert!(spread(&targets) <= 0.6 + 1e-9, "spread {} of {:?}", spread(&targets), targets);
        prop_assert!(targets.iter().all(|p| p.abs() <= PI + BRANCH_OVERLAP + 1e-12));
        // The GP mean follows: no ramp between +-pi (a jump of ~2 pi), only the decay of the targets'
        // magnitude towards the zero prior at the data's edge (at most ~0.3 of it per half length
        // scale for one kernel), and no overshoot beyond the targets.
        let top = targets.iter().fold(0.0, |m: f64, p| m.max(p.abs()));
        let (jump, reach) = mean_jump_and_reach(&local);
        prop_assert!(jump <= 0.45 * top, "mean jumps by {jump} between nodes (targets up to {top})");
        // Overshoot bound 0.2 rad: the worst case found so far is 0.175 (the recorded regression).
        prop_assert!(reach <= top + 0.2, "mean reaches {reach}, targets {top}");
    }

    #[test]
    fn three_dimensional_targets_near_a_half_turn_stay_on_one_branch(
        axis_tilt in proptest::collection::vec(-0.3f64..0.3, 30),
    ) {
        // Moving away from the attractor: each target is a rotation by about pi, about an axis that
        // wobbles around z; principal values flip between r and about -r, one branch keeps them close.
        let a = vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
        let base = BaseDynamics::Linear(LinearDynamics::new(a, vec![0.0; 3]).unwrap());
        let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
        model.begin_stroke();
        for (k, t) in axis_tilt.iter().enumerate() {
            let x = [0.4 + 0.5 * k as f64 / 29.0, 0.0, 0.0];
            // Outward, tilted in the x-y plane by t and out of it by t / 2.
            let v = [t.cos(), t.sin() * 0.9, (t / 2.0).sin()];
            model.offer(&x, &v).unwrap();
        }
        let r: Vec<[f64; 3]> = (0..model.len())
            .map(|i| { let t = model.training_point(i).1; [t[0], t[1], t[2]] })
            .collect();
        prop_assert!(r.len() >= 2);
        for (i, a) in r.iter().enumerate() {
            let angle = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            prop_assert!(angle <= PI + BRANCH_OVERLAP + 1e-12);
            for b in &r[i + 1..] {
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                // Consistent representatives: their distance is about the rotations' own distance
                // (at most ~0.8 rad here), never the ~2 pi between r and -r.
                prop_assert!(d <= 1.2, "{a:?} vs {b:?}: {d}");
            }
        }
    }
}

#[test]
fn principal_values_mix_branches_on_the_same_stroke() {
    // The contrast that makes the property above meaningful: the same stroke, principal values.
    let noise: Vec<f64> = (0..40).map(|k| if k % 2 == 0 { 0.2 } else { -0.2 }).collect();
    let stroke = outward_stroke(0.7, &noise);
    let mut principal = planar_model(AngleBranch::Principal);
    train(&mut principal, &stroke);
    assert!(spread(&phis(&principal)) > 5.0, "{:?}", phis(&principal));
    let mut local = planar_model(AngleBranch::LocalTargets);
    train(&mut local, &stroke);
    assert!(spread(&phis(&local)) <= 0.4 + 1e-9, "{:?}", phis(&local));
}

#[test]
fn a_winding_stroke_gets_seams_only_past_the_bound() {
    // A spiral far from the attractor: the demonstrated direction turns through 2 pi relative to f per
    // loop. Targets follow it continuously and wrap by exactly 2 pi only where |phi| would pass
    // pi + BRANCH_OVERLAP, so the directions are all learned and no target leaves the bound.
    // The base is 5 times faster than the pen there: the rest rule is off.
    let settings = ModelSettings {
        selection: SelectionParams { j2_max: Some(0.05), ..SelectionParams::default() },
        rest_ratio: 0.0,
        ..ModelSettings::default()
    };
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [-5.0, 0.0]).unwrap());
    let mut model = GpMds::new(base, settings).unwrap();
    model.begin_stroke();
    let mut last: Option<f64> = None;
    let (mut turn, mut seams) = (0.0, 0);
    for k in 0..400 {
        let a = 2.2 * std::f64::consts::TAU * k as f64 / 400.0;
        let r = 0.3 + 0.4 * a / std::f64::consts::TAU;
        let (x, v) = ([r * a.cos(), r * a.sin()], [-a.sin(), a.cos()]);
        let before = model.len();
        model.offer(&x, &v).unwrap();
        if model.len() == before {
            continue;
        }
        let phi = model.training_point(model.len() - 1).1[0];
        assert!(phi.abs() <= PI + BRANCH_OVERLAP + 1e-12, "{phi} at step {k}");
        if let Some(prev) = last {
            let step = phi - prev;
            if step.abs() < 1.0 {
                turn += step;
            } else {
                assert!((step.abs() - std::f64::consts::TAU).abs() < 1.0, "jump {prev} -> {phi} at {k}");
                assert!(prev.abs() > PI + BRANCH_OVERLAP - 1.0, "seam away from the bound at {prev}");
                turn += step - std::f64::consts::TAU * step.signum();
                seams += 1;
            }
        }
        last = Some(phi);
    }
    assert!(turn > 1.8 * std::f64::consts::TAU, "turned {turn}");
    assert!((2..=3).contains(&seams), "{seams} seams");
}
