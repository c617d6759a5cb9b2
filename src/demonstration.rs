//! From time-stamped pen samples `(t, x)` to training pairs `(x, xdot)`.
//!
//! Pipeline (identical for the batch [`training_pairs`] and the streaming [`StrokeBuilder`]):
//!
//! 1. **Validate** each sample: finite time and coordinates ([`Error::NonFiniteSample`]), times
//!    non-decreasing ([`Error::TimeDecreasing`]); both name the sample index.
//! 2. **Drop** samples whose time equals the previous kept sample's (zero-duration parts, including
//!    exact duplicates; the first one at a given time is kept). In arc-length mode samples whose
//!    position equals the previous kept position (zero-length parts) are dropped as well.
//! 3. **Resample** on a uniform grid of the parameter `u` by linear interpolation of position *and* time:
//!    * [`Resampling::Time`] (default): `u = t`, grid `t_0 + k dt`. A run of equal positions (a pause) is
//!      kept as stationary grid points, so the timing stays honest; the pause filter then drops them.
//!    * [`Resampling::ArcLength`]: `u` = cumulative path length, grid `k ds`. Spacing is even along the
//!      path whatever the pen speed; a pause has no length, so its duration is absorbed by the next
//!      segment (which then looks slower).
//! 4. **Differentiate** with a Savitzky–Golay filter (polynomial order 2, odd `window`): with
//!    `D[y]_i = sum_j c_j y_{i+j}` the least-squares derivative along the grid index,
//!    `xdot_i = D[x]_i / D[t]_i` (in time mode `D[t] = dt` up to rounding). Near the ends the window
//!    is truncated to the samples that exist (one-sided at the very ends; order lowered to 1 when only
//!    two samples are available; a lone sample has no velocity).
//! 5. **Drop pauses**: pairs with `|xdot| < min_speed` (or a non-positive `D[t]`) are discarded, so
//!    stationary stretches never become `kappa ~ -1` targets.
//!
//! Each pair stores the resampled (not smoothed) position. Cost: O(G · window · D) for G grid points,
//! G ≈ duration / dt (or length / ds) — note a long pause in time mode costs its grid points too.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ensure_positive};

/// Savitzky–Golay polynomial order used for the derivative.
pub const SG_ORDER: usize = 2;

/// Largest accepted filter window.
pub const MAX_WINDOW: usize = 51;

/// Largest grid extent (stroke duration / dt, or length / ds) accepted, so a wild timestamp cannot
/// make one sample expand into an unbounded number of grid points.
pub const MAX_GRID_POINTS: f64 = 1e6;

/// How the stroke is resampled before differentiation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Resampling {
    /// Uniform in time, step `dt` (keeps the demonstrated timing and pauses).
    #[default]
    Time,
    /// Uniform in path length, step `ds` (even spatial coverage; pauses vanish).
    ArcLength,
}

/// Demonstration processing parameters as the UI sets them; validate with [`DemoParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DemoParams {
    /// Resampling mode.
    pub resampling: Resampling,
    /// Time step (seconds) of [`Resampling::Time`]; `> 0`.
    pub dt: f64,
    /// Path-length step (world units) of [`Resampling::ArcLength`]; `> 0`.
    pub ds: f64,
    /// Savitzky–Golay window in grid samples: odd, `3..=MAX_WINDOW`.
    pub window: usize,
    /// Pairs slower than this (world units per second) are pauses and are dropped; `> 0`.
    pub min_speed: f64,
}

impl Default for DemoParams {
    /// `Time` resampling at 50 Hz, `ds = 0.01`, window 7, `min_speed = 1e-3` (scale the last two with
    /// the world units).
    fn default() -> Self {
        Self { resampling: Resampling::Time, dt: 0.02, ds: 0.01, window: 7, min_speed: 1e-3 }
    }
}

