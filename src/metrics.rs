//! Trajectory metrics used to score learned motion models against demonstrations in the
//! learning-from-demonstration literature (Khansari-Zadeh & Billard 2011, 2014; Kronander & Billard 2016).
//!
//! - [`vrmse`]: velocity RMSE of the model at the demonstrated positions;
//! - [`edot`]: mean directional error `1 - cos` between model and demonstrated velocity;
//! - [`dtw_distance`]: dynamic-time-warping distance between a reproduction and a demonstration;
//! - [`swept_error_area`]: area swept between a planar reproduction and a demonstration.
//!
//! The first two read the model as a velocity field; the last two compare point sequences (e.g. a
//! reproduction integrated from the demonstration's start).

use glam::DVec2;
use nalgebra::SVector;

use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::recorded::Demonstration;

/// Velocities with a norm at or below this count as zero in [`edot`].
pub const ZERO_SPEED: f64 = 1e-12;

/// `|a - b|` for points of any dimension `D` (nalgebra's `SVector`, by value: glam has no `D`-vector).
fn dist<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    SVector::from(*a).metric_distance(&SVector::from(*b))
}

/// Checks the model's dimension and wraps it as a closure `x -> f(x)`.
fn field<const D: usize>(model: &dyn Dynamics) -> Result<impl FnMut(&[f64; D]) -> [f64; D] + '_> {
    if model.dim() != D {
        return Err(Error::DimensionMismatch { what: "model dimension", expected: D, got: model.dim() });
    }
    Ok(move |x: &[f64; D]| {
        let mut out = [0.0; D];
        model.velocity_into(x, &mut out);
        out
    })
}

/// Checks that there is at least one demonstration and that none is empty.
fn check_demos<const D: usize>(demos: &[Demonstration<D>]) -> Result<()> {
    if demos.is_empty() {
        return Err(Error::TooFewPoints { what: "demonstrations", needed: 1, got: 0 });
    }
    for d in demos {
        if d.pos.is_empty() {
            return Err(Error::TooFewPoints { what: "demonstration samples", needed: 1, got: 0 });
        }
        if d.vel.len() != d.pos.len() {
            return Err(Error::DimensionMismatch {
                what: "demonstration velocities",
                expected: d.pos.len(),
                got: d.vel.len(),
            });
        }
    }
    Ok(())
}

/// Velocity root-mean-square error of a model `f` on demonstrations `k = 1..K` with samples
/// `(x_{k,i}, xdot_{k,i})`, `i = 1..N_k`:
///
/// `vrmse = (1/K) Σ_k sqrt( (1/N_k) Σ_i |f(x_{k,i}) - xdot_{k,i}|² )`
///
/// — the RMS error per demonstration, then the mean over demonstrations (each demonstration weighs the
/// same whatever its length). Units of velocity. Errors if `model.dim() != D`
/// ([`Error::DimensionMismatch`]) or there is no sample. Cost O(Σ N_k) model evaluations.
///
/// ```
/// use gpmds::{dynamics::LinearDynamics, metrics::vrmse, recorded::Demonstration};
/// let sys = LinearDynamics::new(vec![-1.0, 0.0, 0.0, -1.0], vec![0.0, 0.0]).unwrap();
/// let demo = Demonstration { t: vec![0.0], pos: vec![[1.0, 0.0]], vel: vec![[-1.0, 1.0]], acc: None };
/// assert!((vrmse(&[demo], &sys).unwrap() - 1.0).abs() < 1e-12);
/// ```
pub fn vrmse<const D: usize>(demos: &[Demonstration<D>], model: &dyn Dynamics) -> Result<f64> {
    vrmse_with(demos, field(model)?)
}

/// [`vrmse`] with the model velocity given as a closure `x -> f(x)`.
pub fn vrmse_with<const D: usize>(
    demos: &[Demonstration<D>],
    mut model: impl FnMut(&[f64; D]) -> [f64; D],
) -> Result<f64> {
    mean_over_demos(demos, |d| {
        let sq: f64 = d.pos.iter().zip(&d.vel).map(|(x, v)| dist(&model(x), v).powi(2)).sum();
        (sq / d.pos.len() as f64).sqrt()
    })
}

