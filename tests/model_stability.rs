//! Stability of reshaped systems: no new equilibria after random strokes, rollouts of the original
//! systems converge, and the diagnostic reports a limit cycle created by strokes circling the attractor.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gpmds::dynamics::{BaseDynamics, Dynamics, LinearDynamics, Preset, PresetDynamics};
use gpmds::geometry::Rect;
use gpmds::model::{GpMds, ModelSettings};
use gpmds::stability::{StabilityParams, Verdict, check_grid, find_equilibria};
use proptest::prelude::*;

fn bases() -> Vec<BaseDynamics> {
    let mut v = vec![BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.4, [0.0, 0.0]).unwrap())];
    v.extend(Preset::ALL.map(|p| BaseDynamics::Preset(PresetDynamics::new(p, [0.0, 0.0]).unwrap())));
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Random straight strokes with random velocities (including ones opposing the flow): the only
    /// equilibrium in the workspace is still the attractor.
    #[test]
    fn random_strokes_create_no_equilibria(
        base_index in 0usize..4,
        strokes in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -3.2f64..3.2, 0.05f64..2.0), 1..5),
    ) {
        let base = bases()[base_index].clone();
        let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
        for (cx, cy, heading, speed) in strokes {
            model.begin_stroke();
            for k in 0..30 {
                let x = [cx + 0.015 * k as f64 * heading.cos(), cy + 0.015 * k as f64 * heading.sin()];
                model.offer(&x, &[speed * (heading + 1.5).cos(), speed * (heading + 1.5).sin()]).unwrap();
            }
        }
        let rect = Rect::new([-1.2, -1.2], [1.2, 1.2]).unwrap();
        let extra = find_equilibria(&model, &rect, 96).unwrap();
        prop_assert!(extra.is_empty(), "equilibria {:?}", extra);
    }
}

#[test]
fn original_systems_converge_from_a_grid() {
    let rect = Rect::new([-1.0, -1.0], [1.0, 1.0]).unwrap();
    let params = StabilityParams::default().check().unwrap();
    for base in bases() {
        let report = check_grid(&base, &rect, 7, 7, &params).unwrap();
        assert!(report.summary.all_reached(), "{base:?}: {:?}", report.summary);
    }
}

#[test]
fn strokes_circling_the_attractor_can_create_a_limit_cycle_and_the_diagnostic_reports_it() {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
    let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
    // A full circle of radius 0.5 demonstrated tangentially and slightly outwards: on it the flow
    // turns by more than 90 degrees, outside the GP's reach the original flow still points inwards.
    model.begin_stroke();
    for k in 0..400 {
        let a = std::f64::consts::TAU * k as f64 / 400.0;
        let (c, s) = (a.cos(), a.sin());
        model.offer(&[0.5 * c, 0.5 * s], &[0.5 * (-s + 0.3 * c), 0.5 * (c + 0.3 * s)]).unwrap();
    }
    let v = model.velocity(&[0.5, 0.0]);
    assert!(v[1] > 0.4 && v[0] > 0.0, "{v:?}");
    let params = StabilityParams { cycle_radius: 0.02, ..StabilityParams::default() }.check().unwrap();
    let rect = Rect::new([-1.0, -1.0], [1.0, 1.0]).unwrap();
    let report = check_grid(&model, &rect, 5, 5, &params).unwrap();
    assert!(report.summary.cycle > 0, "{:?}", report.summary);
    assert!(
        report
            .starts
            .iter()
            .all(|s| matches!(s.verdict, Verdict::Reached | Verdict::Cycle | Verdict::Timeout))
    );
    // Still no extra equilibrium: the guarantee that does hold.
    assert!(find_equilibria(&model, &rect, 96).unwrap().is_empty());
}
