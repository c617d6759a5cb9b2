//! Property tests: evenly spaced streamlines of random stable linear systems keep their spacing
//! guarantee, stay finite and inside the rect; bilinear sampling reproduces affine fields.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use gpmds::dynamics::{Dynamics, LinearDynamics};
use gpmds::field::{SpacingParams, evenly_spaced_streamlines, sample_grid};
use gpmds::geometry::Rect;
use gpmds::integrate::{Method, RolloutParams, rollout};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn spacing_holds_for_random_linear_systems(
        rate in 0.1f64..3.0,
        swirl in -1.4f64..1.4,
        ax in -1.5f64..1.5,
        ay in -1.5f64..1.5,
        width in 1.0f64..6.0,
        test_ratio in 0.3f64..1.0,
    ) {
        let sys = LinearDynamics::planar(rate, swirl, [ax, ay]).unwrap();
        let rect = Rect::new([-0.5 * width, -1.0], [0.5 * width, 1.5]).unwrap();
        let d_sep = width / 15.0;
        let params = SpacingParams { test_ratio, ..SpacingParams::default() }.check().unwrap();
        let lines = evenly_spaced_streamlines(&sys, &rect, d_sep, &params).unwrap();
        prop_assert!(!lines.is_empty());
        let d_test = test_ratio * d_sep;
        let pts: Vec<([f64; 2], usize)> =
            lines.iter().enumerate().flat_map(|(i, l)| l.points.iter().map(move |&p| (p, i))).collect();
        for l in &lines {
            prop_assert!(l.points.iter().flatten().chain(&l.speeds).all(|v| v.is_finite()));
            prop_assert!(l.points.iter().all(|p| rect.contains(*p)));
            prop_assert!(l.length() >= d_sep - 1e-12);
        }
        for (i, &(p, a)) in pts.iter().enumerate() {
            for &(q, b) in &pts[i + 1..] {
                if a != b {
                    prop_assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= d_test * (1.0 - 1e-9));
                }
            }
        }
    }

    #[test]
    fn bilinear_velocity_grid_is_exact_for_linear_fields(
        rate in 0.1f64..3.0,
        swirl in -1.4f64..1.4,
        u in 0.0f64..=1.0,
        v in 0.0f64..=1.0,
        nx in 2usize..9,
        ny in 2usize..9,
    ) {
        let sys = LinearDynamics::planar(rate, swirl, [0.2, -0.3]).unwrap();
        let rect = Rect::new([-1.0, -2.0], [2.0, 1.0]).unwrap();
        let g = sample_grid(&sys, &rect, nx, ny).unwrap();
        let p = rect.lerp(u, v);
        let s = g.sample(p).unwrap();
        let e = sys.velocity(&p);
        prop_assert!((s[0] - e[0]).abs() < 1e-9 && (s[1] - e[1]).abs() < 1e-9);
    }

    #[test]
    fn rk4_and_dopri5_agree(
        rate in 0.2f64..2.0,
        swirl in -1.2f64..1.2,
        x in -2.0f64..2.0,
        y in -2.0f64..2.0,
    ) {
        let sys = LinearDynamics::planar(rate, swirl, [0.0, 0.0]).unwrap();
        let base = RolloutParams { horizon: 1.0, attractor_radius: 0.0, ..RolloutParams::default() };
        let rk4 = rollout(&sys, &[x, y], &base.check().unwrap()).unwrap();
        let dp = RolloutParams { method: Method::Dopri5 { rtol: 1e-10, atol: 1e-10 }, step: 0.5, ..base };
        let dp = rollout(&sys, &[x, y], &dp.check().unwrap()).unwrap();
        let (a, b) = (rk4.last().unwrap(), dp.last().unwrap());
        prop_assert!((a[0] - b[0]).hypot(a[1] - b[1]) < 1e-7, "{a:?} vs {b:?}");
    }
}