/// `(1/K) sum_k per_demo(demo_k)` after checking the demonstrations.
fn mean_over_demos<const D: usize>(
    demos: &[Demonstration<D>],
    per_demo: impl FnMut(&Demonstration<D>) -> f64,
) -> Result<f64> {
    check_demos(demos)?;
    Ok(demos.iter().map(per_demo).sum::<f64>() / demos.len() as f64)
}

/// Directional error of one pair of velocities, `|1 - cos θ|` with `cos θ = u·v / (|u| |v|)`, in
/// `[0, 2]`: 0 for the same direction, 1 for perpendicular, 2 for opposite.
///
/// Zero vectors (norm <= [`ZERO_SPEED`]) have no direction, so they are handled explicitly: both zero
/// counts as agreement (0; e.g. at the attractor), exactly one zero counts as `cos θ = 0` (1, no
/// directional agreement). Cost O(D).
pub fn direction_error<const D: usize>(u: &[f64; D], v: &[f64; D]) -> f64 {
    let (u, v) = (SVector::from(*u), SVector::from(*v));
    let (nu, nv) = (u.norm(), v.norm());
    match (nu <= ZERO_SPEED, nv <= ZERO_SPEED) {
        (true, true) => 0.0,
        (true, false) | (false, true) => 1.0,
        (false, false) => {
            let cos = u.dot(&v) / (nu * nv);
            (1.0 - cos.clamp(-1.0, 1.0)).abs()
        }
    }
}

/// Mean directional error between model and demonstrated velocities:
///
/// `edot = (1/K) Σ_k (1/N_k) Σ_i |1 - cos θ_{k,i}|`, `θ_{k,i}` the angle between `f(x_{k,i})` and
/// `xdot_{k,i}` (see [`direction_error`] for zero vectors). Averaged per demonstration, then over
/// demonstrations, like [`vrmse`]. Dimensionless, in `[0, 2]`. Cost O(Σ N_k) model evaluations.
pub fn edot<const D: usize>(demos: &[Demonstration<D>], model: &dyn Dynamics) -> Result<f64> {
    edot_with(demos, field(model)?)
}

/// [`edot`] with the model velocity given as a closure `x -> f(x)`.
pub fn edot_with<const D: usize>(
    demos: &[Demonstration<D>],
    mut model: impl FnMut(&[f64; D]) -> [f64; D],
) -> Result<f64> {
    mean_over_demos(demos, |d| {
        let sum: f64 = d.pos.iter().zip(&d.vel).map(|(x, v)| direction_error(&model(x), v)).sum();
        sum / d.pos.len() as f64
    })
}

