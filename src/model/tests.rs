use glam::DVec2;

use super::*;
use crate::dynamics::{LinearDynamics, Preset, PresetDynamics};

fn linear() -> BaseDynamics {
    BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap())
}

/// A demonstrated stroke: a horizontal line at y = 0.5 moving right at speed 0.8.
fn stroke_samples() -> Vec<([f64; 2], [f64; 2])> {
    (0..60).map(|i| ([-0.6 + 0.02 * i as f64, 0.5], [0.8, 0.0])).collect()
}

#[test]
fn first_point_is_accepted_and_a_repeat_is_well_predicted() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    let d = model.offer(&[0.5, 0.5], &[0.0, 1.0]).unwrap();
    assert!(d.accepted && d.reason == Reason::FirstPoint);
    let rev = model.revision();
    let d = model.offer(&[0.5, 0.5], &[0.0, 1.0]).unwrap();
    assert!(!d.accepted && d.reason == Reason::WellPredicted, "{d:?}");
    assert!(d.j1 < 0.3 && d.j2 < 10f64.to_radians());
    assert_eq!(model.revision(), rev);
    // A much faster demonstration at the same place is a speed error.
    let d = model.offer(&[0.5, 0.5], &[0.0, 3.0]).unwrap();
    assert!(d.accepted && d.reason == Reason::SpeedError, "{d:?}");
}

#[test]
fn the_flow_bends_along_a_stroke_and_is_unchanged_far_away_and_at_the_attractor() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    let mut accepted = 0;
    for (x, v) in stroke_samples() {
        accepted += usize::from(model.offer(&x, &v).unwrap().accepted);
    }
    assert!((3..60).contains(&accepted), "accepted {accepted}");
    let v = model.velocity(&[0.0, 0.5]);
    let cos = v[0] / DVec2::from_slice(&v).length();
    assert!(cos > 0.95, "flow at the stroke {v:?}");
    assert!((DVec2::from_slice(&v).length() - 0.8).abs() < 0.15, "speed at the stroke {v:?}");
    let base = model.base().clone();
    for x in [[2.0, -2.0], [-1.5, -1.5], [0.0, -1.0]] {
        assert_eq!(model.velocity(&x), base.velocity(&x), "far point {x:?}");
    }
    assert_eq!(model.velocity(&[0.01, 0.02]), base.velocity(&[0.01, 0.02]));
}

#[test]
fn no_equilibrium_but_the_attractor_after_random_strokes() {
    let base = BaseDynamics::Preset(PresetDynamics::new(Preset::SCurve, [0.0, 0.0]).unwrap());
    // Strokes opposing the flow and crawling (kappa ~ -0.95) as adversarial inputs; the rest rule
    // would skip them (see `crawling_samples_are_at_rest_and_change_nothing`), so it is off here.
    let settings = ModelSettings { rest_ratio: 0.0, ..ModelSettings::default() };
    let mut model = GpMds::new(base.clone(), settings).unwrap();
    let mut seed = 12345u64;
    let mut rand = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..6 {
        let (cx, cy, ang) = (rand(), rand(), 3.2 * rand());
        for k in 0..40 {
            let x = [cx + 0.01 * k as f64 * ang.cos(), cy + 0.01 * k as f64 * ang.sin()];
            let f = base.velocity(&x);
            let v = [-0.05 * f[0] + 0.02 * rand(), -0.05 * f[1] + 0.02 * rand()];
            model.offer(&x, &v).unwrap();
        }
    }
    assert!(model.len() > 10);
    let floor = model.settings().guards.speed_floor;
    for i in 0..=120 {
        for j in 0..=120 {
            let x = [-1.5 + 0.025 * i as f64, -1.5 + 0.025 * j as f64];
            if DVec2::from_slice(&x).length() < 1e-9 {
                continue;
            }
            let v = model.velocity(&x);
            let f = base.velocity(&x);
            assert!(
                DVec2::from_slice(&v).length() >= floor * DVec2::from_slice(&f).length() * (1.0 - 1e-12),
                "|v| too small at {x:?}"
            );
        }
    }
}

