use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

use super::*;
use crate::gp::likelihood::lml_with_gradient;

fn params() -> GpParams {
    GpParams { length_scale: 0.3, signal_std: 1.2, noise_std: 0.05 }
}

/// Dense `K = k(X, X) + sigma_n^2 I` (nalgebra), the naive reference.
fn dense_k(gp: &GaussianProcess) -> DMatrix<f64> {
    let m = gp.len();
    let k = gp.kernel();
    DMatrix::from_fn(m, m, |i, j| {
        k.eval(gp.input(i), gp.input(j)) + if i == j { gp.params().noise_var() } else { 0.0 }
    })
}

/// Naive O(M^3) posterior at x.
fn naive_predict(gp: &GaussianProcess, x: &[f64]) -> (Vec<f64>, f64) {
    let m = gp.len();
    let kmat = dense_k(gp);
    let kern = gp.kernel();
    let kx = DVector::from_fn(m, |i, _| kern.eval(x, gp.input(i)));
    let inv = kmat.try_inverse().unwrap();
    let mean = (0..gp.output_dim())
        .map(|c| {
            let y = DVector::from_fn(m, |i, _| gp.target(i)[c]);
            (kx.transpose() * &inv * y)[(0, 0)]
        })
        .collect();
    let var = kern.signal_var - (kx.transpose() * &inv * &kx)[(0, 0)];
    (mean, var)
}

fn assert_matches_batch(gp: &GaussianProcess) {
    let m = gp.len();
    if m == 0 {
        return;
    }
    let kmat = dense_k(gp);
    let fresh = kmat.clone().cholesky().unwrap();
    let l = fresh.l();
    let inc = gp.factor().to_dense();
    for i in 0..m {
        for j in 0..=i {
            assert!(
                (inc[i * m + j] - l[(i, j)]).abs() < 1e-9,
                "L[{i}][{j}] {} vs {}",
                inc[i * m + j],
                l[(i, j)]
            );
        }
    }
    let cols = gp.output_dim() + 1;
    let rhs = DMatrix::from_fn(m, cols, |i, c| if c < gp.output_dim() { gp.target(i)[c] } else { 1.0 });
    let w = fresh.solve(&rhs);
    for i in 0..m {
        for c in 0..cols {
            let got = gp.weights()[i * cols + c];
            assert!(
                (got - w[(i, c)]).abs() < 1e-9 * (1.0 + w[(i, c)].abs()),
                "W[{i}][{c}] {got} vs {}",
                w[(i, c)]
            );
        }
    }
}

#[derive(Debug, Clone)]
enum Op {
    Add([f64; 2], [f64; 2]),
    Remove(usize),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => ((-1.0f64..1.0, -1.0f64..1.0), (-2.0f64..2.0, -1.0f64..1.0)).prop_map(|((a, b), (c, d))| Op::Add([a, b], [c, d])),
        1 => (0usize..1000).prop_map(Op::Remove),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn incremental_equals_batch_after_random_adds_and_removes(ops in prop::collection::vec(op(), 1..40)) {
        let mut gp = GaussianProcess::new(2, 2, params()).unwrap();
        for op in ops {
            match op {
                Op::Add(x, y) => gp.add_sample(&x, &y).unwrap(),
                Op::Remove(i) if !gp.is_empty() => gp.remove_sample(i % gp.len()).unwrap(),
                Op::Remove(_) => {}
            }
            assert_matches_batch(&gp);
        }
    }

    #[test]
    fn prediction_equals_the_naive_dense_solve(
        pts in prop::collection::vec(((-1.0f64..1.0, -1.0f64..1.0), -1.0f64..1.0), 1..30),
        q in (-1.5f64..1.5, -1.5f64..1.5),
    ) {
        let mut gp = GaussianProcess::new(2, 1, params()).unwrap();
        for ((a, b), y) in pts {
            gp.add_sample(&[a, b], &[y]).unwrap();
        }
        let x = [q.0, q.1];
        let p = gp.predict(&x).unwrap();
        let (mean, var) = naive_predict(&gp, &x);
        prop_assert!((p.mean[0] - mean[0]).abs() < 1e-9);
        prop_assert!((p.variance - var.max(0.0)).abs() < 1e-9);
        // Fast path within its bound.
        let mut fast = [0.0];
        gp.predict_mean_into(&x, &mut fast).unwrap();
        prop_assert!((fast[0] - p.mean[0]).abs() <= gp.cutoff_error_bound() + 1e-12);
    }
}