impl DemoParams {
    /// Validates every field ([`Error::OutOfRange`] naming it) and precomputes the Savitzky–Golay
    /// coefficients for every truncated window. Cost O(window^3).
    pub fn check(&self) -> Result<CheckedDemoParams> {
        ensure_positive("dt", self.dt)?;
        ensure_positive("ds", self.ds)?;
        ensure_positive("min_speed", self.min_speed)?;
        if self.window < 3 || self.window > MAX_WINDOW || self.window.is_multiple_of(2) {
            return Err(Error::OutOfRange {
                what: "window",
                value: self.window as f64,
                allowed: "odd, 3..=51",
            });
        }
        let sg = SgTable::new(self.window / 2)?;
        Ok(CheckedDemoParams { params: *self, sg })
    }
}

/// Validated [`DemoParams`] plus the Savitzky–Golay coefficient table. Only [`DemoParams::check`]
/// makes one.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedDemoParams {
    params: DemoParams,
    sg: SgTable,
}

impl CheckedDemoParams {
    /// The validated parameters.
    pub fn params(&self) -> &DemoParams {
        &self.params
    }

    fn step(&self) -> f64 {
        match self.params.resampling {
            Resampling::Time => self.params.dt,
            Resampling::ArcLength => self.params.ds,
        }
    }
}

/// Derivative coefficients for every window `[-a, b]`, `a, b <= h`.
#[derive(Debug, Clone, PartialEq)]
struct SgTable {
    half: usize,
    /// Concatenated coefficient rows; entry `(a, b)` starts at `starts[a * (half + 1) + b]` and has
    /// `a + b + 1` values (none when `a + b = 0`).
    coeffs: Vec<f64>,
    starts: Vec<usize>,
}

impl SgTable {
    fn new(half: usize) -> Result<Self> {
        let mut coeffs = Vec::new();
        let mut starts = Vec::with_capacity((half + 1) * (half + 1));
        for a in 0..=half {
            for b in 0..=half {
                starts.push(coeffs.len());
                if a + b > 0 {
                    coeffs.extend(sg_derivative(a, b, SG_ORDER.min(a + b))?);
                }
            }
        }
        Ok(Self { half, coeffs, starts })
    }

    fn get(&self, a: usize, b: usize) -> &[f64] {
        let start = self.starts[a * (self.half + 1) + b];
        let len = if a + b == 0 { 0 } else { a + b + 1 };
        &self.coeffs[start..start + len]
    }
}

/// Least-squares derivative weights at offset 0 for the nodes `j = -a..=b`: the polynomial of degree
/// `order` fitted to `y_j` has slope `sum_j c_j y_j` at 0, `c = e_1^T (V^T V)^{-1} V^T`, `V_jp = j^p`.
/// Needs `a + b >= order`. Cost O((a+b) order^2).
fn sg_derivative(a: usize, b: usize, order: usize) -> Result<Vec<f64>> {
    let m = a + b + 1;
    let v = DMatrix::from_fn(m, order + 1, |r, p| (r as f64 - a as f64).powi(p as i32));
    let vt = v.transpose();
    let gram = &vt * &v;
    let Some(chol) = gram.clone().cholesky() else {
        return Err(Error::NotPositiveDefinite { row: 0, pivot: gram[(0, 0)] });
    };
    let w = chol.solve(&vt);
    Ok((0..m).map(|j| w[(1, j)]).collect())
}

/// One training pair: a position on the stroke and the demonstrated velocity there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingPair {
    /// Resampled position (length D).
    pub x: Vec<f64>,
    /// Estimated velocity (length D), `|xdot| >= min_speed`.
    pub xdot: Vec<f64>,
}

impl TrainingPair {
    /// Errors ([`Error::DimensionMismatch`] naming `what`) unless both vectors have length `dim`. O(1).
    pub fn check_dim(&self, dim: usize, what: &'static str) -> Result<()> {
        for v in [&self.x, &self.xdot] {
            if v.len() != dim {
                return Err(Error::DimensionMismatch { what, expected: dim, got: v.len() });
            }
        }
        Ok(())
    }
}

/// The median of the speeds `|v|` (the upper one for an even count; 0 for none): a recorded
/// demonstration's reference speed for the rest rule ([`crate::model::GpMds::set_stroke_speed`]).
/// O(n log n).
pub fn median_speed<'a>(velocities: impl IntoIterator<Item = &'a [f64]>) -> f64 {
    let mut speeds: Vec<f64> =
        velocities.into_iter().map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt()).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.get(speeds.len() / 2).copied().unwrap_or(0.0)
}

