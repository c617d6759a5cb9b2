//! Drift of the rank-one weight updates on the app's drawing benchmark: the `?bench=draw` fill strokes
//! (about 1070 points of random crossing strokes, l = 0.15, sigma_n = 0.05), then the measured pen stroke
//! (176 more adds), compared with the canonical back solve of the same factor and with an independent
//! dense solve. The figures are quoted in the `gp` module docs and BENCHMARKS.md; run with
//! `cargo test --release --test gp_drift -- --nocapture` to see them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use gpmds::demonstration::DemoParams;
use gpmds::draw_script::{DRAW_FRAMES, FillStrokes, TARGET_SELECTED, pen_sample};
use gpmds::gp::GaussianProcess;
use gpmds::session::Session;
use gpmds::start::{BaseSettings, app_model_settings};
use nalgebra::DMatrix;

/// `(max |W - W_ref|, max |W_ref|)`.
fn weight_gap(w: &[f64], reference: &[f64]) -> (f64, f64) {
    let diff = w.iter().zip(reference).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (diff, reference.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

fn canonical(gp: &GaussianProcess) -> GaussianProcess {
    let mut exact = gp.clone();
    exact.refresh_weights();
    exact
}

/// Posterior means `k(x, X)^T W[:, ..P]` of every output at `x`. O(M P).
fn means(gp: &GaussianProcess, x: &[f64; 2]) -> Vec<f64> {
    let (p, kern) = (gp.output_dim(), gp.kernel());
    let mut out = vec![0.0; p];
    for (i, w) in gp.weights().chunks_exact(p + 1).enumerate() {
        let k = kern.eval(x, gp.input(i));
        for (o, wc) in out.iter_mut().zip(w) {
            *o += k * wc;
        }
    }
    out
}

/// Relative weight drift `max |W - W_canonical| / max |W_canonical|` of `gp`. O(M^2 P).
fn weight_drift(gp: &GaussianProcess) -> f64 {
    let (diff, scale) = weight_gap(gp.weights(), canonical(gp).weights());
    diff / scale
}

/// `(relative weight drift, max |mean difference|, max |mean|)` of `gp` against its canonical weights;
/// means over a 41 x 41 grid of the bench's view.
fn drift(gp: &GaussianProcess) -> (f64, f64, f64) {
    let exact = canonical(gp);
    let (diff, scale) = weight_gap(gp.weights(), exact.weights());
    let (mut mean_diff, mut mean_max) = (0.0f64, 0.0f64);
    for j in 0..41 {
        for i in 0..41 {
            let x = [-2.1 + 4.2 * f64::from(i) / 40.0, -1.7 + 3.4 * f64::from(j) / 40.0];
            for (p, q) in means(gp, &x).iter().zip(&means(&exact, &x)) {
                mean_diff = mean_diff.max((p - q).abs());
                mean_max = mean_max.max(q.abs());
            }
        }
    }
    (diff / scale, mean_diff, mean_max)
}

/// Relative gap between the canonical weights and an independent dense Cholesky solve (nalgebra): the
/// rounding level of the "exact" weights themselves.
fn canonical_vs_dense(gp: &GaussianProcess) -> f64 {
    let m = gp.len();
    let (k, noise) = (gp.kernel(), gp.params().noise_std.powi(2));
    let kmat =
        DMatrix::from_fn(m, m, |i, j| k.eval(gp.input(i), gp.input(j)) + if i == j { noise } else { 0.0 });
    let cols = gp.output_dim() + 1;
    let rhs = DMatrix::from_fn(m, cols, |i, c| if c < gp.output_dim() { gp.target(i)[c] } else { 1.0 });
    let w = kmat.cholesky().unwrap().solve(&rhs);
    let dense: Vec<f64> =
        (0..m).flat_map(|i| (0..cols).map(move |c| (i, c))).map(|(i, c)| w[(i, c)]).collect();
    let (diff, scale) = weight_gap(canonical(gp).weights(), &dense);
    diff / scale
}

#[test]
fn rank_one_weights_stay_at_rounding_level_on_the_drawing_benchmark() {
    let base = BaseSettings::default().build().unwrap();
    let mut session = Session::new(base, app_model_settings(), DemoParams::default()).unwrap();
    let mut fill = FillStrokes::default();
    while let Some(strokes) = fill.next_batch(session.model().len()) {
        for pairs in strokes {
            session.add_pairs(pairs).unwrap();
        }
    }
    let filled = session.model().len();
    assert!(filled >= TARGET_SELECTED);
    // At rest after the fill: every stroke ended with a canonical solve.
    assert!(session.model().gp().weights_are_canonical());

    session.begin_stroke().unwrap();
    let mut worst_in_stroke = 0.0f64;
    for frame in 1..=DRAW_FRAMES {
        let (t, x) = pen_sample(frame);
        session.push_sample(t, &x).unwrap();
        if frame % 4 == 0 {
            worst_in_stroke = worst_in_stroke.max(weight_drift(session.model().gp()));
        }
    }
    let stroke = drift(session.model().gp());
    let drawn = session.model().len();

    // Worst case: every point added from empty, never re-solved.
    let gp = session.model().gp();
    let mut all = GaussianProcess::new(2, gp.output_dim(), gp.params()).unwrap();
    let mut at_fill = None;
    for i in 0..gp.len() {
        all.add_sample(gp.input(i), gp.target(i)).unwrap();
        if i + 1 == filled {
            at_fill = Some(drift(&all));
        }
    }
    let at_fill = at_fill.unwrap();
    let never = drift(&all);
    let dense = canonical_vs_dense(gp);

    eprintln!("M = {filled} after the fill, {drawn} after the measured stroke ({} adds)", drawn - filled);
    eprintln!(
        "stroke of {} adds from canonical: weights {:.2e} (worst of every 4th frame {worst_in_stroke:.2e}), \
         means {:.2e} of max |mean| {:.2}",
        drawn - filled,
        stroke.0,
        stroke.1,
        stroke.2
    );
    eprintln!("{filled} adds, never re-solved: weights {:.2e}, means {:.2e}", at_fill.0, at_fill.1);
    eprintln!("{drawn} adds, never re-solved: weights {:.2e}, means {:.2e}", never.0, never.1);
    eprintln!("canonical vs independent dense solve: weights {dense:.2e}");
    for (what, d) in [("stroke", stroke), ("fill", at_fill), ("all", never)] {
        assert!(d.0 < 1e-9 && d.1 < 1e-9 * (1.0 + d.2), "{what}: {d:?}");
    }
}
