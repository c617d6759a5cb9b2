//! The stability diagnostic: does every start reach the attractor, and if not, why — plus a scan for
//! equilibria other than the attractor (2-D).
//!
//! A reshaped field `M(x) f(x)` keeps the attractor only if `M` never rotates the flow by 90° or more and
//! `1 + kappa > 0`; this module checks the consequence numerically instead of trusting it.

use glam::{DMat2, DVec2};

use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::geometry::{Rect, ensure_planar};
use crate::grid::Grid;
use crate::integrate::{
    Outcome, Rollout, RolloutParams, ValidRolloutParams, distance, rollout_into, segment_distance,
};

/// Plain diagnostic settings; validate with [`StabilityParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityParams {
    /// How each start is rolled out (its `attractor_radius` defines "reached").
    pub rollout: RolloutParams,
    /// `eps` of the cycle rule (see [`is_cycle`]): finite, > 0.
    pub cycle_radius: f64,
    /// Largest relative decrease of `|x - x*|` over the closing loop still called "no progress",
    /// in `[0, 1)`.
    pub cycle_progress: f64,
}

impl Default for StabilityParams {
    /// Default rollout with `attractor_radius = 0.02`, `cycle_radius = 0.01`, `cycle_progress = 0.05`.
    fn default() -> Self {
        Self {
            rollout: RolloutParams { attractor_radius: 0.02, ..RolloutParams::default() },
            cycle_radius: 0.01,
            cycle_progress: 0.05,
        }
    }
}

/// [`StabilityParams`] that passed [`StabilityParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidStabilityParams {
    rollout: ValidRolloutParams,
    cycle_radius: f64,
    cycle_progress: f64,
}

impl ValidStabilityParams {
    /// The checked rollout settings.
    pub fn rollout(&self) -> &ValidRolloutParams {
        &self.rollout
    }
}

impl StabilityParams {
    /// Checks the rollout settings and the ranges documented on each field. Errors: [`Error::OutOfRange`].
    pub fn check(&self) -> Result<ValidStabilityParams> {
        let rollout = self.rollout.check()?;
        if !(self.cycle_radius > 0.0 && self.cycle_radius.is_finite()) {
            return Err(Error::OutOfRange {
                what: "cycle_radius",
                value: self.cycle_radius,
                allowed: "finite and > 0",
            });
        }
        if !(0.0..1.0).contains(&self.cycle_progress) {
            return Err(Error::OutOfRange {
                what: "cycle_progress",
                value: self.cycle_progress,
                allowed: "in [0, 1)",
            });
        }
        Ok(ValidStabilityParams {
            rollout,
            cycle_radius: self.cycle_radius,
            cycle_progress: self.cycle_progress,
        })
    }
}

/// What happened to one start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// Entered the attractor ball within the horizon.
    Reached,
    /// Did not, and the end of the trajectory closes a loop without approaching the attractor
    /// (rule on [`is_cycle`]).
    Cycle,
    /// Did not within the horizon or step cap, and no cycle was seen (slow convergence, or a spurious
    /// attractor: see [`find_equilibria`]).
    Timeout,
    /// Escaped, produced non-finite values, or the adaptive step collapsed.
    Diverged,
}

/// The verdict for one start.
#[derive(Debug, Clone, PartialEq)]
pub struct StartReport {
    /// The start point.
    pub start: Vec<f64>,
    /// The verdict.
    pub verdict: Verdict,
    /// Time at which the rollout stopped.
    pub end_time: f64,
    /// `|x_end - x*|` at that time.
    pub end_distance: f64,
}

/// Counts per verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Summary {
    /// Starts that reached the attractor.
    pub reached: usize,
    /// Starts caught in a cycle.
    pub cycle: usize,
    /// Starts that timed out.
    pub timeout: usize,
    /// Starts that diverged.
    pub diverged: usize,
}

impl Summary {
    /// Total number of starts.
    pub fn total(&self) -> usize {
        self.reached + self.cycle + self.timeout + self.diverged
    }

    /// Whether every start reached the attractor.
    pub fn all_reached(&self) -> bool {
        self.reached == self.total()
    }

    fn add(&mut self, v: Verdict) {
        match v {
            Verdict::Reached => self.reached += 1,
            Verdict::Cycle => self.cycle += 1,
            Verdict::Timeout => self.timeout += 1,
            Verdict::Diverged => self.diverged += 1,
        }
    }
}

/// Per-start verdicts and their counts.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityReport {
    /// One entry per start, in input order.
    pub starts: Vec<StartReport>,
    /// Counts per verdict.
    pub summary: Summary,
}