/// Incremental validation, dropping and resampling (steps 1–3), shared by batch and streaming.
#[derive(Debug, Clone)]
struct Resampler {
    dim: usize,
    resampling: Resampling,
    step: f64,
    /// Samples accepted so far (the next sample's index).
    accepted: usize,
    last_time: f64,
    /// Last kept sample: time, parameter u, position.
    kept_t: f64,
    kept_u: f64,
    kept_x: Vec<f64>,
    origin: f64,
    next_k: usize,
}

impl Resampler {
    fn new(dim: usize, params: &CheckedDemoParams) -> Self {
        Self {
            dim,
            resampling: params.params.resampling,
            step: params.step(),
            accepted: 0,
            last_time: f64::NEG_INFINITY,
            kept_t: 0.0,
            kept_u: 0.0,
            kept_x: Vec::with_capacity(dim),
            origin: 0.0,
            next_k: 0,
        }
    }

    /// Validates before touching any state, then appends the new grid points to `ts` / `xs`.
    fn push(&mut self, t: f64, x: &[f64], ts: &mut Vec<f64>, xs: &mut Vec<f64>) -> Result<()> {
        let index = self.accepted;
        if x.len() != self.dim {
            return Err(Error::DimensionMismatch {
                what: "sample position",
                expected: self.dim,
                got: x.len(),
            });
        }
        if !t.is_finite() {
            return Err(Error::NonFiniteSample { index, what: "time", value: t });
        }
        if let Some(&value) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFiniteSample { index, what: "position", value });
        }
        if t < self.last_time {
            return Err(Error::TimeDecreasing { index, previous: self.last_time, time: t });
        }
        if index == 0 {
            self.accepted = 1;
            self.last_time = t;
            self.kept_t = t;
            self.kept_x.extend_from_slice(x);
            self.kept_u = match self.resampling {
                Resampling::Time => t,
                Resampling::ArcLength => 0.0,
            };
            self.origin = self.kept_u;
            ts.push(t);
            xs.extend_from_slice(x);
            self.next_k = 1;
            return Ok(());
        }
        // Parameter of the new sample; `None` for a dropped (zero-duration / zero-length) sample.
        let u = match self.resampling {
            _ if t == self.kept_t => None,
            Resampling::Time => Some(t),
            Resampling::ArcLength => {
                let len = x.iter().zip(&self.kept_x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                Some(self.kept_u + len).filter(|&u| u > self.kept_u)
            }
        };
        if let Some(u) = u {
            let grid = (u - self.origin) / self.step;
            if !(grid.is_finite() && grid <= MAX_GRID_POINTS) {
                return Err(Error::OutOfRange {
                    what: "stroke extent in grid steps",
                    value: grid,
                    allowed: "<= 1e6 (raise dt/ds)",
                });
            }
        }
        self.accepted += 1;
        self.last_time = t;
        let Some(u) = u else {
            return Ok(());
        };
        loop {
            let uk = self.origin + self.next_k as f64 * self.step;
            if uk > u {
                break;
            }
            let w = (uk - self.kept_u) / (u - self.kept_u);
            ts.push(self.kept_t + w * (t - self.kept_t));
            xs.extend(self.kept_x.iter().zip(x).map(|(a, b)| a + w * (b - a)));
            self.next_k += 1;
        }
        self.kept_t = t;
        self.kept_u = u;
        self.kept_x.copy_from_slice(x);
        Ok(())
    }
}

/// Steps 4–5 at local index `i` of the buffers with window `[-a, b]`; `None` for no velocity or a pause.
fn pair_at(
    params: &CheckedDemoParams,
    dim: usize,
    ts: &[f64],
    xs: &[f64],
    i: usize,
    a: usize,
    b: usize,
) -> Option<TrainingPair> {
    let c = params.sg.get(a, b);
    if c.is_empty() {
        return None;
    }
    let lo = i - a;
    let dt: f64 = c.iter().zip(&ts[lo..=i + b]).map(|(c, t)| c * t).sum();
    if dt.is_nan() || dt <= 0.0 {
        return None;
    }
    let xdot: Vec<f64> = (0..dim)
        .map(|d| c.iter().enumerate().map(|(j, c)| c * xs[(lo + j) * dim + d]).sum::<f64>() / dt)
        .collect();
    let speed = xdot.iter().map(|v| v * v).sum::<f64>().sqrt();
    if speed.is_nan() || speed < params.params.min_speed || speed.is_infinite() {
        return None;
    }
    Some(TrainingPair { x: xs[i * dim..(i + 1) * dim].to_vec(), xdot })
}

