//! Convergence from displaced starts: does the field bring starts *near* the demonstrations to the
//! attractor, not just the demonstrated starts?
//!
//! Two sets of starts (data units):
//! * **ring**: `K` starts evenly spaced on the circle of radius `r` around each demonstration's first
//!   point (angles `2 pi j / K`, `j < K`), i.e. `K` per demonstration;
//! * **grid**: the `n x n` nodes of the demonstrations' bounding box with each side enlarged by
//!   [`DisplacedParams::grid_margin`] of its length at both ends, skipping nodes inside the reach ball.
//!
//! Each start is rolled out and classified exactly as [`crate::stability::check_starts`] does (same
//! [`ValidStabilityParams`], [`crate::stability::classify`] on the same rollout), with the
//! [`Integrator`] of [`DisplacedParams`] (by default the adaptive Dormand–Prince method, largest step
//! 10 `dt`; or RK4 at the mean demonstration step `dt`), horizon `horizon_factor * T_mean` (`T_mean` the
//! mean demonstration duration), reach ball = the evaluation's reach radius. A [`crate::stability::Verdict::Timeout`] is split by what the
//! trajectory did during its last `stall_window * horizon` seconds: a path shorter than the reach radius
//! is a **stall** (it ended nearly at rest away from the attractor: a spurious equilibrium or a dead
//! slow zone), a longer one is **too slow** (still moving when the horizon ran out).

use crate::convergence::{CellVerdict, VerdictCounts, judge};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result, ensure_positive};
use crate::geometry::Rect;
use crate::grid::Grid;
use crate::integrate::{Method, Rollout, RolloutParams, rollout_into};
use crate::recorded::Demonstration2;
use crate::stability::{StabilityParams, ValidStabilityParams};

/// How displaced starts are integrated; `dt` is the mean demonstration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical RK4 at `dt` (4 field evaluations per step).
    Rk4,
    /// Dormand–Prince 5(4) ([`Method::Dopri5`]) with relative tolerance `rtol`, absolute tolerance
    /// `rtol * reach_radius`, first and largest step `max_step_factor * dt` (6 evaluations per step).
    /// Much cheaper than RK4 on starts that run to the horizon (cycles, stalls), same verdicts up to
    /// borderline cases (compare with `Rk4`).
    Adaptive {
        /// Relative tolerance (finite, > 0).
        rtol: f64,
        /// Largest step / `dt` (finite, > 0).
        max_step_factor: f64,
    },
}

/// Settings of the displaced-start protocol (lengths in data units). Validated by
/// [`super::EvalParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplacedParams {
    /// Starts on the ring around each demonstration start (0: no ring).
    pub ring_starts: usize,
    /// Radius of that ring (finite, > 0).
    pub ring_radius: f64,
    /// Grid nodes per axis (0: no grid, else >= 2).
    pub grid_nodes: usize,
    /// Bounding-box enlargement at each end of each side, as a fraction of the side (finite, >= 0).
    pub grid_margin: f64,
    /// Horizon as a multiple of the mean demonstration duration (finite, > 0).
    pub horizon_factor: f64,
    /// Fraction of the horizon at its end over which a timeout's path length is measured (in (0, 1]).
    pub stall_window: f64,
    /// `eps` of the cycle rule ([`crate::stability::is_cycle`]), data units (finite, > 0).
    pub cycle_radius: f64,
    /// The integrator.
    pub integrator: Integrator,
}

impl Default for DisplacedParams {
    /// The LASA setting: 8 starts on a 10 mm ring around each demonstration start, a 12 x 12 grid
    /// over the bounding box enlarged by 10% at each end of each side (20% per side), horizon 10x the
    /// mean duration, stall window its last 10% (one mean duration), cycle radius 0.5 mm, adaptive
    /// integration with `rtol = 1e-4` and steps up to 10 `dt`.
    fn default() -> Self {
        Self {
            ring_starts: 8,
            ring_radius: 10.0,
            grid_nodes: 12,
            grid_margin: 0.1,
            horizon_factor: 10.0,
            stall_window: 0.1,
            cycle_radius: 0.5,
            integrator: Integrator::Adaptive { rtol: 1e-4, max_step_factor: 10.0 },
        }
    }
}