/// Rolls out from every start (each of length `field.dim()`) and classifies it.
///
/// Cost: one [`crate::integrate::rollout`] per start (buffers reused across starts) plus O(len) for the
/// cycle rule. Errors: those of the rollout (bad start length or values).
pub fn check_starts<D: Dynamics + ?Sized, S: AsRef<[f64]>>(
    field: &D,
    starts: &[S],
    params: &ValidStabilityParams,
) -> Result<StabilityReport> {
    let mut buffer = Rollout::empty(field.dim());
    let mut report =
        StabilityReport { starts: Vec::with_capacity(starts.len()), summary: Summary::default() };
    let attractor = field.attractor();
    for start in starts {
        let start = start.as_ref();
        rollout_into(field, start, &params.rollout, &mut buffer)?;
        let verdict = classify(&buffer, attractor, params);
        let end_distance = buffer.last().map_or(f64::NAN, |p| distance(p, attractor));
        report.summary.add(verdict);
        report.starts.push(StartReport {
            start: start.to_vec(),
            verdict,
            end_time: buffer.times().last().copied().unwrap_or(0.0),
            end_distance,
        });
    }
    Ok(report)
}

/// [`check_starts`] from the `nx * ny` nodes of a grid over `rect` (2-D fields only). Starts inside
/// the attractor ball count as reached. Errors: [`Error::DimensionMismatch`] if `field.dim() != 2`,
/// [`Error::TooFewPoints`] if `nx` or `ny < 2`.
pub fn check_grid<D: Dynamics + ?Sized>(
    field: &D,
    rect: &Rect,
    nx: usize,
    ny: usize,
    params: &ValidStabilityParams,
) -> Result<StabilityReport> {
    ensure_planar("field dimension for a 2-D grid", field)?;
    let starts = Grid::from_fn(*rect, nx, ny, |p| p)?.into_values();
    check_starts(field, &starts, params)
}

/// The verdict for a finished rollout. O(len).
pub fn classify(rollout: &Rollout, attractor: &[f64], params: &ValidStabilityParams) -> Verdict {
    match rollout.outcome() {
        Outcome::Reached => Verdict::Reached,
        Outcome::Diverged | Outcome::NonFinite => Verdict::Diverged,
        Outcome::Timeout | Outcome::StepCap => {
            if is_cycle(rollout, attractor, params.cycle_radius, params.cycle_progress) {
                Verdict::Cycle
            } else {
                Verdict::Timeout
            }
        }
    }
}

/// The cycle rule. With `p` the last point and `eps = radius`, walk the polyline backwards from `p`:
/// first past the points still within `2 eps` of `p`, then require a point farther than `2 eps` (the
/// trajectory *left* `p`), then find the first segment that comes within `eps` of `p` again (it
/// *returned*), ending at point `q`. It is a cycle if such a `q` exists and the loop made no progress:
/// `|p - x*| >= (1 - progress) |q - x*|`. Approaching a spurious equilibrium is not a cycle (it never
/// leaves); a spiral that still converges fails the progress test. O(len · dim).
pub fn is_cycle(rollout: &Rollout, attractor: &[f64], radius: f64, progress: f64) -> bool {
    let Some(p) = rollout.last() else {
        return false;
    };
    let n = rollout.len();
    let mut left = false;
    for k in (1..n).rev() {
        let (Some(a), Some(b)) = (rollout.point(k - 1), rollout.point(k)) else {
            return false;
        };
        if !left {
            left = distance(a, p) > 2.0 * radius;
            continue;
        }
        if segment_distance(a, b, p) <= radius {
            return distance(p, attractor) >= (1.0 - progress) * distance(b, attractor);
        }
    }
    false
}

/// An equilibrium `f(x) = 0` found by [`find_equilibria`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// Its position (Newton-refined).
    pub position: [f64; 2],
    /// Poincaré index `sign(det J)`: +1 for a node, focus or centre, -1 for a saddle, 0 if degenerate.
    pub index: i32,
    /// `|f(position)|` after refinement.
    pub residual: f64,
}

