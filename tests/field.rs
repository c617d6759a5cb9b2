//! Streamlines and velocity grids: spacing, coverage, finiteness and alignment with the field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod test_fields;

use glam::DVec2;
use gpmds::Error;
use gpmds::dynamics::{Dynamics, LinearDynamics, Preset, PresetDynamics};
use gpmds::field::{
    SpacingParams, Streamline, StreamlineBuild, StreamlineParams, evenly_spaced_streamlines, sample_grid,
    trace_streamline,
};
use gpmds::geometry::Rect;

fn square() -> Rect {
    Rect::new([-2.0, -2.0], [2.0, 2.0]).unwrap()
}

fn systems() -> Vec<Box<dyn Dynamics>> {
    let mut v: Vec<Box<dyn Dynamics>> = vec![
        Box::new(LinearDynamics::planar(1.0, 0.6, [0.1, -0.05]).unwrap()),
        Box::new(LinearDynamics::new(vec![-1.0, 2.0, -0.5, -1.5], vec![0.3, -0.2]).unwrap()),
    ];
    for p in Preset::ALL {
        v.push(Box::new(PresetDynamics::new(p, [0.3, -0.2]).unwrap()));
    }
    v
}

fn speed(sys: &dyn Dynamics, p: [f64; 2]) -> [f64; 2] {
    let v = sys.velocity(&p);
    [v[0], v[1]]
}

/// Largest angle (degrees) between a segment `p_{k+1} - p_k` and `f` at its midpoint, over segments
/// whose midpoint is farther than `skip` from the attractor.
fn worst_tangent_angle(sys: &dyn Dynamics, line: &Streamline, skip: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let a = DVec2::from_slice(sys.attractor());
    for w in line.points.windows(2) {
        let (p, q) = (DVec2::from(w[0]), DVec2::from(w[1]));
        let m = p.midpoint(q);
        if m.distance(a) <= skip {
            continue;
        }
        let v = DVec2::from(speed(sys, m.to_array()));
        worst = worst.max((q - p).angle_to(v).abs().to_degrees());
    }
    worst
}

#[test]
fn sample_grid_holds_the_velocities_at_the_nodes() {
    let sys = PresetDynamics::new(Preset::SCurve, [0.0, 0.0]).unwrap();
    let g = sample_grid(&sys, &square(), 5, 4).unwrap();
    for j in 0..4 {
        for i in 0..5 {
            assert_eq!(*g.get(i, j).unwrap(), speed(&sys, g.node(i, j)));
        }
    }
    let lin = LinearDynamics::planar(1.0, 0.3, [0.2, 0.1]).unwrap();
    let g = sample_grid(&lin, &square(), 3, 3).unwrap();
    let p = [0.37, -1.21];
    let (s, e) = (g.sample(p).unwrap(), speed(&lin, p));
    assert!((s[0] - e[0]).abs() < 1e-12 && (s[1] - e[1]).abs() < 1e-12);
}

#[test]
fn a_single_streamline_follows_the_flow_from_the_boundary_to_the_attractor() {
    let params = StreamlineParams { step: 0.01, ..StreamlineParams::default() }.check().unwrap();
    for sys in systems() {
        let line = trace_streamline(sys.as_ref(), &square(), [1.5, 0.5], &params).unwrap();
        assert!(line.len() > 50);
        assert_eq!(line.speeds.len(), line.len());
        let angle = worst_tangent_angle(sys.as_ref(), &line, 0.01);
        assert!(angle < 5.0, "angle {angle}");
        let angle = worst_tangent_angle(sys.as_ref(), &line, 0.05);
        assert!(angle < 0.5, "angle {angle} away from the attractor");
        let first = line.points[0];
        let on_edge = first.iter().any(|c| (c.abs() - 2.0).abs() < 1e-9);
        let last = *line.points.last().unwrap();
        let a = sys.attractor();
        let near = (last[0] - a[0]).hypot(last[1] - a[1]) <= 0.05;
        assert!(on_edge || line.length() >= 10.0 - 0.02, "upstream end {first:?}");
        assert!(near, "downstream end {last:?}");
        for (p, s) in line.points.iter().zip(&line.speeds) {
            let v = speed(sys.as_ref(), *p);
            assert!(square().contains(*p));
            assert!((v[0].hypot(v[1]) - s).abs() <= 1e-12 * (1.0 + s));
        }
    }
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    assert!(trace_streamline(&sys, &square(), [0.0, 0.0], &params).unwrap().is_empty());
    assert!(trace_streamline(&sys, &square(), [3.0, 0.0], &params).unwrap().is_empty());
}