impl DisplacedParams {
    /// Checks the ranges documented on the fields. Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<()> {
        ensure_positive("ring radius", self.ring_radius)?;
        ensure_positive("displaced horizon factor", self.horizon_factor)?;
        ensure_positive("cycle radius", self.cycle_radius)?;
        if let Integrator::Adaptive { rtol, max_step_factor } = self.integrator {
            ensure_positive("displaced rtol", rtol)?;
            ensure_positive("displaced max step factor", max_step_factor)?;
        }
        if self.grid_nodes == 1 {
            return Err(Error::OutOfRange { what: "grid nodes", value: 1.0, allowed: "0 or >= 2" });
        }
        if !(self.grid_margin >= 0.0 && self.grid_margin.is_finite()) {
            return Err(Error::OutOfRange {
                what: "grid margin",
                value: self.grid_margin,
                allowed: "finite and >= 0",
            });
        }
        if !(self.stall_window > 0.0 && self.stall_window <= 1.0) {
            return Err(Error::OutOfRange {
                what: "stall window",
                value: self.stall_window,
                allowed: "in (0, 1]",
            });
        }
        Ok(())
    }
}

/// One start and its fate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartFate {
    /// The start, data units.
    pub start: [f64; 2],
    /// What happened to it.
    pub fate: CellVerdict,
}

/// Counts of the two start sets for one system, and every failing start (for figures).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Convergence {
    /// Ring starts around the demonstration starts.
    pub ring: VerdictCounts,
    /// Grid starts.
    pub grid: VerdictCounts,
    /// Starts (of both sets) that did not reach, in rollout order.
    pub failures: Vec<StartFate>,
}

impl Convergence {
    /// Ring and grid together.
    pub fn all(&self) -> VerdictCounts {
        let mut c = self.ring;
        c.merge(&self.grid);
        c
    }
}

/// `count` starts on the circle of radius `radius` around each demonstration's first point
/// (`count` per demonstration, demonstration by demonstration). O(demos * count).
pub fn ring_starts(demos: &[Demonstration2], radius: f64, count: usize) -> Vec<[f64; 2]> {
    let tau = std::f64::consts::TAU;
    demos
        .iter()
        .filter_map(|d| d.pos.first())
        .flat_map(|c| {
            (0..count).map(move |j| {
                let a = tau * j as f64 / count as f64;
                [c[0] + radius * a.cos(), c[1] + radius * a.sin()]
            })
        })
        .collect()
}