/// Window `[-a, b]` for global grid index `i` of `total` known points.
fn window(half: usize, i: usize, total: usize) -> (usize, usize) {
    (half.min(i), half.min(total - 1 - i))
}

/// Batch: training pairs of one stroke. `times` has N entries, `positions` is row-major N x `dim`.
///
/// Errors: [`Error::TooFewPoints`] (no samples), [`Error::OutOfRange`] (`dim = 0`),
/// [`Error::DimensionMismatch`], [`Error::NonFiniteSample`] / [`Error::TimeDecreasing`] naming the
/// first bad sample. A stroke with a single distinct sample yields no pairs. Cost: see the module docs.
///
/// ```
/// use gpmds::demonstration::{DemoParams, training_pairs};
/// let params = DemoParams::default().check().unwrap();
/// let times: Vec<f64> = (0..50).map(|i| i as f64 * 0.02).collect();
/// let positions: Vec<f64> = times.iter().flat_map(|&t| [t, 2.0 * t]).collect();
/// let pairs = training_pairs(&times, &positions, 2, &params).unwrap();
/// assert!(pairs.iter().all(|p| (p.xdot[0] - 1.0).abs() < 1e-9 && (p.xdot[1] - 2.0).abs() < 1e-9));
/// ```
pub fn training_pairs(
    times: &[f64],
    positions: &[f64],
    dim: usize,
    params: &CheckedDemoParams,
) -> Result<Vec<TrainingPair>> {
    if dim == 0 {
        return Err(Error::OutOfRange { what: "dim", value: 0.0, allowed: ">= 1" });
    }
    if times.is_empty() {
        return Err(Error::TooFewPoints { what: "demonstration", needed: 1, got: 0 });
    }
    if positions.len() != times.len() * dim {
        return Err(Error::DimensionMismatch {
            what: "positions (N x dim)",
            expected: times.len() * dim,
            got: positions.len(),
        });
    }
    let mut resampler = Resampler::new(dim, params);
    let (mut ts, mut xs) = (Vec::new(), Vec::new());
    for (t, x) in times.iter().zip(positions.chunks_exact(dim)) {
        resampler.push(*t, x, &mut ts, &mut xs)?;
    }
    let half = params.sg.half;
    Ok((0..ts.len())
        .filter_map(|i| {
            let (a, b) = window(half, i, ts.len());
            pair_at(params, dim, &ts, &xs, i, a, b)
        })
        .collect())
}

/// Streaming: feed a live stroke sample by sample and receive each pair as soon as it is final,
/// i.e. once the `window / 2` grid points after it exist; [`StrokeBuilder::finish`] flushes the tail
/// with truncated windows. The concatenated output equals [`training_pairs`] on the same samples
/// (property-tested). Memory O(window · D); cost per sample as in the batch path.
///
/// ```
/// use gpmds::demonstration::{DemoParams, StrokeBuilder};
/// let params = DemoParams { window: 5, ..DemoParams::default() }.check().unwrap();
/// let mut stroke = StrokeBuilder::new(2, &params).unwrap();
/// let mut pairs = Vec::new();
/// for i in 0..10 {
///     let t = i as f64 * 0.02;
///     stroke.push(t, &[t, 0.0], &mut pairs).unwrap();
/// }
/// assert_eq!(pairs.len(), 8); // the last window/2 = 2 grid points wait for future samples
/// assert_eq!(stroke.finish(&mut pairs), 2);
/// ```
#[derive(Debug, Clone)]
pub struct StrokeBuilder {
    params: CheckedDemoParams,
    resampler: Resampler,
    /// Grid times / positions from global index `base` on.
    ts: Vec<f64>,
    xs: Vec<f64>,
    base: usize,
    /// Next global grid index to emit.
    emitted: usize,
}