#[test]
fn budget_prunes_the_oldest_nearby_point() {
    let settings = ModelSettings {
        budget: Some(Budget { max_points: 5, rule: PruneRule::OldestNearby }),
        ..ModelSettings::default()
    };
    let mut model = GpMds::new(linear(), settings).unwrap();
    // Five far-apart points, then a new one next to the third.
    let spots = [[-0.8, 0.8], [0.8, 0.8], [0.0, 0.6], [-0.8, -0.8], [0.8, -0.8]];
    for s in spots {
        assert!(model.offer(&s, &[0.0, 1.0]).unwrap().accepted);
    }
    let d = model.offer(&[0.02, 0.6], &[1.0, 0.0]).unwrap();
    assert!(d.accepted);
    assert_eq!(d.pruned, Some(2));
    assert_eq!(model.len(), 5);
    // Far from everything: the globally oldest goes.
    let d = model.offer(&[-0.5, 0.0], &[0.0, 1.0]).unwrap();
    assert_eq!(d.pruned, Some(0));
    let fifo = ModelSettings { budget: Some(Budget { max_points: 2, rule: PruneRule::Oldest }), ..settings };
    let mut model = GpMds::new(linear(), fifo).unwrap();
    for s in spots {
        model.offer(&s, &[0.0, 1.0]).unwrap();
    }
    assert_eq!(model.len(), 2);
    assert_eq!(model.training_point(0).0, &spots[3]);
}

#[test]
fn outliers_inside_a_stroke_are_rejected() {
    let settings = ModelSettings { outliers: Some(OutlierParams::default()), ..ModelSettings::default() };
    let mut model = GpMds::new(linear(), settings).unwrap();
    model.begin_stroke();
    let samples = stroke_samples();
    for (i, (x, v)) in samples.iter().enumerate() {
        let v = if i == 30 { [-0.8, -0.1] } else { *v };
        let d = model.offer(x, &v).unwrap();
        if i == 30 {
            assert_eq!(d.reason, Reason::Outlier);
        } else {
            assert_ne!(d.reason, Reason::Outlier, "sample {i}");
        }
    }
}

#[test]
fn direction_only_learns_no_speed_change() {
    let settings = ModelSettings {
        selection: SelectionParams { direction_only: true, ..SelectionParams::default() },
        ..ModelSettings::default()
    };
    let mut model = GpMds::new(linear(), settings).unwrap();
    for (x, v) in stroke_samples() {
        model.offer(&x, &[v[0] * 5.0, v[1]]).unwrap();
    }
    for i in 0..model.len() {
        assert_eq!(model.training_point(i).1[1], 0.0);
    }
    let v = model.velocity(&[0.0, 0.5]);
    assert!(
        (DVec2::from_slice(&v).length() - DVec2::from_slice(&model.base().velocity(&[0.0, 0.5])).length())
            .abs()
            < 1e-9
    );
}

#[test]
fn three_dimensional_model_learns_a_rotation() {
    let base = BaseDynamics::Linear(
        LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap(),
    );
    let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
    for k in 0..30 {
        let x = [0.5, -0.3 + 0.02 * k as f64, 0.2];
        model.offer(&x, &[0.0, 0.0, 0.7]).unwrap();
    }
    let v = model.velocity(&[0.5, 0.0, 0.2]);
    assert!(v[2] > 0.6 && v[0].abs() < 0.1 && v[1].abs() < 0.1, "{v:?}");
    assert_eq!(model.velocity(&[-2.0, 2.0, 2.0]), vec![2.0, -2.0, -2.0]);
}

