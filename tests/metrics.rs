#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Trajectory metrics: zero on identical data, hand-computed values, edge cases, DTW vs a naive table.

use approx::assert_relative_eq;
use gpmds::Error;
use gpmds::dynamics::LinearDynamics;
use gpmds::metrics::{
    direction_error, dtw_distance, edot, edot_with, resample_by_index, swept_error_area, vrmse, vrmse_with,
};
use gpmds::recorded::Demonstration;
use proptest::prelude::*;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

fn sink() -> LinearDynamics {
    LinearDynamics::new(vec![-1.0, 0.0, 0.0, -1.0], vec![0.0, 0.0]).unwrap()
}

/// A demonstration on the line y = 1 - x whose velocity is `f(x) + offset` with `f(x) = -x`.
fn demo_with_offset(n: usize, offset: [f64; 2]) -> Demonstration<2> {
    let pos: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, 1.0 - i as f64]).collect();
    let vel = pos.iter().map(|p| [-p[0] + offset[0], -p[1] + offset[1]]).collect();
    Demonstration { t: (0..n).map(|i| i as f64).collect(), pos, vel, acc: None }
}

#[test]
fn velocity_metrics_vanish_on_the_model_itself() {
    let demos = [demo_with_offset(5, [0.0, 0.0]), demo_with_offset(9, [0.0, 0.0])];
    assert_eq!(vrmse(&demos, &sink()).unwrap(), 0.0);
    // cos θ = 1 up to rounding.
    assert_relative_eq!(edot(&demos, &sink()).unwrap(), 0.0, epsilon = 1e-12);
}

#[test]
fn vrmse_is_the_mean_of_per_demo_rms_errors() {
    // Errors of norm 5 on 3 points and of norm 1 on 7 points: mean of RMS = 3 (pooled RMS would be
    // sqrt((3*25 + 7)/10) = 2.86…).
    let demos = [demo_with_offset(3, [3.0, 4.0]), demo_with_offset(7, [0.0, -1.0])];
    assert_relative_eq!(vrmse(&demos, &sink()).unwrap(), 3.0, epsilon = 1e-12);
    let by_closure = vrmse_with(&demos, |x| [-x[0], -x[1]]).unwrap();
    assert_relative_eq!(by_closure, 3.0, epsilon = 1e-12);
}

#[test]
fn direction_error_cases() {
    assert_eq!(direction_error(&[1.0, 0.0], &[0.0, 3.0]), 1.0);
    assert_eq!(direction_error(&[2.0, 0.0], &[5.0, 0.0]), 0.0);
    assert_relative_eq!(direction_error(&[1.0, 1.0], &[-2.0, -2.0]), 2.0, epsilon = 1e-15);
    assert_relative_eq!(direction_error(&[1.0, 0.0], &[1.0, 1.0]), 1.0 - 0.5f64.sqrt(), epsilon = 1e-15);
    assert_eq!(direction_error(&[0.0, 0.0], &[0.0, 0.0]), 0.0);
    assert_eq!(direction_error(&[0.0, 0.0], &[1.0, 0.0]), 1.0);
    assert_eq!(direction_error(&[1.0, 0.0], &[0.0, 0.0]), 1.0);
}

#[test]
fn edot_for_perpendicular_fields_is_one() {
    let demos = [demo_with_offset(4, [0.0, 0.0])];
    // The model rotated by 90 degrees everywhere.
    let rotated = edot_with(&demos, |x| [x[1], -x[0]]).unwrap();
    assert_relative_eq!(rotated, 1.0, epsilon = 1e-12);
    let reversed = edot_with(&demos, |x| [x[0], x[1]]).unwrap();
    assert_relative_eq!(reversed, 2.0, epsilon = 1e-12);
}

#[test]
fn velocity_metrics_reject_bad_inputs() {
    let empty: [Demonstration<2>; 0] = [];
    assert!(matches!(vrmse(&empty, &sink()), Err(Error::TooFewPoints { .. })));
    let d3 = Demonstration { t: vec![0.0], pos: vec![[0.0; 3]], vel: vec![[0.0; 3]], acc: None };
    assert!(matches!(vrmse(&[d3], &sink()), Err(Error::DimensionMismatch { expected: 3, got: 2, .. })));
    let mut short = demo_with_offset(3, [0.0, 0.0]);
    short.vel.pop();
    assert!(matches!(edot(&[short], &sink()), Err(Error::DimensionMismatch { .. })));
}

fn line(n: usize, y: f64) -> Vec<[f64; 2]> {
    (0..n).map(|i| [i as f64, y]).collect()
}