/// Equilibria of a 2-D field in `rect` other than the attractor ("no new equilibria" holds iff this
/// is empty).
///
/// Rule: sample `f` at the `(n + 1)^2` nodes of an `n x n` cell grid; seed Newton's method (central
/// finite-difference Jacobian, steps capped at one cell diagonal) at the centre of every cell whose
/// corner velocities wind around the origin (nonzero Poincaré index) and at every node where `|f|` is a
/// local minimum among its 8 neighbours (this catches index-0 and on-node equilibria). A seed is kept
/// if Newton converges to `|f| <= 1e-9 max|f|` within three cell diagonals of the seed, inside the
/// rect. Roots within one cell diagonal of the attractor, or of a root already kept, are dropped.
///
/// Cost: `(n + 1)^2` field evaluations plus about 5 per Newton iteration (at most 40 per seed), and
/// `O(n^2)` memory. Errors: [`Error::DimensionMismatch`] if `field.dim() != 2`,
/// [`Error::TooFewPoints`] if `n < 2`, [`Error::OutOfRange`] if `f` vanishes at every node.
pub fn find_equilibria<D: Dynamics + ?Sized>(field: &D, rect: &Rect, n: usize) -> Result<Vec<Equilibrium>> {
    ensure_planar("field dimension for equilibria", field)?;
    if n < 2 {
        return Err(Error::TooFewPoints { what: "equilibrium scan cells per axis", needed: 2, got: n });
    }
    let eval = |p: [f64; 2]| -> [f64; 2] {
        let mut v = [0.0; 2];
        field.velocity_into(&p, &mut v);
        v
    };
    let grid = Grid::from_fn(*rect, n + 1, n + 1, eval)?;
    let speed = |v: &[f64; 2]| if v[0].is_finite() && v[1].is_finite() { v[0].hypot(v[1]) } else { f64::NAN };
    let scale = grid.values().iter().map(speed).filter(|s| s.is_finite()).fold(0.0, f64::max);
    if scale <= 0.0 {
        return Err(Error::OutOfRange {
            what: "largest |f| over the equilibrium scan",
            value: scale,
            allowed: "> 0 (the field vanishes identically)",
        });
    }
    let [hx, hy] = grid.spacing();
    let diag = hx.hypot(hy);
    let speed_at = |i: usize, j: usize| grid.get(i, j).map_or(f64::NAN, speed);

    let mut seeds = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let s = speed_at(i, j);
            if !s.is_finite() {
                continue;
            }
            let neighbours = (-1i64..=1).flat_map(|dj| (-1i64..=1).map(move |di| (di, dj)));
            let is_min = neighbours.filter(|&d| d != (0, 0)).all(|(di, dj)| {
                let (Ok(ii), Ok(jj)) = (usize::try_from(i as i64 + di), usize::try_from(j as i64 + dj))
                else {
                    return true;
                };
                let t = speed_at(ii, jj);
                t.is_nan() || t >= s
            });
            if is_min {
                seeds.push(grid.node(i, j));
            }
            if i < n && j < n && winding(&grid, i, j) != 0 {
                let c = grid.node(i, j);
                seeds.push([c[0] + 0.5 * hx, c[1] + 0.5 * hy]);
            }
        }
    }

    let attractor = field.attractor();
    let mut found: Vec<Equilibrium> = Vec::new();
    for seed in seeds {
        let Some(eq) = newton(&eval, seed, rect, diag, 1e-9 * scale) else {
            continue;
        };
        if distance(&eq.position, attractor) <= diag {
            continue;
        }
        if let Some(other) = found.iter_mut().find(|o| distance(&o.position, &eq.position) <= diag) {
            if eq.residual < other.residual {
                *other = eq;
            }
            continue;
        }
        found.push(eq);
    }
    Ok(found)
}

/// Winding number of the corner velocities of cell `(i, j)` (counter-clockwise), 0 if any corner
/// velocity is zero or non-finite.
fn winding(grid: &Grid<[f64; 2]>, i: usize, j: usize) -> i32 {
    let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
    let mut angles = [0.0; 4];
    for (a, &(ci, cj)) in angles.iter_mut().zip(&corners) {
        let Some(v) = grid.get(ci, cj) else {
            return 0;
        };
        if !(v[0].is_finite() && v[1].is_finite()) || (v[0] == 0.0 && v[1] == 0.0) {
            return 0;
        }
        *a = v[1].atan2(v[0]);
    }
    let tau = std::f64::consts::TAU;
    let total: f64 = (0..4)
        .map(|k| {
            let d = angles[(k + 1) % 4] - angles[k];
            d - tau * (d / tau).round()
        })
        .sum();
    (total / tau).round() as i32
}

/// Newton's method for `f(x) = 0` from `seed`; `None` unless it converges to `|f| <= tol` inside
/// `rect` within `3 diag` of the seed. Each step `dx = J^{-1} f` (`DMat2::inverse`, after checking
/// `det J` is finite and nonzero) is capped at length `diag`.
fn newton(
    f: &impl Fn([f64; 2]) -> [f64; 2],
    seed: [f64; 2],
    rect: &Rect,
    diag: f64,
    tol: f64,
) -> Option<Equilibrium> {
    let seed = DVec2::from(seed);
    let mut x = seed;
    let fd = 1e-6 * diag;
    for _ in 0..40 {
        let v = DVec2::from(f(x.to_array()));
        let res = v.x.hypot(v.y);
        let j = jacobian(f, x, fd);
        let det = j.determinant();
        if res <= tol {
            if !rect.contains(x.to_array()) {
                return None;
            }
            let index = if det > 0.0 {
                1
            } else if det < 0.0 {
                -1
            } else {
                0
            };
            return Some(Equilibrium { position: x.to_array(), index, residual: res });
        }
        if !(det.is_finite() && det != 0.0 && res.is_finite()) {
            return None;
        }
        let mut dx = j.inverse() * v;
        let len = dx.length();
        if len > diag {
            dx *= diag / len;
        }
        x -= dx;
        if x.distance(seed) > 3.0 * diag {
            return None;
        }
    }
    None
}

/// Central-difference Jacobian, column `c` = `(f(x + h e_c) - f(x - h e_c)) / (2 h)` (`J[r][c] = d f_r / d x_c`).
fn jacobian(f: &impl Fn([f64; 2]) -> [f64; 2], x: DVec2, h: f64) -> DMat2 {
    let column = |e: DVec2| {
        (DVec2::from(f((x + h * e).to_array())) - DVec2::from(f((x - h * e).to_array()))) / (2.0 * h)
    };
    DMat2::from_cols(column(DVec2::X), column(DVec2::Y))
}