impl StrokeBuilder {
    /// A builder for a `dim`-dimensional stroke ([`Error::OutOfRange`] if `dim = 0`). Cost O(window).
    pub fn new(dim: usize, params: &CheckedDemoParams) -> Result<Self> {
        if dim == 0 {
            return Err(Error::OutOfRange { what: "dim", value: 0.0, allowed: ">= 1" });
        }
        Ok(Self {
            params: params.clone(),
            resampler: Resampler::new(dim, params),
            ts: Vec::new(),
            xs: Vec::new(),
            base: 0,
            emitted: 0,
        })
    }

    /// Samples accepted so far (the index the next sample will be reported under in errors).
    pub fn samples(&self) -> usize {
        self.resampler.accepted
    }

    /// Adds one sample; appends newly final pairs to `out` and returns how many. On error
    /// ([`Error::DimensionMismatch`], [`Error::NonFiniteSample`], [`Error::TimeDecreasing`]) the sample
    /// is rejected and the builder is unchanged. Amortised O(window · D) per grid point.
    pub fn push(&mut self, t: f64, x: &[f64], out: &mut Vec<TrainingPair>) -> Result<usize> {
        self.resampler.push(t, x, &mut self.ts, &mut self.xs)?;
        let half = self.params.sg.half;
        let dim = self.resampler.dim;
        let total = self.base + self.ts.len();
        let before = out.len();
        while self.emitted + half < total {
            let (a, b) = window(half, self.emitted, total);
            out.extend(pair_at(&self.params, dim, &self.ts, &self.xs, self.emitted - self.base, a, b));
            self.emitted += 1;
        }
        // Keep the `half` points before the next one to emit; drain in chunks (amortised O(1)).
        let keep_from = self.emitted.saturating_sub(half);
        if keep_from - self.base > 4 * (half + 1) {
            let drop = keep_from - self.base;
            self.ts.drain(..drop);
            self.xs.drain(..drop * dim);
            self.base = keep_from;
        }
        Ok(out.len() - before)
    }