#[test]
fn bad_inputs_change_nothing() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    model.offer(&[0.5, 0.5], &[0.0, 1.0]).unwrap();
    let rev = model.revision();
    assert!(model.offer(&[f64::NAN, 0.0], &[1.0, 0.0]).is_err());
    assert!(model.offer(&[0.0, 0.0, 0.0], &[1.0, 0.0]).is_err());
    assert!(model.offer(&[0.3, 0.0], &[f64::INFINITY, 0.0]).is_err());
    assert_eq!(model.offer(&[0.3, 0.3], &[0.0, 0.0]).unwrap().reason, Reason::CannotCompare);
    assert_eq!(model.offer(&[0.01, 0.0], &[0.0, 1.0]).unwrap().reason, Reason::NearAttractor);
    assert!(model.remove_point(7).is_err());
    let bad = ModelSettings {
        gp: GpParams { length_scale: -1.0, ..ModelSettings::default().gp },
        ..ModelSettings::default()
    };
    assert!(model.set_settings(bad).is_err());
    assert_eq!(model.revision(), rev);
    assert_eq!(model.len(), 1);
}

#[test]
fn modulation_grid_matches_point_queries() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    for (x, v) in stroke_samples() {
        model.offer(&x, &v).unwrap();
    }
    let grid = model.modulation_grid([-1.0, -1.0], [0.05, 0.05], 41, 41).unwrap();
    let bound = model.gp().cutoff_error_bound();
    for j in (0..41).step_by(4) {
        for i in (0..41).step_by(4) {
            let x = [-1.0 + 0.05 * i as f64, -1.0 + 0.05 * j as f64];
            let mut theta = [0.0; 2];
            let infl = model.theta_at(&x, &mut theta).unwrap();
            let k = j * 41 + i;
            assert!((grid.phi[k] - theta[0]).abs() <= 4.0 * bound + 1e-12);
            assert!((grid.kappa[k] - theta[1]).abs() <= 4.0 * bound + 1e-12);
            assert!((grid.influence[k] - infl).abs() <= 4.0 * bound + 1e-12);
        }
    }
}

#[test]
fn crawling_samples_are_at_rest_and_change_nothing() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    let x = [0.6, 0.2];
    let f = model.base().velocity(&x);
    // 15 % of the base speed, in a random direction: at rest under the default ratio 0.2.
    let d = model.offer(&x, &[0.15 * f[1], -0.15 * f[0]]).unwrap();
    assert_eq!(d.reason, Reason::AtRest);
    assert!(!d.accepted && d.j1.is_nan() && d.j2.is_nan());
    assert_eq!((model.len(), model.revision()), (0, 0));
    // 25 % is a slow-down to learn.
    let d = model.offer(&x, &[0.25 * f[1], -0.25 * f[0]]).unwrap();
    assert!(d.accepted, "{d:?}");
    assert!((model.training_point(0).1[1] + 0.75).abs() < 1e-12);
    // The seed's rule (ratio 0) takes the crawling sample and learns kappa ~ -0.85 from it.
    let seed = ModelSettings { rest_ratio: 0.0, ..ModelSettings::default() };
    let mut model = GpMds::new(linear(), seed).unwrap();
    assert!(model.offer(&x, &[0.15 * f[1], -0.15 * f[0]]).unwrap().accepted);
    assert!(ModelSettings { rest_ratio: 1.0, ..ModelSettings::default() }.check().is_err());
    assert!(ModelSettings { rest_ratio: f64::NAN, ..ModelSettings::default() }.check().is_err());
}

#[test]
fn a_stroke_reference_speed_marks_its_slow_samples_at_rest() {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    let x = [0.6, 0.2];
    let f = model.base().velocity(&x);
    let slow = [0.3 * f[1], -0.3 * f[0]]; // 30 % of |f|: not at rest against the base alone
    let speed = 0.3 * DVec2::from_slice(&f).length();
    model.begin_stroke();
    model.set_stroke_speed(2.0 * speed / 0.2); // at rest against a stroke 10 times faster
    assert_eq!(model.offer(&x, &slow).unwrap().reason, Reason::AtRest);
    model.set_stroke_speed(f64::NAN); // unset
    assert!(model.offer(&x, &slow).unwrap().accepted);
    model.begin_stroke();
    model.set_stroke_speed(2.0 * speed / 0.2);
    model.begin_stroke(); // a new stroke forgets it
    assert_ne!(model.offer(&[0.6, -0.4], &slow).unwrap().reason, Reason::AtRest);
}