/// `max |W - W_canonical| / max |W_canonical|`, with `W_canonical` the back solve of the same `(L, Z)`.
fn drift(gp: &GaussianProcess) -> f64 {
    let mut exact = gp.clone();
    exact.refresh_weights();
    let scale = exact.weights().iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let diff = gp.weights().iter().zip(exact.weights()).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    if scale > 0.0 { diff / scale } else { diff }
}

#[derive(Debug, Clone)]
enum Step {
    Add([f64; 2], [f64; 2]),
    Remove(usize),
    Refresh,
}

/// Inputs clustered in a small box relative to `l = 0.3` with `sigma_n / sigma_f` near its floor, so
/// `K` is ill-conditioned (cond up to ~1e6).
fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        8 => ((-0.3f64..0.3, -0.3f64..0.3), (-2.0f64..2.0, -1.0f64..1.0)).prop_map(|((a, b), (c, d))| Step::Add([a, b], [c, d])),
        1 => (0usize..1000).prop_map(Step::Remove),
        1 => Just(Step::Refresh),
    ]
}

fn ill_conditioned() -> GpParams {
    GpParams { length_scale: 0.3, signal_std: 1.0, noise_std: 1e-3 }
}

fn apply(gp: &mut GaussianProcess, s: &Step) {
    match s {
        Step::Add(x, y) => gp.add_sample(x, y).unwrap(),
        Step::Remove(i) if !gp.is_empty() => gp.remove_sample(i % gp.len()).unwrap(),
        Step::Remove(_) => {}
        Step::Refresh => {
            gp.refresh_weights();
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn rank_one_weights_stay_within_1e_9_of_the_canonical_back_solve(
        steps in prop::collection::vec(step(), 1..80),
    ) {
        let mut gp = GaussianProcess::new(2, 2, ill_conditioned()).unwrap();
        for s in &steps {
            apply(&mut gp, s);
            let canonical_expected = !matches!(s, Step::Add(..));
            prop_assert!(!canonical_expected || gp.weights_are_canonical());
            prop_assert!(drift(&gp) < 1e-9, "drift {} after {s:?} at M = {}", drift(&gp), gp.len());
        }
    }

    #[test]
    fn truncation_restores_any_earlier_state_bit_for_bit(
        prefix in prop::collection::vec(step(), 0..30),
        first in ((-0.3f64..0.3, -0.3f64..0.3), -1.0f64..1.0),
        suffix in prop::collection::vec(step(), 0..30),
    ) {
        let mut gp = GaussianProcess::new(2, 2, ill_conditioned()).unwrap();
        for s in &prefix {
            apply(&mut gp, s);
        }
        let snapshot = gp.clone();
        let len = gp.len();
        // Adds, refreshes and removals above the snapshot, never back down to `len` samples.
        let ((a, b), y) = first;
        gp.add_sample(&[a, b], &[y, -y]).unwrap();
        for s in &suffix {
            match s {
                Step::Remove(i) if gp.len() > len + 1 => {
                    gp.remove_sample(len + i % (gp.len() - len)).unwrap();
                }
                Step::Remove(_) => {}
                other => apply(&mut gp, other),
            }
        }
        gp.truncate(len);
        prop_assert_eq!(gp.weights(), snapshot.weights());
        prop_assert_eq!(gp.factor(), snapshot.factor());
        prop_assert_eq!(gp.weights_are_canonical(), snapshot.weights_are_canonical());
        prop_assert_eq!(gp.predict(&[0.1, -0.2]).unwrap(), snapshot.predict(&[0.1, -0.2]).unwrap());
    }
}

#[test]
fn truncation_restores_the_earlier_state_bit_for_bit() {
    let mut gp = GaussianProcess::new(2, 2, params()).unwrap();
    for i in 0..20 {
        let t = i as f64 * 0.1;
        gp.add_sample(&[t.cos(), t.sin()], &[t, -t]).unwrap();
    }
    let snapshot = gp.clone();
    for i in 0..7 {
        gp.add_sample(&[0.1 * i as f64, 0.5], &[1.0, 2.0]).unwrap();
    }
    gp.truncate(20);
    assert_eq!(gp.weights(), snapshot.weights());
    assert_eq!(gp.factor(), snapshot.factor());
    assert_eq!(gp.predict(&[0.2, 0.3]).unwrap(), snapshot.predict(&[0.2, 0.3]).unwrap());
}

#[test]
fn exact_duplicates_with_tiny_noise_stay_finite() {
    let p = GpParams { length_scale: 0.2, signal_std: 1.0, noise_std: MIN_NOISE_RATIO };
    let mut gp = GaussianProcess::new(2, 1, p).unwrap();
    for i in 0..200 {
        gp.add_sample(&[0.3, 0.3], &[1.0 + 1e-3 * (i % 3) as f64]).unwrap();
        gp.add_sample(&[0.3 + 1e-9, 0.3], &[1.0]).unwrap();
    }
    let pred = gp.predict(&[0.3, 0.3]).unwrap();
    assert!(pred.mean[0].is_finite() && (pred.mean[0] - 1.001).abs() < 0.01, "{pred:?}");
    assert!(pred.variance.is_finite() && pred.variance >= 0.0);
    assert!(gp.log_marginal_likelihood().is_finite());
}

#[test]
fn bad_inputs_are_typed_errors_that_change_nothing() {
    let mut gp = GaussianProcess::new(2, 1, params()).unwrap();
    gp.add_sample(&[0.0, 0.0], &[1.0]).unwrap();
    let before = gp.clone();
    assert!(matches!(gp.add_sample(&[f64::NAN, 0.0], &[1.0]), Err(Error::NonFinite { .. })));
    assert!(matches!(gp.add_sample(&[0.0], &[1.0]), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(gp.add_sample(&[0.0, 1.0], &[f64::INFINITY]), Err(Error::NonFinite { .. })));
    assert!(matches!(gp.remove_sample(5), Err(Error::IndexOutOfBounds { index: 5, len: 1 })));
    assert!(gp.predict(&[0.0, f64::NAN]).is_err());
    for bad in [
        GpParams { length_scale: 0.0, ..params() },
        GpParams { length_scale: f64::NAN, ..params() },
        GpParams { noise_std: 1e-9, ..params() },
        GpParams { signal_std: -1.0, ..params() },
    ] {
        assert!(matches!(gp.set_params(bad), Err(Error::OutOfRange { .. })), "{bad:?}");
    }
    assert!(gp.set_cutoff(0.0).is_err() && gp.set_cutoff(1.0).is_err());
    assert_eq!(gp.weights(), before.weights());
    assert_eq!(gp.params(), before.params());
    assert!(GaussianProcess::new(0, 1, params()).is_err());
}

#[test]
fn set_params_refactors_without_stale_state() {
    let mut gp = GaussianProcess::new(2, 1, params()).unwrap();
    for i in 0..15 {
        gp.add_sample(&[0.1 * i as f64, (0.3 * i as f64).sin()], &[(i as f64).cos()]).unwrap();
    }
    let new = GpParams { length_scale: 0.7, signal_std: 0.5, noise_std: 0.1 };
    gp.set_params(new).unwrap();
    assert_matches_batch(&gp);
    let mut fresh = GaussianProcess::new(2, 1, new).unwrap();
    for i in 0..gp.len() {
        fresh.add_sample(gp.input(i), gp.target(i)).unwrap();
    }
    assert!(!fresh.weights_are_canonical() && gp.weights_are_canonical());
    fresh.refresh_weights();
    assert_refactor_eq(gp.weights(), fresh.weights());
    let (a, b) = (gp.predict(&[0.4, 0.1]).unwrap(), fresh.predict(&[0.4, 0.1]).unwrap());
    assert_refactor_eq(&[a.mean, vec![a.variance]].concat(), &[b.mean, vec![b.variance]].concat());
}

#[test]
fn a_rank_one_grid_update_matches_a_fresh_grid() {
    let mut gp =
        GaussianProcess::new(2, 2, GpParams { length_scale: 0.3, signal_std: 1.0, noise_std: 0.1 }).unwrap();
    for k in 0..40 {
        let t = f64::from(k) * 0.15;
        gp.add_sample(&[t.cos() * 0.6, t.sin() * 0.5], &[t.sin(), 0.3 * t.cos()]).unwrap();
    }
    let (origin, step) = ([-1.0, -1.0], [2.0 / 31.0, 2.0 / 31.0]);
    let mut grid = gp.grid_means(origin, step, 32, 32).unwrap();
    let before = gp.weights().to_vec();
    gp.add_sample(&[0.1, -0.2], &[0.7, -0.4]).unwrap();
    // The weight change of an add is rank one: old rows move along -u w^T, the new row is w^T.
    let cols = 3;
    let w_new: Vec<f64> = gp.weights()[40 * cols..].to_vec();
    let coeffs: Vec<f64> = (0..41)
        .map(|i| if i < 40 { (gp.weights()[i * cols] - before[i * cols]) / w_new[0] } else { 1.0 })
        .collect();
    let mut cached = grid.clone();
    grid.add_rank_one(&gp, &coeffs, &w_new).unwrap();
    cached.add_rank_one_cached(&mut GridFactors::default(), &gp, &coeffs, &w_new).unwrap();
    assert_eq!(cached, grid, "the cached factors are the same numbers");
    let fresh = gp.grid_means(origin, step, 32, 32).unwrap();
    let worst = (0..cols)
        .flat_map(|c| grid.columns[c].iter().zip(&fresh.columns[c]).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "rank-one update off by {worst}");
    assert!(grid.add_rank_one(&gp, &coeffs[..3], &w_new).is_err());
}

#[test]
fn grid_means_match_point_predictions() {
    let mut gp =
        GaussianProcess::new(2, 2, GpParams { length_scale: 0.15, signal_std: 1.0, noise_std: 0.02 })
            .unwrap();
    for i in 0..60 {
        let t = i as f64 / 60.0 * 6.0;
        gp.add_sample(&[0.8 * t.cos() * (t / 6.0), 0.8 * t.sin() * (t / 6.0)], &[t.sin(), 0.3 * t.cos()])
            .unwrap();
    }
    let grid = gp.grid_means([-1.0, -1.0], [2.0 / 31.0, 2.0 / 31.0], 32, 32).unwrap();
    let bound = gp.cutoff_error_bound();
    for j in (0..32).step_by(3) {
        for i in (0..32).step_by(3) {
            let x = [-1.0 + i as f64 * 2.0 / 31.0, -1.0 + j as f64 * 2.0 / 31.0];
            let exact = gp.predict(&x).unwrap();
            let mut mean = [0.0; 2];
            let influence = gp.predict_mean_into(&x, &mut mean).unwrap();
            for c in 0..2 {
                assert!((grid.at(c, i, j) - exact.mean[c]).abs() <= bound + 1e-12);
            }
            assert!((grid.at(2, i, j) - influence).abs() <= 2.0 * bound + 1e-12);
        }
    }
    assert!(gp.grid_means([0.0, 0.0], [0.0, 1.0], 4, 4).is_err());
    let gp3 = GaussianProcess::new(3, 1, params()).unwrap();
    assert!(gp3.grid_means([0.0, 0.0], [1.0, 1.0], 4, 4).is_err());
}

#[test]
fn likelihood_from_the_factor_matches_batch_and_gradient_matches_finite_differences() {
    let mut gp = GaussianProcess::new(2, 2, params()).unwrap();
    for i in 0..25 {
        let t = i as f64 * 0.37;
        gp.add_sample(&[t.sin(), (1.3 * t).cos()], &[(2.0 * t).sin(), 0.5 * t.cos()]).unwrap();
    }
    let (batch, grad) = lml_with_gradient(gp.inputs(), &gp.targets, 2, 2, &gp.params()).unwrap();
    assert!((gp.log_marginal_likelihood() - batch).abs() < 1e-8 * batch.abs());
    let h = 1e-5;
    let base = gp.params();
    for k in 0..3 {
        let shifted = |s: f64| {
            let mut t = [base.length_scale.ln(), base.signal_std.ln(), base.noise_std.ln()];
            t[k] += s;
            let p = GpParams { length_scale: t[0].exp(), signal_std: t[1].exp(), noise_std: t[2].exp() };
            lml_with_gradient(gp.inputs(), &gp.targets, 2, 2, &p).unwrap().0
        };
        let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
        assert!((fd - grad[k]).abs() < 1e-5 * (1.0 + fd.abs()), "d/dtheta_{k}: {fd} vs {}", grad[k]);
    }
}

#[test]
fn hyperparameter_fit_increases_the_likelihood_within_bounds() {
    // Data from a smooth function with noise 0.05 and length scale ~0.4.
    let start = GpParams { length_scale: 0.05, signal_std: 3.0, noise_std: 0.5 };
    let mut gp = GaussianProcess::new(2, 1, start).unwrap();
    for i in 0..80 {
        let x = [((i * 37) % 80) as f64 / 40.0 - 1.0, ((i * 11) % 80) as f64 / 40.0 - 1.0];
        let noise = 0.05 * (((i * 7919) % 200) as f64 / 100.0 - 1.0);
        gp.add_sample(&x, &[(2.0 * x[0]).sin() * (1.5 * x[1]).cos() + noise]).unwrap();
    }
    let before = gp.log_marginal_likelihood();
    let settings = FitParams::default();
    let report = gp.fit_hyperparameters(settings).unwrap();
    assert!(report.log_likelihood > before + 10.0, "{before} -> {report:?}");
    assert!(
        (gp.log_marginal_likelihood() - report.log_likelihood).abs() < 1e-6 * report.log_likelihood.abs()
    );
    let p = gp.params();
    assert!(p.length_scale > 0.15 && p.length_scale < 2.0, "{p:?}");
    assert!(p.noise_std < 0.2, "{p:?}");
    assert!(FitParams { noise_std: (1e-8, 1.0), ..settings }.check().is_err());
    let empty = GaussianProcess::new(2, 1, start).unwrap();
    assert!(HyperparameterFit::new(&empty, settings).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// `Refactor` in arbitrary steps and a fresh GP fed the same samples by `add_sample` then
    /// `refresh_weights` agree bit for bit, and `set_params` with them as it documents (bit for bit when
    /// it is the row-by-row refactor, else to rounding).
    #[test]
    fn a_refactor_in_any_steps_equals_a_fresh_gp_bit_for_bit(
        pts in prop::collection::vec(((-0.6f64..0.6, -0.6f64..0.6), (-2.0f64..2.0, -1.0f64..1.0)), 1..60),
        budgets in prop::collection::vec(0.0f64..2000.0, 1..20),
        new_l in 0.05f64..1.0,
    ) {
        let mut gp = GaussianProcess::new(2, 2, params()).unwrap();
        for ((a, b), (c, d)) in &pts {
            gp.add_sample(&[*a, *b], &[*c, *d]).unwrap();
        }
        let new = GpParams { length_scale: new_l, ..params() };
        let mut job = Refactor::new(&gp, new).unwrap();
        prop_assert_eq!((job.total(), job.done()), (gp.len(), 0));
        for &w in &budgets {
            let before = job.done();
            let complete = job.step(w).unwrap();
            prop_assert!(job.done() > before || complete, "every step makes progress");
            prop_assert_eq!(complete, job.is_complete());
        }
        let stepped = job.finish().unwrap();
        let mut direct = gp.clone();
        direct.set_params(new).unwrap();
        let mut fed = GaussianProcess::new(2, 2, new).unwrap();
        for ((a, b), (c, d)) in &pts {
            fed.add_sample(&[*a, *b], &[*c, *d]).unwrap();
        }
        fed.refresh_weights();
        prop_assert_eq!(stepped.inputs(), fed.inputs());
        prop_assert_eq!(stepped.factor(), fed.factor());
        prop_assert_eq!(stepped.weights(), fed.weights());
        prop_assert_eq!(stepped.params(), fed.params());
        prop_assert_eq!(stepped.inputs(), direct.inputs());
        prop_assert_eq!(stepped.params(), direct.params());
        assert_refactor_eq(&direct.factor().to_dense(), &stepped.factor().to_dense());
        assert_refactor_eq(direct.weights(), stepped.weights());
    }
}

#[test]
fn a_refactor_copies_its_samples_and_rejects_bad_params() {
    let mut gp = GaussianProcess::new(2, 1, params()).unwrap();
    gp.add_sample(&[0.0, 0.0], &[1.0]).unwrap();
    gp.add_sample(&[0.2, 0.0], &[-1.0]).unwrap();
    let bad = GpParams { length_scale: f64::NAN, ..params() };
    assert!(Refactor::new(&gp, bad).is_err());
    let new = GpParams { length_scale: 0.1, ..params() };
    let job = Refactor::new(&gp, new).unwrap();
    let expected_work = job.remaining_work();
    assert!(expected_work > 0.0);
    gp.add_sample(&[0.5, 0.5], &[2.0]).unwrap();
    let done = job.finish().unwrap();
    assert_eq!(done.len(), 2, "samples added after the start are not the job's");
    assert_eq!(done.params(), new);
}

/// The dense refactor against the row-by-row one and against batch refits (feature `dense-refactor`).
#[cfg(all(feature = "dense-refactor", not(target_arch = "wasm32")))]
mod dense_refactor {
    use super::*;

    /// `max |a - b| / max |b|` (0 for empty slices).
    fn rel(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(f64::MIN_POSITIVE, |s, v| s.max(v.abs()));
        a.iter().zip(b).fold(0.0f64, |d, (x, y)| d.max((x - y).abs())) / scale
    }

    /// The largest relative gap between two GPs over the same samples: factor, `Z`, weights, and the
    /// predictions at `probes` (means and variances, against `sigma_f^2`).
    fn gap(a: &GaussianProcess, b: &GaussianProcess, probes: &[[f64; 2]]) -> f64 {
        assert_eq!((a.inputs(), a.params(), a.len()), (b.inputs(), b.params(), b.len()));
        let mut worst = rel(&a.factor().to_dense(), &b.factor().to_dense())
            .max(rel(&a.z, &b.z))
            .max(rel(a.weights(), b.weights()));
        for x in probes {
            let (p, q) = (a.predict(x).unwrap(), b.predict(x).unwrap());
            worst = worst.max(rel(&p.mean, &q.mean));
            worst = worst.max((p.variance - q.variance).abs() / b.kernel().signal_var);
        }
        worst
    }

    /// A GP fed `pts` by adds (rank-one weights).
    fn added(params: GpParams, pts: &[([f64; 2], [f64; 2])]) -> GaussianProcess {
        let mut gp = GaussianProcess::new(2, 2, params).unwrap();
        for (x, y) in pts {
            gp.add_sample(x, y).unwrap();
        }
        gp
    }

    /// The batch refit: fed by adds, then solved canonically.
    fn fed(params: GpParams, pts: &[([f64; 2], [f64; 2])]) -> GaussianProcess {
        let mut gp = added(params, pts);
        gp.refresh_weights();
        gp
    }

    fn point() -> impl Strategy<Value = ([f64; 2], [f64; 2])> {
        ((-1.0f64..1.0, -1.0f64..1.0), (-2.0f64..2.0, -1.0f64..1.0))
            .prop_map(|((a, b), (c, d))| ([a, b], [c, d]))
    }

    #[test]
    fn the_dense_refactor_of_zero_and_one_samples_matches_the_row_by_row_one() {
        let new = GpParams { length_scale: 0.2, signal_std: 0.7, noise_std: 0.02 };
        let mut empty = GaussianProcess::new(2, 2, params()).unwrap();
        empty.set_cutoff(1e-4).unwrap();
        empty.set_params(new).unwrap();
        assert!(empty.is_empty() && empty.weights().is_empty() && empty.weights_are_canonical());
        assert_eq!((empty.params(), empty.cutoff()), (new, 1e-4));
        let prior = empty.predict(&[0.3, 0.3]).unwrap();
        assert_eq!((prior.mean, prior.variance), (vec![0.0, 0.0], 0.7 * 0.7));
        let mut one = fed(params(), &[([0.1, -0.2], [0.5, -1.0])]);
        one.set_params(new).unwrap();
        let rows = fed(new, &[([0.1, -0.2], [0.5, -1.0])]);
        assert!(gap(&one, &rows, &[[0.1, -0.2], [0.5, 0.5]]) < 1e-15);
        assert!(one.weights_are_canonical());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// `set_params` (dense) against the row-by-row `Refactor` on random samples and parameters
        /// (noise ratio down to 0.01, so `cond(K) <= 1 + M 10^4`), then against batch refits after
        /// more adds, a canonical solve and a truncation.
        #[test]
        fn the_dense_refactor_agrees_with_the_row_by_row_one_and_with_batch_refits(
            pts in prop::collection::vec(point(), 0..90),
            more in prop::collection::vec(point(), 0..12),
            l in 0.05f64..1.0,
            sf in 0.3f64..3.0,
            ratio in 0.01f64..0.5,
            keep in 0usize..200,
            probes in prop::collection::vec((-1.2f64..1.2, -1.2f64..1.2).prop_map(|(a, b)| [a, b]), 3),
        ) {
            let new = GpParams { length_scale: l, signal_std: sf, noise_std: ratio * sf };
            let gp = fed(params(), &pts);
            let rows = Refactor::new(&gp, new).unwrap().finish().unwrap();
            let mut dense = gp.clone();
            dense.set_params(new).unwrap();
            prop_assert_ne!(dense.revision(), gp.revision());
            prop_assert!(dense.weights_are_canonical() && rows.weights_are_canonical());
            let g = gap(&dense, &rows, &probes);
            prop_assert!(g < 1e-9, "dense vs row by row: {g:e}");
            // Adds on top of the dense refactor, then a canonical solve: a batch refit of all samples.
            let all: Vec<_> = pts.iter().chain(&more).copied().collect();
            for (x, y) in &more {
                dense.add_sample(x, y).unwrap();
            }
            let batch = fed(new, &all);
            let mut solved = dense.clone();
            solved.refresh_weights();
            let g = gap(&solved, &batch, &probes);
            prop_assert!(g < 1e-9, "after {} adds and a canonical solve: {g:e}", more.len());
            // Truncation (undo) of the rank-one updated state: the leading samples fed by adds (whose
            // weights are rank-one updated too, within the drift bound of the module docs).
            let len = keep % (all.len() + 1);
            dense.truncate(len);
            let g = gap(&dense, &added(new, &all[..len]), &probes);
            prop_assert!(g < 1e-9, "truncated to {len}: {g:e}");
        }
    }
}

#[test]
fn leave_one_out_means_are_the_means_of_the_process_without_the_sample() {
    let mut gp = GaussianProcess::new(2, 2, params()).unwrap();
    for k in 0..40 {
        let t = f64::from(k) * 0.17;
        gp.add_sample(&[t.cos() * (1.0 + 0.1 * t), t.sin()], &[t.sin(), 0.3 * t.cos()]).unwrap();
    }
    gp.refresh_weights();
    let loo = gp.loo_means();
    assert_eq!(loo.len(), 40 * 2);
    for i in [0, 7, 23, 39] {
        let mut without = gp.clone();
        without.remove_sample(i).unwrap();
        let expected = without.predict(gp.input(i)).unwrap().mean;
        for c in 0..2 {
            let got = loo[i * 2 + c];
            assert!((got - expected[c]).abs() < 1e-6, "sample {i}, output {c}: {got} vs {}", expected[c]);
        }
        assert!((loo[i * 2] - gp.target(i)[0]).abs() > 1e-9, "not the sample's own target");
    }
    assert!(GaussianProcess::new(2, 2, params()).unwrap().loo_means().is_empty());
}