#[test]
fn dtw_known_values() {
    let a = line(10, 0.0);
    assert_eq!(dtw_distance(&a, &a).unwrap(), 0.0);
    // Perpendicular offset 0.5: every pair costs >= 0.5, any path has >= 10 pairs, the diagonal has 10.
    assert_relative_eq!(dtw_distance(&a, &line(10, 0.5)).unwrap(), 5.0, epsilon = 1e-12);
    // Skipping the middle point costs its distance to a neighbour.
    let b = [[0.0, 0.0], [2.0, 0.0]];
    let c = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    assert_eq!(dtw_distance(&b, &c).unwrap(), 1.0);
    assert_eq!(dtw_distance(&c, &b).unwrap(), 1.0);
    // 3-D works the same way.
    let p = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let q = [[0.0, 2.0, 0.0], [0.0, 2.0, 1.0]];
    assert_relative_eq!(dtw_distance(&p, &q).unwrap(), 4.0, epsilon = 1e-12);
    let none: [[f64; 2]; 0] = [];
    assert!(dtw_distance(&none, &a).is_err());
}

/// The textbook full-table DTW, for comparison.
fn naive_dtw(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![f64::INFINITY; m + 1]; n + 1];
    d[0][0] = 0.0;
    for i in 1..=n {
        for j in 1..=m {
            let c = ((a[i - 1][0] - b[j - 1][0]).powi(2) + (a[i - 1][1] - b[j - 1][1]).powi(2)).sqrt();
            d[i][j] = c + d[i - 1][j].min(d[i][j - 1]).min(d[i - 1][j - 1]);
        }
    }
    d[n][m]
}

fn points(max: usize) -> impl Strategy<Value = Vec<[f64; 2]>> {
    prop::collection::vec([-10.0..10.0f64, -10.0..10.0f64], 1..max)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        rng_seed: RngSeed::Fixed(11),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..ProptestConfig::default()
    })]
    /// Two-row DTW equals the full table, and is symmetric.
    #[test]
    fn dtw_matches_full_table(a in points(20), b in points(20)) {
        let fast = dtw_distance(&a, &b).unwrap();
        prop_assert!((fast - naive_dtw(&a, &b)).abs() <= 1e-9 * (1.0 + fast));
        prop_assert!((fast - dtw_distance(&b, &a).unwrap()).abs() <= 1e-9 * (1.0 + fast));
    }

    /// SEA is non-negative, zero on identical inputs and invariant under a common translation.
    #[test]
    fn sea_basic_properties(a in points(15), b in points(15), shift in [-5.0..5.0f64, -5.0..5.0f64]) {
        prop_assume!(a.len() >= 2 && b.len() >= 2);
        let ab = swept_error_area(&a, &b).unwrap();
        prop_assert!(ab >= 0.0);
        prop_assert_eq!(swept_error_area(&a, &a).unwrap(), 0.0);
        let moved = |p: &[[f64; 2]]| p.iter().map(|q| [q[0] + shift[0], q[1] + shift[1]]).collect::<Vec<_>>();
        let shifted = swept_error_area(&moved(&a), &moved(&b)).unwrap();
        prop_assert!((shifted - ab).abs() <= 1e-9 * (1.0 + ab));
    }
}

#[test]
fn sea_known_values() {
    let a = line(10, 0.0);
    assert_eq!(swept_error_area(&a, &a).unwrap(), 0.0);
    // A 9 x 0.5 strip.
    assert_relative_eq!(swept_error_area(&a, &line(10, 0.5)).unwrap(), 4.5, epsilon = 1e-12);
    // Different lengths: the 3-point reproduction is resampled by index to 5 points; a 2 x 1 strip.
    let r = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    let d: Vec<[f64; 2]> = (0..5).map(|i| [0.5 * i as f64, 1.0]).collect();
    assert_relative_eq!(swept_error_area(&r, &d).unwrap(), 2.0, epsilon = 1e-12);
    // A twisted quadrilateral r0 r1 d1 d0 = (0,0) (2,0) (2,-1) (0,1): triangles (r0, r1, d1) and
    // (r0, d1, d0) have areas 1 and 1 (absolute areas, so the crossing does not cancel).
    let twisted = swept_error_area(&[[0.0, 0.0], [2.0, 0.0]], &[[0.0, 1.0], [2.0, -1.0]]).unwrap();
    assert_relative_eq!(twisted, 2.0, epsilon = 1e-12);
    assert!(matches!(swept_error_area(&r[..1], &d), Err(Error::TooFewPoints { needed: 2, got: 1, .. })));
}

#[test]
fn resampling_by_index() {
    let p = [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]];
    assert_eq!(resample_by_index(&p, 3), p.to_vec());
    assert_eq!(resample_by_index(&p, 5), vec![[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]]);
    assert_eq!(resample_by_index(&p, 2), vec![[0.0, 0.0], [1.0, 2.0]]);
    assert_eq!(resample_by_index(&p[..1], 3), vec![[0.0, 0.0]; 3]);
    assert!(resample_by_index::<2>(&[], 4).is_empty());
}