#[test]
fn the_stroke_reference_has_its_own_ratio() {
    let x = [0.6, 0.2];
    let settings = ModelSettings::default();
    let f = linear().velocity(&x);
    let slow = [0.3 * f[1], -0.3 * f[0]]; // 30 % of |f|: not at rest against the base alone
    // A stroke three times faster: the sample is at a third of its speed, below 0.4, above 0.2.
    let reference = 3.0 * 0.3 * DVec2::from_slice(&f).length();
    let offer = |stroke_rest_ratio: f64| {
        let mut model = GpMds::new(linear(), ModelSettings { stroke_rest_ratio, ..settings }).unwrap();
        model.begin_stroke();
        model.set_stroke_speed(reference);
        model.offer(&x, &slow).unwrap().reason
    };
    assert_eq!(settings.stroke_rest_ratio, DEFAULT_STROKE_REST_RATIO);
    assert_eq!(offer(DEFAULT_STROKE_REST_RATIO), Reason::AtRest);
    assert_ne!(offer(settings.rest_ratio), Reason::AtRest, "the base's ratio would keep it");
    assert_ne!(offer(0.0), Reason::AtRest, "0 switches the stroke reference off");
    assert!(ModelSettings { stroke_rest_ratio: 1.0, ..settings }.check().is_err());
    assert!(ModelSettings { stroke_rest_ratio: f64::NAN, ..settings }.check().is_err());
}

#[test]
fn a_stroke_start_is_at_rest_until_the_stroke_first_moves_at_the_start_ratio() {
    let settings = ModelSettings { start_rest_ratio: 0.8, ..ModelSettings::default() };
    let base = linear();
    // Samples across the flow (so each one would be learnt), at a given fraction of the stroke's
    // reference speed `v`; every fraction is above the stroke rest ratio (0.4) and the base's (0.2).
    let v = 1.0;
    let sample = |k: usize, fraction: f64| {
        let x = [0.8 - 0.1 * k as f64, 0.5];
        let f = DVec2::from_slice(&base.velocity(&x));
        let across = f.perp().normalize() * (fraction * v);
        (x, [across.x, across.y])
    };
    let offer_stroke = |model: &mut GpMds, fractions: &[f64]| {
        model.begin_stroke();
        model.set_stroke_speed(v);
        fractions
            .iter()
            .enumerate()
            .map(|(k, &fr)| {
                let (x, xdot) = sample(k, fr);
                model.offer(&x, &xdot).unwrap().reason
            })
            .collect::<Vec<_>>()
    };
    let mut model = GpMds::new(base.clone(), settings).unwrap();
    let reasons = offer_stroke(&mut model, &[0.5, 0.7, 0.9, 0.5, 0.6]);
    assert_eq!(&reasons[..2], &[Reason::AtRest, Reason::AtRest], "the acceleration from rest");
    assert!(reasons[2..].iter().all(|r| *r != Reason::AtRest), "after it, slow samples count: {reasons:?}");
    assert_eq!(model.len(), 3, "no funnel by default: one row per learnt sample");
    // Each stroke has its own start; without the reference speed, or with the rule off, none.
    assert_eq!(offer_stroke(&mut model, &[0.5])[0], Reason::AtRest);
    model.begin_stroke();
    let (x, xdot) = sample(7, 0.5);
    assert_ne!(model.offer(&x, &xdot).unwrap().reason, Reason::AtRest, "no reference speed");
    let mut off = GpMds::new(base.clone(), ModelSettings::default()).unwrap();
    assert_eq!(ModelSettings::default().start_rest_ratio, 0.0);
    assert!(offer_stroke(&mut off, &[0.5, 0.7]).iter().all(|r| *r != Reason::AtRest));
    assert!(ModelSettings { start_rest_ratio: 1.5, ..settings }.check().is_err());
    assert!(ModelSettings { start_rest_ratio: f64::NAN, ..settings }.check().is_err());
    assert!(ModelSettings { start_rest_ratio: 1.0, ..settings }.check().is_ok());
}