/// The demonstrations' bounding box (including `attractor`), each side enlarged by `margin` of its
/// length at both ends (a degenerate side gets the other side's length). Errors:
/// [`Error::TooFewPoints`] without samples. O(samples).
pub fn enlarged_box(demos: &[Demonstration2], attractor: [f64; 2], margin: f64) -> Result<Rect> {
    let mut lo = attractor;
    let mut hi = attractor;
    let mut any = false;
    for p in demos.iter().flat_map(|d| &d.pos) {
        any = true;
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if !any {
        return Err(Error::TooFewPoints { what: "demonstration samples", needed: 1, got: 0 });
    }
    let side = [hi[0] - lo[0], hi[1] - lo[1]];
    let larger = side[0].max(side[1]).max(1e-9);
    let pad = |s: f64| margin * if s > 1e-9 * larger { s } else { larger };
    let (px, py) = (pad(side[0]), pad(side[1]));
    Rect::new([lo[0] - px, lo[1] - py], [hi[0] + px, hi[1] + py])
}

/// The `n x n` nodes of [`enlarged_box`], without those within `skip_radius` of `attractor`
/// (row-major). Errors: [`Error::TooFewPoints`] for `n < 2` or no samples. O(n^2 + samples).
pub fn grid_starts(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    margin: f64,
    n: usize,
    skip_radius: f64,
) -> Result<Vec<[f64; 2]>> {
    let rect = enlarged_box(demos, attractor, margin)?;
    let nodes = Grid::from_fn(rect, n, n, |p| p)?.into_values();
    let far = |p: &[f64; 2]| (p[0] - attractor[0]).hypot(p[1] - attractor[1]) > skip_radius;
    Ok(nodes.into_iter().filter(far).collect())
}

/// The diagnostic's settings for `demos`: the [`Integrator`] with the mean step `dt` (total duration /
/// total steps), horizon `horizon_factor * T_mean`, reach ball `reach_radius`, escape radius 100x the larger side of
/// the enlarged box plus the ring radius (only non-finite or runaway states diverge; the base brings
/// everything else back), the cycle rule with `cycle_radius` and 5% progress. Errors: demonstrations
/// with fewer than 2 samples or no duration, invalid values. O(demos).
pub fn stability_params(
    demos: &[Demonstration2],
    attractor: [f64; 2],
    reach_radius: f64,
    p: &DisplacedParams,
) -> Result<ValidStabilityParams> {
    let (mut duration, mut steps) = (0.0, 0usize);
    for d in demos {
        let (Some(t0), Some(t1)) = (d.t.first(), d.t.last()) else {
            return Err(Error::TooFewPoints { what: "demonstration samples", needed: 2, got: d.len() });
        };
        if d.len() < 2 || t1 <= t0 {
            return Err(Error::TooFewPoints { what: "demonstration samples", needed: 2, got: d.len() });
        }
        duration += t1 - t0;
        steps += d.len() - 1;
    }
    if steps == 0 {
        return Err(Error::TooFewPoints { what: "demonstrations", needed: 1, got: 0 });
    }
    let dt = duration / steps as f64;
    let horizon = p.horizon_factor * duration / demos.len() as f64;
    let rect = enlarged_box(demos, attractor, p.grid_margin)?;
    let escape = 100.0 * (rect.width().max(rect.height()) + p.ring_radius);
    let (method, step, max_steps) = match p.integrator {
        Integrator::Rk4 => (Method::Rk4, dt, (horizon / dt).ceil() as usize + 2),
        // Room for rejected attempts and steps far below the largest one.
        Integrator::Adaptive { rtol, max_step_factor } => (
            Method::Dopri5 { rtol, atol: rtol * reach_radius },
            max_step_factor * dt,
            4 * (horizon / dt).ceil() as usize + 16,
        ),
    };
    StabilityParams {
        rollout: RolloutParams {
            method,
            step,
            horizon,
            max_steps,
            attractor_radius: reach_radius,
            escape_radius: escape.max(2.0 * reach_radius),
        },
        cycle_radius: p.cycle_radius,
        cycle_progress: 0.05,
    }
    .check()
}

/// Rolls out every start and returns its [`CellVerdict`] ([`judge`]: the [`crate::stability::classify`] verdict, timeouts split by the
/// stall rule of the module docs). Cost: one rollout per start (at most `horizon / dt` RK4 steps, buffer
/// reused) plus O(len) for the cycle and stall rules. Errors: those of the rollout (non-finite start).
pub fn fates<D: Dynamics + ?Sized>(
    field: &D,
    starts: &[[f64; 2]],
    params: &ValidStabilityParams,
    stall_window: f64,
) -> Result<Vec<StartFate>> {
    let attractor = field.attractor().to_vec();
    let rollout_params = params.rollout();
    let (horizon, stall_distance) = (rollout_params.get().horizon, rollout_params.get().attractor_radius);
    let mut buffer = Rollout::empty(field.dim());
    let mut out = Vec::with_capacity(starts.len());
    for start in starts {
        rollout_into(field, start, rollout_params, &mut buffer)?;
        let fate = judge(&buffer, &attractor, params, stall_window * horizon, stall_distance);
        out.push(StartFate { start: *start, fate });
    }
    Ok(out)
}

/// The displaced-start protocol for one system: ring and grid starts of the module docs, rolled out
/// with [`stability_params`] and classified by [`fates`]. Cost: `demos * ring_starts + grid_nodes^2`
/// rollouts of at most `horizon_factor * T_mean / dt` RK4 steps each (a converging start stops
/// early). Errors: those of [`stability_params`], [`grid_starts`] and the rollouts.
pub fn convergence<D: Dynamics + ?Sized>(
    field: &D,
    demos: &[Demonstration2],
    reach_radius: f64,
    p: &DisplacedParams,
) -> Result<Convergence> {
    let attractor = match field.attractor() {
        [a, b] => [*a, *b],
        other => {
            return Err(Error::DimensionMismatch {
                what: "attractor for displaced starts",
                expected: 2,
                got: other.len(),
            });
        }
    };
    let params = stability_params(demos, attractor, reach_radius, p)?;
    let ring = ring_starts(demos, p.ring_radius, p.ring_starts);
    let grid = if p.grid_nodes >= 2 {
        grid_starts(demos, attractor, p.grid_margin, p.grid_nodes, reach_radius)?
    } else {
        Vec::new()
    };
    let mut out = Convergence::default();
    for (starts, counts) in [(&ring, &mut out.ring), (&grid, &mut out.grid)] {
        for sf in fates(field, starts, &params, p.stall_window)? {
            counts.add(sf.fate);
            if sf.fate != CellVerdict::Reached {
                out.failures.push(sf);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::LinearDynamics;
    use crate::stability::{Verdict, check_starts};

    /// A stable linear focus with a ring of zero velocity at radius 2 (a circle of spurious equilibria)
    /// and a limit cycle at radius 4: `xdot = g(|x|) A x`, `A` a spiral, `g` vanishing at 2.
    struct Rings;

    impl Dynamics for Rings {
        fn dim(&self) -> usize {
            2
        }
        fn attractor(&self) -> &[f64] {
            &[0.0, 0.0]
        }
        fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
            let r = x[0].hypot(x[1]);
            if r > 3.0 {
                // Rotation about the origin plus a pull onto the circle r = 4.
                let pull = 4.0 - r;
                out[0] = -x[1] + pull * x[0] / r;
                out[1] = x[0] + pull * x[1] / r;
            } else {
                let g = (r - 2.0).powi(2).min(1.0);
                out[0] = g * (-x[0] - 0.3 * x[1]);
                out[1] = g * (0.3 * x[0] - x[1]);
            }
        }
    }

    fn demo(start: [f64; 2]) -> Demonstration2 {
        let t: Vec<f64> = (0..101).map(|i| 0.01 * i as f64).collect();
        let pos = t.iter().map(|&t| [start[0] * (1.0 - t), start[1] * (1.0 - t)]).collect();
        Demonstration2::from_positions(t, pos).unwrap()
    }

    #[test]
    fn ring_and_grid_starts_are_where_the_docs_say() {
        let demos = [demo([3.0, 0.0]), demo([0.0, -1.0])];
        let ring = ring_starts(&demos, 0.5, 4);
        assert_eq!(ring.len(), 8);
        assert!((ring[0][0] - 3.5).abs() < 1e-12 && ring[0][1].abs() < 1e-12);
        assert!((ring[1][0] - 3.0).abs() < 1e-12 && (ring[1][1] - 0.5).abs() < 1e-12);
        assert!((ring[6][0] + 0.5).abs() < 1e-12 && (ring[6][1] + 1.0).abs() < 1e-12);
        // Box [0, 3] x [-1, 0], enlarged by 10% of each side at both ends.
        let rect = enlarged_box(&demos, [0.0, 0.0], 0.1).unwrap();
        assert!((rect.min()[0] + 0.3).abs() < 1e-12 && (rect.max()[0] - 3.3).abs() < 1e-12);
        assert!((rect.min()[1] + 1.1).abs() < 1e-12 && (rect.max()[1] - 0.1).abs() < 1e-12);
        let all = grid_starts(&demos, [0.0, 0.0], 0.1, 5, 0.0).unwrap();
        let skipped = grid_starts(&demos, [0.0, 0.0], 0.1, 5, 0.5).unwrap();
        assert_eq!(all.len(), 25);
        assert!(skipped.len() < 25 && skipped.iter().all(|p| p[0].hypot(p[1]) > 0.5));
        assert!(grid_starts(&[], [0.0, 0.0], 0.1, 5, 0.5).is_err());
    }

    #[test]
    fn fates_agree_with_the_core_diagnostic_and_split_timeouts() {
        let params = StabilityParams {
            rollout: RolloutParams {
                step: 0.02,
                horizon: 40.0,
                max_steps: 5000,
                attractor_radius: 0.05,
                ..RolloutParams::default()
            },
            cycle_radius: 0.05,
            cycle_progress: 0.05,
        }
        .check()
        .unwrap();
        // Inside the dead ring: converges. Just outside it: creeps towards r = 2 and stalls. Beyond
        // r = 3: the limit cycle.
        let starts = [[1.0, 0.5], [2.6, 0.0], [5.0, 0.0]];
        let got = fates(&Rings, &starts, &params, 0.1).unwrap();
        let kinds: Vec<_> = got.iter().map(|s| s.fate).collect();
        assert_eq!(kinds, vec![CellVerdict::Reached, CellVerdict::Stall, CellVerdict::Cycle]);
        let core = check_starts(&Rings, &starts, &params).unwrap();
        assert_eq!(
            core.starts.iter().map(|s| s.verdict).collect::<Vec<_>>(),
            vec![Verdict::Reached, Verdict::Timeout, Verdict::Cycle]
        );
        // A slow but moving start: the linear system at rate 0.02 does not reach within 40 s.
        let slow = LinearDynamics::planar(0.02, 0.0, [0.0, 0.0]).unwrap();
        let got = fates(&slow, &[[3.0, 0.0]], &params, 0.1).unwrap();
        assert_eq!(got[0].fate, CellVerdict::TooSlow);
    }

    #[test]
    fn convergence_counts_both_sets() {
        let demos = [demo([1.0, 0.5]), demo([-1.0, 0.8])];
        let p = DisplacedParams {
            ring_starts: 6,
            ring_radius: 0.3,
            grid_nodes: 4,
            cycle_radius: 0.01,
            ..DisplacedParams::default()
        };
        p.check().unwrap();
        let fast = LinearDynamics::planar(3.0, 0.0, [0.0, 0.0]).unwrap();
        let c = convergence(&fast, &demos, 0.01, &p).unwrap();
        let rk4 = DisplacedParams { integrator: Integrator::Rk4, ..p };
        assert_eq!(convergence(&fast, &demos, 0.01, &rk4).unwrap(), c, "same verdicts with RK4");
        assert_eq!(c.ring.total(), 12);
        assert_eq!(c.grid.total(), 16);
        assert_eq!(c.all().reached, 28, "{c:?}");
        assert!(c.failures.is_empty());
        assert_eq!(c.all().converged_percent(), 100.0);
        // Too slow for the horizon (10 x 1 s): every start fails and is listed.
        let slow = LinearDynamics::planar(0.1, 0.0, [0.0, 0.0]).unwrap();
        let c = convergence(&slow, &demos, 0.01, &p).unwrap();
        assert_eq!(c.all().too_slow, 28);
        assert_eq!(c.failures.len(), 28);
        assert_eq!(c.all().converged_percent(), 0.0);
    }

    #[test]
    fn bad_settings_are_rejected() {
        assert!(DisplacedParams::default().check().is_ok());
        for p in [
            DisplacedParams { ring_radius: 0.0, ..DisplacedParams::default() },
            DisplacedParams { grid_nodes: 1, ..DisplacedParams::default() },
            DisplacedParams { grid_margin: f64::NAN, ..DisplacedParams::default() },
            DisplacedParams { stall_window: 0.0, ..DisplacedParams::default() },
            DisplacedParams { horizon_factor: f64::INFINITY, ..DisplacedParams::default() },
            DisplacedParams {
                integrator: Integrator::Adaptive { rtol: 0.0, max_step_factor: 10.0 },
                ..DisplacedParams::default()
            },
        ] {
            assert!(p.check().is_err(), "{p:?}");
        }
    }
}