/// Dynamic-time-warping distance between point sequences `a` (length n) and `b` (length m) with the
/// Euclidean point cost `c(i, j) = |a_i - b_j|`:
///
/// `D(0,0) = 0`, `D(i,0) = D(0,j) = ∞` otherwise,
/// `D(i,j) = c(i,j) + min(D(i-1,j), D(i,j-1), D(i-1,j-1))`, result `D(n,m)`.
///
/// Not normalised: the result is the *sum* of point distances along the optimal monotone alignment
/// (which has between `max(n,m)` and `n+m-1` pairs), in units of length; divide by the number of points
/// yourself if you compare sequences of different lengths. Symmetric in `a` and `b`. Errors if either is
/// empty. Cost O(n m) time, O(min(n, m)) memory (two rows over the shorter sequence).
///
/// ```
/// use gpmds::metrics::dtw_distance;
/// let a = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
/// let b = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
/// assert_eq!(dtw_distance(&a, &b).unwrap(), 0.0); // repeating a point costs nothing
/// ```
pub fn dtw_distance<const D: usize>(a: &[[f64; D]], b: &[[f64; D]]) -> Result<f64> {
    if a.is_empty() || b.is_empty() {
        return Err(Error::TooFewPoints { what: "DTW sequence", needed: 1, got: 0 });
    }
    let (long, short) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    let m = short.len();
    let mut prev = vec![f64::INFINITY; m + 1];
    let mut cur = vec![f64::INFINITY; m + 1];
    prev[0] = 0.0;
    for p in long {
        cur[0] = f64::INFINITY;
        for j in 1..=m {
            let best = prev[j].min(cur[j - 1]).min(prev[j - 1]);
            cur[j] = dist(p, &short[j - 1]) + best;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    Ok(prev[m])
}

/// Resamples a polyline to `n` points evenly spaced *in index* (sample `k` sits at fractional index
/// `k (len-1)/(n-1)`, linearly interpolated). For trajectories sampled at a fixed time step this is
/// resampling in time. `n = 0` gives an empty vector, `n = 1` or a single input point gives copies of
/// the first point. Cost O(n D).
pub fn resample_by_index<const D: usize>(points: &[[f64; D]], n: usize) -> Vec<[f64; D]> {
    let Some(first) = points.first() else { return Vec::new() };
    if n < 2 || points.len() < 2 {
        return vec![*first; n];
    }
    let last = (points.len() - 1) as f64;
    (0..n)
        .map(|k| {
            let s = k as f64 * last / (n - 1) as f64;
            let i = (s.floor() as usize).min(points.len() - 2);
            let w = s - i as f64;
            std::array::from_fn(|d| points[i][d] * (1.0 - w) + points[i + 1][d] * w)
        })
        .collect()
}

/// Area of the triangle `(p, q, r)`: `|(q - p) × (r - p)| / 2` (`DVec2::perp_dot`).
fn triangle_area(p: &[f64; 2], q: &[f64; 2], r: &[f64; 2]) -> f64 {
    let p = DVec2::from(*p);
    0.5 * (DVec2::from(*q) - p).perp_dot(DVec2::from(*r) - p).abs()
}

/// Swept error area (SEA, Khansari-Zadeh & Billard 2014) between a planar reproduction `r` and a
/// demonstration `d`.
///
/// Correspondence is **by index** (time), as in the literature, where the reproduction is integrated
/// with the demonstration's time steps: if the lengths differ, both are first resampled to
/// `N = max(len r, len d)` points with [`resample_by_index`]. Then
///
/// `SEA = Σ_{k=0}^{N-2} A(r_k, r_{k+1}, d_{k+1}) + A(r_k, d_{k+1}, d_k)`,
///
/// the area of each quadrilateral `r_k r_{k+1} d_{k+1} d_k` split along its diagonal `r_k d_{k+1}` into
/// two triangles, taking each triangle's absolute area (so a twisted quadrilateral still counts
/// positively). Units of length². Errors if either input has fewer than 2 points. Cost O(N).
///
/// ```
/// use gpmds::metrics::swept_error_area;
/// let r = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
/// let d = [[0.0, 0.5], [1.0, 0.5], [2.0, 0.5]];
/// assert!((swept_error_area(&r, &d).unwrap() - 1.0).abs() < 1e-12); // a 2 x 0.5 strip
/// ```
pub fn swept_error_area(reproduction: &[[f64; 2]], demo: &[[f64; 2]]) -> Result<f64> {
    for (what, s) in [("SEA reproduction", reproduction), ("SEA demonstration", demo)] {
        if s.len() < 2 {
            return Err(Error::TooFewPoints { what, needed: 2, got: s.len() });
        }
    }
    let n = reproduction.len().max(demo.len());
    let resampled;
    let (r, d): (&[[f64; 2]], &[[f64; 2]]) = if reproduction.len() == demo.len() {
        (reproduction, demo)
    } else {
        resampled = (resample_by_index(reproduction, n), resample_by_index(demo, n));
        (&resampled.0, &resampled.1)
    };
    let area = r
        .windows(2)
        .zip(d.windows(2))
        .map(|(rw, dw)| triangle_area(&rw[0], &rw[1], &dw[1]) + triangle_area(&rw[0], &dw[1], &dw[0]))
        .sum();
    Ok(area)
}