    /// Ends the stroke: appends the remaining pairs (truncated windows) to `out`, returns how many.
    pub fn finish(self, out: &mut Vec<TrainingPair>) -> usize {
        let half = self.params.sg.half;
        let total = self.base + self.ts.len();
        let before = out.len();
        for i in self.emitted..total {
            let (a, b) = window(half, i, total);
            out.extend(pair_at(&self.params, self.resampler.dim, &self.ts, &self.xs, i - self.base, a, b));
        }
        out.len() - before
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{Rng as _, SeedableRng as _, rngs::StdRng};

    fn params(resampling: Resampling, window: usize, min_speed: f64) -> CheckedDemoParams {
        DemoParams { resampling, dt: 0.01, ds: 0.02, window, min_speed }.check().unwrap()
    }

    #[test]
    fn sg_weights_reproduce_quadratics() {
        let y = |j: f64| 0.5 - 1.5 * j + 0.25 * j * j;
        for (a, b) in [(3, 3), (0, 3), (3, 0), (1, 2), (2, 5)] {
            let c = sg_derivative(a, b, 2).unwrap();
            let d: f64 = c.iter().enumerate().map(|(k, c)| c * y(k as f64 - a as f64)).sum();
            assert!((d + 1.5).abs() < 1e-12, "({a},{b}): {d}");
        }
        // Classic centred 5-point weights: (-2, -1, 0, 1, 2) / 10.
        let c = sg_derivative(2, 2, 2).unwrap();
        for (got, want) in c.iter().zip([-0.2, -0.1, 0.0, 0.1, 0.2]) {
            assert!((got - want).abs() < 1e-15);
        }
    }

    #[test]
    fn params_are_validated() {
        let ok = DemoParams::default();
        assert!(ok.check().is_ok());
        for bad in [
            DemoParams { window: 4, ..ok },
            DemoParams { window: 1, ..ok },
            DemoParams { window: 53, ..ok },
            DemoParams { dt: 0.0, ..ok },
            DemoParams { ds: f64::NAN, ..ok },
            DemoParams { min_speed: -1.0, ..ok },
        ] {
            assert!(matches!(bad.check(), Err(Error::OutOfRange { .. })), "{bad:?}");
        }
    }

    fn circle(seed: u64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let mut rng = StdRng::seed_from_u64(seed);
        let (omega, radius) = (2.0, 1.5);
        let times: Vec<f64> = (0..n).map(|i| i as f64 * 0.016 + rng.random_range(-0.005..0.005)).collect();
        let pos =
            times.iter().flat_map(|&t| [radius * (omega * t).cos(), radius * (omega * t).sin()]).collect();
        (times, pos)
    }

    #[test]
    fn circle_velocities_are_within_a_few_percent() {
        let (omega, radius) = (2.0, 1.5);
        let (times, pos) = circle(7, 300);
        for mode in [Resampling::Time, Resampling::ArcLength] {
            let pairs = training_pairs(&times, &pos, 2, &params(mode, 7, 1e-3)).unwrap();
            assert!(pairs.len() > 100, "{mode:?}: {}", pairs.len());
            let mut worst = 0.0f64;
            for p in &pairs {
                let a = p.x[1].atan2(p.x[0]);
                let truth = [-omega * radius * a.sin(), omega * radius * a.cos()];
                let err = (p.xdot[0] - truth[0]).hypot(p.xdot[1] - truth[1]) / (omega * radius);
                worst = worst.max(err);
            }
            assert!(worst < 0.03, "{mode:?}: worst relative velocity error {worst}");
        }
    }

    #[test]
    fn pauses_and_repeats_are_dropped() {
        // Line at unit speed, a 1 s pause (repeated position, fresh times), then onwards.
        let mut times = Vec::new();
        let mut pos = Vec::new();
        for i in 0..=100 {
            let t = i as f64 * 0.01;
            times.push(t);
            pos.extend([t, 0.0]);
        }
        for i in 1..=100 {
            times.push(1.0 + i as f64 * 0.01);
            pos.extend([1.0, 0.0]);
        }
        for i in 1..=100 {
            let t = 2.0 + i as f64 * 0.01;
            times.push(t);
            pos.extend([t - 1.0, 0.0]);
        }
        let at_pause = |pairs: &[TrainingPair]| pairs.iter().filter(|p| p.x == [1.0, 0.0]).count();
        let filtered = training_pairs(&times, &pos, 2, &params(Resampling::Time, 7, 0.2)).unwrap();
        let unfiltered = training_pairs(&times, &pos, 2, &params(Resampling::Time, 7, 1e-300)).unwrap();
        assert!(at_pause(&unfiltered) > 90, "{}", at_pause(&unfiltered));
        assert!(at_pause(&filtered) <= 7, "{}", at_pause(&filtered));
        assert!(filtered.iter().all(|p| p.xdot[0] >= 0.2 && p.xdot[1].abs() < 1e-9));

        // Exact duplicate samples change nothing.
        let dup_t: Vec<f64> = times.iter().flat_map(|&t| [t, t]).collect();
        let dup_x: Vec<f64> = pos.chunks(2).flat_map(|c| [c[0], c[1], c[0], c[1]]).collect();
        for mode in [Resampling::Time, Resampling::ArcLength] {
            let p = params(mode, 5, 0.2);
            assert_eq!(
                training_pairs(&dup_t, &dup_x, 2, &p).unwrap(),
                training_pairs(&times, &pos, 2, &p).unwrap()
            );
        }
        // In arc-length mode the pause's repeated positions are dropped, so nothing sits at the pause
        // position except the single grid point that lands there.
        let arc = training_pairs(&times, &pos, 2, &params(Resampling::ArcLength, 7, 0.01)).unwrap();
        assert!(at_pause(&arc) <= 1);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let p = DemoParams::default().check().unwrap();
        assert!(matches!(training_pairs(&[], &[], 2, &p), Err(Error::TooFewPoints { .. })));
        assert!(matches!(training_pairs(&[0.0], &[0.0], 2, &p), Err(Error::DimensionMismatch { .. })));
        assert!(matches!(training_pairs(&[0.0], &[], 0, &p), Err(Error::OutOfRange { .. })));
        let t = [0.0, 0.1, 0.2, 0.3];
        let mut x = [0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
        x[5] = f64::NAN;
        assert!(matches!(
            training_pairs(&t, &x, 2, &p),
            Err(Error::NonFiniteSample { index: 2, what: "position", .. })
        ));
        let x = [0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
        assert!(matches!(
            training_pairs(&[0.0, f64::INFINITY, 0.2, 0.3], &x, 2, &p),
            Err(Error::NonFiniteSample { index: 1, what: "time", .. })
        ));
        assert_eq!(
            training_pairs(&[0.0, 0.2, 0.1, 0.3], &x, 2, &p),
            Err(Error::TimeDecreasing { index: 2, previous: 0.2, time: 0.1 })
        );
        assert_eq!(training_pairs(&[0.5], &[1.0, 1.0], 2, &p), Ok(vec![]));
        assert!(matches!(
            training_pairs(&[0.0, 1e300], &[0.0, 0.0, 1.0, 0.0], 2, &p),
            Err(Error::OutOfRange { what: "stroke extent in grid steps", .. })
        ));
        let arc = DemoParams { resampling: Resampling::ArcLength, ..DemoParams::default() }.check().unwrap();
        assert!(matches!(
            training_pairs(&[0.0, 1.0], &[0.0, 0.0, 1e300, 1e300], 2, &arc),
            Err(Error::OutOfRange { .. })
        ));

        // A rejected streaming sample leaves the builder unchanged.
        let mut b = StrokeBuilder::new(2, &p).unwrap();
        let mut out = Vec::new();
        b.push(0.0, &[0.0, 0.0], &mut out).unwrap();
        b.push(0.1, &[1.0, 0.0], &mut out).unwrap();
        let snapshot = format!("{b:?}");
        assert!(b.push(0.05, &[2.0, 0.0], &mut out).is_err());
        assert!(b.push(0.2, &[f64::NAN, 0.0], &mut out).is_err());
        assert!(b.push(0.2, &[1.0], &mut out).is_err());
        assert!(b.push(1e300, &[1.0, 0.0], &mut out).is_err());
        assert_eq!(format!("{b:?}"), snapshot);
        assert_eq!(b.samples(), 2);
    }

    fn stroke(dim: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
        // Steps: time increments (some zero), position steps (some zero -> repeats).
        prop::collection::vec(
            (0u8..4, 0.0f64..0.05, prop::collection::vec(-0.1f64..0.1, dim), any::<bool>()),
            1..80,
        )
        .prop_map(move |steps| {
            let (mut t, mut x) = (0.0, vec![0.0; dim]);
            let (mut ts, mut xs) = (Vec::new(), Vec::new());
            for (kind, dt, dx, still) in steps {
                if kind > 0 {
                    t += dt;
                }
                if !still {
                    x.iter_mut().zip(&dx).for_each(|(a, d)| *a += d);
                }
                ts.push(t);
                xs.extend_from_slice(&x);
            }
            (ts, xs)
        })
    }

    proptest! {
        #[test]
        fn streaming_equals_batch(
            (dim, (ts, xs)) in (2usize..=3).prop_flat_map(|d| (Just(d), stroke(d))),
            window in prop::sample::select(vec![3usize, 5, 7, 11]),
            arc in any::<bool>(),
        ) {
            let mode = if arc { Resampling::ArcLength } else { Resampling::Time };
            let p = params(mode, window, 0.05);
            let batch = training_pairs(&ts, &xs, dim, &p).unwrap();
            let mut b = StrokeBuilder::new(dim, &p).unwrap();
            let mut streamed = Vec::new();
            let mut lag_ok = true;
            for (t, x) in ts.iter().zip(xs.chunks(dim)) {
                b.push(*t, x, &mut streamed).unwrap();
                lag_ok &= streamed.len() <= batch.len();
            }
            b.finish(&mut streamed);
            prop_assert!(lag_ok);
            prop_assert_eq!(streamed, batch);
        }
    }
}
