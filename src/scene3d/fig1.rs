//! The seed's Fig. 1 as an example session: the stable linear system `x' = A x` in 3-D, reshaped by
//! one demonstration that follows an expanding spiral down around the `z` axis. The demonstration is
//! an authored path (synthetic, no data) sampled at 60 Hz and replayed through the session like a pen,
//! so the selected subset is the model's own choice.

use std::f64::consts::TAU;

use crate::demonstration::{DemoParams, TrainingPair};
use crate::dynamics::{BaseDynamics, LinearDynamics};
use crate::error::Result;
use crate::session::Session;
use crate::start::app_model_settings;

/// A 3-D pen path: samples `(t, [x, y, z])` in time order.
pub type PenPath3 = Vec<(f64, [f64; 3])>;

/// The example's system matrix `A` (row-major): a stable node, a little slower along `z`.
pub const A: [f64; 9] = [-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -0.8];

/// The box the example is shown in (min, max).
pub const BOUNDS: ([f64; 3], [f64; 3]) = ([-1.2, -1.2, -0.3], [1.2, 1.2, 1.5]);

/// Duration of the demonstration (seconds).
const SECONDS: f64 = 4.5;

/// The spiral at `s` in [0, 1]: two and a half turns around `z`, the radius growing from 0.1 to 0.65
/// while the height falls from 1.25 to 0.35.
pub fn spiral(s: f64) -> [f64; 3] {
    let (radius, height, angle) = (0.1 + 0.55 * s, 1.25 - 0.9 * s, 2.5 * TAU * s);
    [radius * angle.cos(), radius * angle.sin(), height]
}

/// The demonstration: [`spiral`] sampled at 60 Hz over 4.5 s. O(samples).
pub fn demonstration() -> PenPath3 {
    let n = (SECONDS * 60.0).ceil() as usize;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            (s * SECONDS, spiral(s))
        })
        .collect()
}

/// The base system of the example. Its matrix is a constant stable one, so this cannot fail in
/// practice; the `Result` is the validation's.
pub fn base() -> Result<BaseDynamics> {
    Ok(BaseDynamics::Linear(LinearDynamics::new(A.to_vec(), vec![0.0; 3])?))
}

/// A fresh 3-D session over [`base`] with the app's model settings (nothing demonstrated yet).
pub fn empty_session() -> Result<Session> {
    Session::new(base()?, app_model_settings(), DemoParams::default())
}

/// The example session: [`empty_session`] with the [`demonstration`] replayed as one stroke.
pub fn session() -> Result<Session> {
    let mut session = empty_session()?;
    session.begin_stroke()?;
    for (t, x) in demonstration() {
        session.push_sample(t, &x)?;
    }
    session.end_stroke();
    Ok(session)
}

/// Copy `copy` (>= 1) of the spiral as training pairs: turned about `z` by `47 copy` degrees and
/// shrunk by up to a third, velocities by finite differences. O(samples).
pub fn turned_spiral(copy: usize) -> Vec<TrainingPair> {
    let (turn, shrink) = (47f64.to_radians() * copy as f64, 1.0 - 0.33 * (copy % 7) as f64 / 6.0);
    let (s, c) = turn.sin_cos();
    let moved = |p: [f64; 3]| {
        [shrink * (c * p[0] - s * p[1]), shrink * (s * p[0] + c * p[1]), p[2] * (0.6 + 0.4 * shrink)]
    };
    demonstration()
        .windows(2)
        .map(|w| {
            let (a, b) = (moved(w[0].1), moved(w[1].1));
            let dt = w[1].0 - w[0].0;
            let xdot = std::array::from_fn::<f64, 3, _>(|k| (b[k] - a[k]) / dt);
            TrainingPair { x: a.to_vec(), xdot: xdot.to_vec() }
        })
        .collect()
}

/// The example with more demonstrations until its GP holds at least `min_m` points (for the 3-D
/// benchmark): [`turned_spiral`] copies 1, 2, ... (at most 60), each one stroke, offered ten pairs at a
/// time so the GP stops growing within ten pairs of `min_m`. O(copies * M^2).
pub fn dense_session(min_m: usize) -> Result<Session> {
    let mut session = session()?;
    for copy in 1..=60 {
        if session.model().len() >= min_m {
            break;
        }
        session.begin_stroke()?;
        for chunk in turned_spiral(copy).chunks(10) {
            session.push_pairs(chunk.to_vec())?;
            if session.model().len() >= min_m {
                break;
            }
        }
        session.end_stroke();
    }
    Ok(session)
}

/// Starts of the example's trajectories: a ring just above the spiral's beginning (they enter the
/// reshaped region), a ring at the attractor's height (they flow in below the spiral and never do)
/// and one in between, half-way up the spiral (some do).
pub fn starts() -> Vec<[f64; 3]> {
    let top = spiral(0.0);
    let circle = move |n: usize, centre: [f64; 3], radius: f64, phase: f64| {
        (0..n).map(move |k| {
            let a = phase + TAU * k as f64 / n as f64;
            [centre[0] + radius * a.cos(), centre[1] + radius * a.sin(), centre[2]]
        })
    };
    circle(8, [top[0], top[1], top[2] + 0.15], 0.12, 0.0)
        .chain(circle(10, [0.0, 0.0, 0.0], 1.1, 0.3))
        .chain(circle(6, [0.0, 0.0, 0.75], 1.1, 0.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Dynamics as _;

    #[test]
    fn the_spiral_expands_and_descends_inside_the_box() {
        let path = demonstration();
        assert_eq!(path.len(), 271);
        let radius = |p: [f64; 3]| p[0].hypot(p[1]);
        assert!(radius(path[0].1) < radius(path[path.len() - 1].1));
        assert!(path[0].1[2] > path[path.len() - 1].1[2]);
        for (_, p) in &path {
            assert!((0..3).all(|k| p[k] >= BOUNDS.0[k] && p[k] <= BOUNDS.1[k]), "{p:?}");
        }
        for p in starts() {
            assert!((0..3).all(|k| p[k] >= BOUNDS.0[k] && p[k] <= BOUNDS.1[k]), "{p:?}");
        }
    }

    #[test]
    fn the_dense_example_reaches_the_size_asked_for() {
        let session = dense_session(500).unwrap();
        assert!(session.model().len() >= 500, "M = {}", session.model().len());
        assert!(session.model().len() < 540, "M = {}", session.model().len());
    }

    #[test]
    fn the_example_selects_a_subset_of_its_demonstration() {
        let session = session().unwrap();
        let counts = session.counts();
        assert_eq!(session.model().base().dim(), 3);
        assert!(counts.collected > 200, "{counts:?}");
        assert!(counts.selected > 5 && counts.selected < counts.collected / 2, "{counts:?}");
    }
}
