//! Example sessions reproducing the seed's Fig. 2 with strokes authored here (synthetic, no data):
//! 2a / 2b a linear system with two different corrections, 2c a nonlinear original system, 2d several
//! reshaped regions; then one that shows a limit of the method (a loop drawn against the flow catches
//! every start outside it on a cycle). Each stroke is a path sampled at 60 Hz, replayed through the session like a pen.

use crate::dynamics::Preset;

use crate::start::{BaseKind, BaseSettings};

/// A pen path: samples `(t, [x, y])` in time order.
pub type PenPath = Vec<(f64, [f64; 2])>;

/// One example: the original dynamics and the strokes to replay.
#[derive(Debug, Clone, PartialEq)]
pub struct Example {
    /// Menu label.
    pub name: &'static str,
    /// Original dynamics.
    pub base: BaseSettings,
    /// Strokes, in order.
    pub strokes: Vec<PenPath>,
}

/// Samples `path(s)`, `s` in [0, 1], at 60 Hz over `seconds`. O(samples).
pub fn pen(seconds: f64, path: impl Fn(f64) -> [f64; 2]) -> PenPath {
    let n = (seconds * 60.0).ceil().max(2.0) as usize;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            (s * seconds, path(s))
        })
        .collect()
}

fn linear() -> BaseSettings {
    BaseSettings { kind: BaseKind::Linear, rate: 1.0, swirl_deg: 0.0, attractor: [0.0, 0.0] }
}

/// Labels of [`all`], in order.
pub const NAMES: [&str; 5] = [
    "Fig. 2a: linear, one detour",
    "Fig. 2b: linear, a loop-like swing",
    "Fig. 2c: nonlinear original flow",
    "Fig. 2d: several reshaped regions",
    "Limits: a loop against the flow",
];

/// Every example, in [`NAMES`] order.
pub fn all() -> Vec<Example> {
    let lerp = |a: [f64; 2], b: [f64; 2]| move |s: f64| [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
    vec![
        Example {
            name: NAMES[0],
            base: linear(),
            // Flow from the upper left is pushed right along y = 0.8 before it turns down.
            strokes: vec![pen(1.6, |s| [-1.6 + 1.5 * s, 0.8 + 0.15 * (std::f64::consts::PI * s).sin()])],
        },
        Example {
            name: NAMES[1],
            base: linear(),
            // A wide counter-clockwise swing on the right side, ending towards the attractor.
            strokes: vec![pen(2.2, |s| {
                let a = -1.2 + 2.6 * s;
                [0.55 + 0.8 * a.cos(), 0.0 + 0.8 * a.sin()]
            })],
        },
        Example {
            name: NAMES[2],
            base: BaseSettings { kind: BaseKind::Preset(Preset::Bend), ..linear() },
            strokes: vec![pen(1.4, |s| [1.5 - 1.2 * s, -0.9 + 0.7 * s * s])],
        },
        Example {
            name: NAMES[3],
            base: BaseSettings { swirl_deg: 25.0, ..linear() },
            strokes: vec![
                pen(1.0, lerp([-1.6, -0.6], [-0.7, -1.1])),
                pen(1.2, |s| [1.4 - 0.3 * s, 0.8 - 0.9 * s + 0.2 * (6.0 * s).sin()]),
                pen(1.0, lerp([-1.4, 1.2], [-0.4, 1.3])),
            ],
        },
        Example {
            name: NAMES[4],
            // Counter-clockwise around the attractor, against the base's clockwise swirl: the learned
            // rotation (about 120 degrees) points the flow outwards along the loop, so a limit cycle
            // forms on it. x* stays the only equilibrium and attracts inside the loop; every start
            // outside is caught on the cycle (the convergence layer shades them).
            base: BaseSettings { swirl_deg: 30.0, ..linear() },
            strokes: vec![pen(2.5, |s| {
                let a = std::f64::consts::TAU * 1.1 * s;
                [0.8 * a.cos(), 0.8 * a.sin()]
            })],
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn examples_are_valid_and_their_strokes_move_forward_in_time() {
        let all = all();
        assert_eq!(all.len(), NAMES.len());
        for ex in &all {
            assert!(ex.base.build().is_ok(), "{}", ex.name);
            for stroke in &ex.strokes {
                assert!(stroke.len() > 30);
                assert!(stroke.windows(2).all(|w| w[1].0 > w[0].0));
            }
        }
    }
}