/// Checks spacing, coverage, finiteness, speeds and direction of an evenly spaced set.
fn check_evenly_spaced(sys: &dyn Dynamics, rect: &Rect, d_sep: f64, params: &SpacingParams) {
    let lines = evenly_spaced_streamlines(sys, rect, d_sep, &params.check().unwrap()).unwrap();
    let d_test = params.test_ratio * d_sep;
    assert!(lines.len() > 10, "only {} lines", lines.len());
    let mut all: Vec<([f64; 2], usize)> = Vec::new();
    for (id, line) in lines.iter().enumerate() {
        assert_eq!(line.points.len(), line.speeds.len());
        assert!(line.length() >= params.min_length_ratio * d_sep - 1e-12);
        assert!(line.points.iter().flatten().chain(&line.speeds).all(|v| v.is_finite()));
        assert!(line.points.iter().all(|p| rect.contains(*p)));
        let angle = worst_tangent_angle(sys, line, 0.0);
        assert!(angle < 10.0, "line {id} turns {angle} degrees away from the field");
        all.extend(line.points.iter().map(|&p| (p, id)));
    }
    // No two points of different lines closer than d_test.
    let min2 = (d_test * (1.0 - 1e-9)).powi(2);
    for (i, &(p, a)) in all.iter().enumerate() {
        for &(q, b) in &all[i + 1..] {
            if a != b {
                let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                assert!(d2 >= min2, "lines {a} and {b}: {p:?} and {q:?} are {} apart", d2.sqrt());
            }
        }
    }
    // Coverage: every d_sep cell centre is within 2 d_sep of a line.
    let (nx, ny) = ((rect.width() / d_sep).ceil() as usize, (rect.height() / d_sep).ceil() as usize);
    for j in 0..ny {
        for i in 0..nx {
            let c = [rect.min()[0] + (i as f64 + 0.5) * d_sep, rect.min()[1] + (j as f64 + 0.5) * d_sep];
            let near = all.iter().any(|(p, _)| (p[0] - c[0]).hypot(p[1] - c[1]) <= 2.0 * d_sep);
            assert!(near, "cell centre {c:?} is uncovered");
        }
    }
}

#[test]
fn evenly_spaced_streamlines_are_spaced_cover_the_rect_and_follow_the_field() {
    let rect = square();
    let params = SpacingParams::default();
    for sys in systems() {
        check_evenly_spaced(sys.as_ref(), &rect, rect.width() / 30.0, &params);
    }
    let tight = SpacingParams { test_ratio: 0.8, step_ratio: 0.1, ..SpacingParams::default() };
    let sys = PresetDynamics::new(Preset::Bend, [0.0, 0.5]).unwrap();
    let wide = Rect::new([-3.0, -1.0], [3.0, 2.0]).unwrap();
    check_evenly_spaced(&sys, &wide, 0.2, &tight);
}

#[test]
fn evenly_spaced_streamlines_around_a_limit_cycle_and_with_seeds() {
    let hopf = test_fields::Hopf { c: [0.0, 0.0] };
    check_evenly_spaced(&hopf, &square(), 0.15, &SpacingParams::default());
    let seed = [1.0, 1.0];
    let sys = LinearDynamics::planar(1.0, 0.6, [0.1, -0.05]).unwrap();
    let params = SpacingParams { seeds: vec![seed], ..SpacingParams::default() }.check().unwrap();
    let lines = evenly_spaced_streamlines(&sys, &square(), 0.2, &params).unwrap();
    assert!(lines[0].points.contains(&seed));
}

#[test]
fn a_build_spread_over_calls_gives_the_blocking_lines_bit_for_bit() {
    let hopf = test_fields::Hopf { c: [0.0, 0.0] };
    let bend = PresetDynamics::new(Preset::Bend, [0.0, 0.5]).unwrap();
    let linear = LinearDynamics::planar(1.0, 0.6, [0.1, -0.05]).unwrap();
    let fields: [&dyn Dynamics; 3] = [&hopf, &bend, &linear];
    let seeded = SpacingParams { seeds: vec![[1.0, 1.0], [-1.5, 0.2]], ..SpacingParams::default() };
    for (sys, params) in fields.into_iter().zip([SpacingParams::default(), seeded.clone(), seeded]) {
        let params = params.check().unwrap();
        let blocking = evenly_spaced_streamlines(sys, &square(), 0.15, &params).unwrap();
        for every in [1usize, 7, 500] {
            let mut build = StreamlineBuild::new(sys, &square(), 0.15, &params).unwrap();
            let (mut calls, mut units) = (0, 0usize);
            while !build.step(sys, || {
                units += 1;
                units % every != 0
            }) {
                calls += 1;
                assert!(!build.is_done());
                assert!(build.lines().len() <= blocking.len());
                assert!(calls < 1_000_000, "never finished");
            }
            assert!(build.is_done());
            if every < 500 {
                assert!(calls > 10, "stopping every {every} units should take many calls, took {calls}");
            }
            assert_eq!(build.into_lines(), blocking, "stopping every {every} units");
        }
    }
}

#[test]
fn invalid_inputs_are_errors() {
    let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
    let ok = SpacingParams::default().check().unwrap();
    for d in [0.0, -1.0, f64::NAN, 1e-5] {
        assert!(matches!(evenly_spaced_streamlines(&sys, &square(), d, &ok), Err(Error::OutOfRange { .. })));
    }
    let sys3 =
        LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]).unwrap();
    assert!(matches!(
        evenly_spaced_streamlines(&sys3, &square(), 0.1, &ok),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(sample_grid(&sys3, &square(), 3, 3), Err(Error::DimensionMismatch { .. })));
    for bad in [
        SpacingParams { test_ratio: 1.5, ..SpacingParams::default() },
        SpacingParams { step_ratio: 0.0, ..SpacingParams::default() },
        SpacingParams { seeds: vec![[f64::NAN, 0.0]], ..SpacingParams::default() },
        SpacingParams { max_points: 0, ..SpacingParams::default() },
    ] {
        assert!(bad.check().is_err(), "{bad:?}");
    }
    assert!(StreamlineParams { max_length: 0.001, ..StreamlineParams::default() }.check().is_err());
    let p = StreamlineParams::default().check().unwrap();
    assert!(matches!(trace_streamline(&sys, &square(), [f64::NAN, 0.0], &p), Err(Error::NonFinite { .. })));
}
