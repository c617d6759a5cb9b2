//! The stability diagnostic: verdicts per start and the scan for extra equilibria.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod test_fields;

use gpmds::Error;
use gpmds::dynamics::{Dynamics, LinearDynamics, Preset, PresetDynamics};
use gpmds::geometry::Rect;
use gpmds::stability::{StabilityParams, Verdict, check_grid, check_starts, find_equilibria};

fn square() -> Rect {
    Rect::new([-2.0, -2.0], [2.0, 2.0]).unwrap()
}

#[test]
fn base_systems_reach_the_attractor_from_a_grid() {
    let params = StabilityParams::default().check().unwrap();
    let mut systems: Vec<Box<dyn Dynamics>> =
        vec![Box::new(LinearDynamics::planar(0.7, 1.0, [0.3, -0.2]).unwrap())];
    for p in Preset::ALL {
        systems.push(Box::new(PresetDynamics::new(p, [0.3, -0.2]).unwrap()));
    }
    for sys in &systems {
        let report = check_grid(sys.as_ref(), &square(), 7, 7, &params).unwrap();
        assert_eq!(report.summary.total(), 49);
        assert!(report.summary.all_reached(), "{:?}", report.summary);
        assert!(report.starts.iter().all(|s| s.end_distance <= 0.02));
    }
}

#[test]
fn a_hopf_limit_cycle_is_reported_as_cycle() {
    let hopf = test_fields::Hopf { c: [0.5, 0.0] };
    let params = StabilityParams::default().check().unwrap();
    // 6 x 6 nodes over the square never hit the centre; inside and outside the unit cycle.
    let rect = Rect::new([-1.5, -2.0], [2.5, 2.0]).unwrap();
    let report = check_grid(&hopf, &rect, 6, 6, &params).unwrap();
    assert_eq!(report.summary.cycle, 36, "{:?}", report.summary);
    for s in &report.starts {
        assert!((s.end_distance - 1.0).abs() < 1e-3, "{s:?}");
    }
}

#[test]
fn slow_spirals_time_out_rather_than_cycle() {
    // Per turn |x| shrinks by exp(-0.05 * 2 pi) ~ 0.73: converging, just slowly.
    let sys = LinearDynamics::planar(0.05, 20f64.atan(), [0.0, 0.0]).unwrap();
    let mut p = StabilityParams::default();
    p.rollout.horizon = 30.0;
    let report = check_starts(&sys, &[[1.0, 0.0], [0.0, -1.5]], &p.check().unwrap()).unwrap();
    assert_eq!(report.summary.timeout, 2, "{:?}", report.summary);
    // A slow spiral with a loose cycle test would pass the revisit test; progress still rules it out.
    let mut p = StabilityParams { cycle_radius: 0.5, ..StabilityParams::default() };
    p.rollout.horizon = 30.0;
    let report = check_starts(&sys, &[[1.0, 0.0]], &p.check().unwrap()).unwrap();
    assert_eq!(report.starts[0].verdict, Verdict::Timeout);
}

#[test]
fn a_spurious_attractor_is_a_timeout_and_a_repeller_diverges() {
    let extra = test_fields::Extra { c: [0.0, 0.0], three: true };
    let params = StabilityParams::default().check().unwrap();
    let report = check_starts(&extra, &[[2.5, 0.5], [-0.5, 1.0]], &params).unwrap();
    assert_eq!(report.starts[0].verdict, Verdict::Timeout);
    assert!((report.starts[0].end_distance - 2.0).abs() < 1e-3);
    assert_eq!(report.starts[1].verdict, Verdict::Reached);

    let mut p = StabilityParams::default();
    p.rollout.escape_radius = 50.0;
    let report =
        check_starts(&test_fields::Repeller { c: [0.0, 0.0] }, &[[0.3, 0.0]], &p.check().unwrap()).unwrap();
    assert_eq!(report.summary.diverged, 1);
    assert!(!report.summary.all_reached());
}

#[test]
fn presets_and_linear_systems_have_no_other_equilibria() {
    let mut systems: Vec<Box<dyn Dynamics>> =
        vec![Box::new(LinearDynamics::new(vec![-1.0, 2.0, -0.5, -1.5], vec![0.3, -0.2]).unwrap())];
    for p in Preset::ALL {
        systems.push(Box::new(PresetDynamics::new(p, [0.3, -0.2]).unwrap()));
    }
    for sys in &systems {
        for n in [37, 64] {
            let found = find_equilibria(sys.as_ref(), &square(), n).unwrap();
            assert!(found.is_empty(), "{found:?}");
        }
    }
    let hopf = test_fields::Hopf { c: [0.1, 0.0] };
    assert!(find_equilibria(&hopf, &square(), 40).unwrap().is_empty());
}

#[test]
fn an_extra_saddle_is_found_on_and_off_the_grid_nodes() {
    for (c, n) in [([0.0, 0.0], 40), ([0.0, 0.0], 37), ([-0.83, 0.271], 50)] {
        let sys = test_fields::Extra { c, three: false };
        let found = find_equilibria(&sys, &square(), n).unwrap();
        assert_eq!(found.len(), 1, "n = {n}: {found:?}");
        let e = found[0];
        assert!((e.position[0] - c[0] - 1.0).abs() < 1e-8 && (e.position[1] - c[1]).abs() < 1e-8, "{e:?}");
        assert_eq!(e.index, -1);
    }
}

#[test]
fn two_extra_equilibria_are_both_found_with_their_indices() {
    let sys = test_fields::Extra { c: [-1.0, 0.3], three: true };
    let mut found = find_equilibria(&sys, &square(), 45).unwrap();
    found.sort_by(|a, b| a.position[0].total_cmp(&b.position[0]));
    assert_eq!(found.len(), 2, "{found:?}");
    assert!((found[0].position[0] - 0.0).abs() < 1e-8 && found[0].index == -1);
    assert!((found[1].position[0] - 1.0).abs() < 1e-8 && found[1].index == 1);
    assert!(found.iter().all(|e| (e.position[1] - 0.3).abs() < 1e-8 && e.residual < 1e-8));
}

#[test]
fn invalid_inputs_are_errors() {
    let sys =
        LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap();
    let params = StabilityParams::default().check().unwrap();
    assert!(matches!(check_grid(&sys, &square(), 3, 3, &params), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(find_equilibria(&sys, &square(), 10), Err(Error::DimensionMismatch { .. })));
    assert!(check_starts(&sys, &[[1.0, 2.0, 3.0]], &params).unwrap().summary.all_reached());
    let planar = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    assert!(matches!(find_equilibria(&planar, &square(), 1), Err(Error::TooFewPoints { .. })));
    assert!(StabilityParams { cycle_radius: 0.0, ..StabilityParams::default() }.check().is_err());
    assert!(StabilityParams { cycle_progress: 1.0, ..StabilityParams::default() }.check().is_err());
}
