#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::print_stdout)]
//! SEDS: stability of the learned field, EM monotonicity, typed errors, serde, and accuracy against the
//! best linear system on curved synthetic demonstrations.

use gpmds::Error;
use gpmds::dynamics::{BaseDynamics, Dynamics, Preset, PresetDynamics};
use gpmds::seds::{ComponentCount, Gmm, GmmParams, Seds, SedsParams, SedsTrainer, SplitMix64, TrainingSet};
use proptest::prelude::*;

/// One classic RK4 step of `xdot = f(x)`.
fn rk4(f: &dyn Dynamics, x: &[f64], dt: f64) -> Vec<f64> {
    let add = |a: &[f64], b: &[f64], s: f64| a.iter().zip(b).map(|(p, q)| p + s * q).collect::<Vec<_>>();
    let k1 = f.velocity(x);
    let k2 = f.velocity(&add(x, &k1, dt / 2.0));
    let k3 = f.velocity(&add(x, &k2, dt / 2.0));
    let k4 = f.velocity(&add(x, &k3, dt));
    (0..x.len()).map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect()
}

/// Seven demonstrations of 100 samples each along the curved S-shaped flow, all ending at the origin.
fn curved_demos() -> TrainingSet {
    let flow = PresetDynamics::new(Preset::SCurve, [0.0, 0.0]).unwrap();
    let mut rng = SplitMix64::new(42);
    let mut pairs = Vec::new();
    for d in 0..7 {
        let angle = 2.4 + 0.08 * d as f64 + 0.02 * rng.next_f64();
        let mut x = vec![2.5 * angle.cos(), 2.5 * angle.sin()];
        for _ in 0..100 {
            let v = flow.velocity(&x);
            pairs.push(([x[0], x[1]], [v[0], v[1]]));
            x = rk4(&flow, &x, 0.06);
        }
    }
    TrainingSet::from_pairs(&pairs, [0.0, 0.0]).unwrap()
}

fn rmse(f: &dyn Dynamics, data: &TrainingSet) -> f64 {
    let d = data.dim();
    let se: f64 = data
        .positions()
        .chunks_exact(d)
        .zip(data.velocities().chunks_exact(d))
        .map(|(x, v)| f.velocity(x).iter().zip(v).map(|(a, b)| (a - b) * (a - b)).sum::<f64>())
        .sum();
    (se / data.len() as f64).sqrt()
}

/// Least-squares `xdot = A x` (2-D): `A = (sum v x^T)(sum x x^T)^{-1}`; returns A and its RMSE.
fn linear_fit(data: &TrainingSet) -> ([f64; 4], f64) {
    let (mut vx, mut xx) = ([0.0; 4], [0.0; 4]);
    for (x, v) in data.positions().chunks_exact(2).zip(data.velocities().chunks_exact(2)) {
        for i in 0..2 {
            for j in 0..2 {
                vx[i * 2 + j] += v[i] * x[j];
                xx[i * 2 + j] += x[i] * x[j];
            }
        }
    }
    let det = xx[0] * xx[3] - xx[1] * xx[2];
    let inv = [xx[3] / det, -xx[1] / det, -xx[2] / det, xx[0] / det];
    let a = [
        vx[0] * inv[0] + vx[1] * inv[2],
        vx[0] * inv[1] + vx[1] * inv[3],
        vx[2] * inv[0] + vx[3] * inv[2],
        vx[2] * inv[1] + vx[3] * inv[3],
    ];
    let se: f64 = data
        .positions()
        .chunks_exact(2)
        .zip(data.velocities().chunks_exact(2))
        .map(|(x, v)| {
            let f = [a[0] * x[0] + a[1] * x[1], a[2] * x[0] + a[3] * x[1]];
            (f[0] - v[0]).powi(2) + (f[1] - v[1]).powi(2)
        })
        .sum();
    (a, (se / data.len() as f64).sqrt())
}

fn trained() -> (Seds, TrainingSet) {
    let data = curved_demos();
    let params = SedsParams::default().check().unwrap();
    let (model, progress) = Seds::fit(&data, &params).unwrap();
    assert!(progress.done);
    (model, data)
}

#[test]
fn seds_beats_the_best_linear_system_on_curved_demos() {
    let (model, data) = trained();
    let (a, linear) = linear_fit(&data);
    let trace = a[0] + a[3];
    let det = a[0] * a[3] - a[1] * a[2];
    let stable = trace < 0.0 && det > 0.0;
    let seds = rmse(&model, &data);
    println!("velocity RMSE: SEDS {seds:.4}, least-squares linear {linear:.4} (stable: {stable})");
    // The unconstrained least-squares fit bounds every linear system, stable or not, from below.
    assert!(seds < 0.5 * linear, "SEDS {seds} vs linear {linear}");
}

#[test]
fn learned_field_vanishes_only_at_the_attractor_and_rollouts_converge() {
    let (model, _) = trained();
    assert!(model.max_symmetric_eigenvalue() < 0.0);
    assert_eq!(model.velocity(&[0.0, 0.0]), vec![0.0, 0.0]);
    for i in 0..=80 {
        for j in 0..=80 {
            let x = [-4.0 + 0.1 * i as f64, -4.0 + 0.1 * j as f64];
            if x[0].hypot(x[1]) < 1e-9 {
                continue;
            }
            let v = model.velocity(&x);
            assert!(v[0] != 0.0 || v[1] != 0.0, "f vanishes at {x:?}");
            let radial = v[0] * x[0] + v[1] * x[1];
            assert!(radial < 0.0, "dV/dt = {radial} >= 0 at {x:?}");
        }
    }
    for i in 0..5 {
        for j in 0..5 {
            let mut x = vec![-4.0 + 2.0 * i as f64, -4.0 + 2.0 * j as f64];
            let start = x.clone();
            let mut steps = 0;
            while x[0].hypot(x[1]) > 1e-2 && steps < 200_000 {
                x = rk4(&model, &x, 0.05);
                steps += 1;
            }
            assert!(x[0].hypot(x[1]) <= 1e-2, "rollout from {start:?} ended at {x:?} after {steps} steps");
        }
    }
}

#[test]
fn em_log_likelihood_never_decreases_on_joint_demo_data() {
    let data = curved_demos();
    let joint: Vec<f64> = data
        .positions()
        .chunks_exact(2)
        .zip(data.velocities().chunks_exact(2))
        .flat_map(|(x, v)| [x[0], x[1], v[0], v[1]])
        .collect();
    for seed in 0..4 {
        let params = GmmParams { components: 5, seed, ..GmmParams::default() }.check().unwrap();
        let fit = Gmm::fit(&joint, 4, &params).unwrap();
        assert!(fit.log_likelihood.len() > 2);
        for w in fit.log_likelihood.windows(2) {
            assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "seed {seed}: {w:?}");
        }
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    assert!(matches!(
        TrainingSet::new(2, vec![1.0, 1.0], vec![1.0, 0.0], vec![0.0, 0.0]),
        Err(Error::TooFewPoints { needed: 2, got: 1, .. })
    ));
    assert!(matches!(
        TrainingSet::new(2, vec![1.0, 1.0, 2.0, 2.0], vec![1.0, 0.0, f64::INFINITY, 0.0], vec![0.0, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        TrainingSet::new(2, vec![1.0, 1.0, 2.0], vec![1.0, 0.0, 1.0], vec![0.0, 0.0]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        TrainingSet::new(2, vec![0.0; 4], vec![1.0; 4], vec![0.0, 0.0]),
        Err(Error::OutOfRange { .. })
    ));
    let few: Vec<([f64; 2], [f64; 2])> = (0..4).map(|i| ([i as f64 + 1.0, 1.0], [-1.0, 0.0])).collect();
    let few = TrainingSet::from_pairs(&few, [0.0, 0.0]).unwrap();
    let k_too_big =
        SedsParams { components: ComponentCount::Fixed(9), ..SedsParams::default() }.check().unwrap();
    assert!(matches!(SedsTrainer::new(&few, &k_too_big), Err(Error::TooFewPoints { needed: 9, got: 4, .. })));
    assert!(SedsParams { stability_margin: 0.0, ..SedsParams::default() }.check().is_err());
    assert!(SedsParams { max_iterations: 0, ..SedsParams::default() }.check().is_err());
    assert!(SedsParams { components: ComponentCount::Fixed(0), ..SedsParams::default() }.check().is_err());
    assert!(
        SedsParams { components: ComponentCount::Bic { min: 4, max: 2 }, ..SedsParams::default() }
            .check()
            .is_err()
    );
}

#[test]
fn serde_round_trip_is_exact_and_tampering_is_rejected() {
    let (model, _) = trained();
    let json = serde_json::to_string(&model).unwrap();
    let back: Seds = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
    for x in [[0.3, -1.2], [2.0, 2.0], [-3.5, 0.1]] {
        assert_eq!(back.velocity(&x), model.velocity(&x));
    }
    let base = BaseDynamics::Seds(model.clone());
    let base_back: BaseDynamics = serde_json::from_str(&serde_json::to_string(&base).unwrap()).unwrap();
    assert_eq!(base_back, base);

    let mut raw: serde_json::Value = serde_json::from_str(&json).unwrap();
    raw["stability_margin"] = serde_json::json!(-0.5);
    assert!(serde_json::from_value::<Seds>(raw.clone()).is_err());
    raw["stability_margin"] = serde_json::json!(1e-3);
    raw["theta"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<Seds>(raw.clone()).is_err());
    raw["theta"] = serde_json::to_value(model.parameters()).unwrap();
    raw["theta"][0] = serde_json::Value::Null;
    assert!(serde_json::from_value::<Seds>(raw).is_err());
}

#[test]
fn stepping_in_chunks_equals_one_long_run() {
    let data = curved_demos();
    let params = SedsParams { max_iterations: 12, ..SedsParams::default() }.check().unwrap();
    let mut chunked = SedsTrainer::new(&data, &params).unwrap();
    let mut previous = chunked.initial_loss();
    for _ in 0..6 {
        let p = chunked.step(2);
        assert!(p.loss <= previous, "loss rose: {} -> {}", previous, p.loss);
        previous = p.loss;
    }
    let mut whole = SedsTrainer::new(&data, &params).unwrap();
    let p = whole.step(12);
    assert_eq!(chunked.model(), whole.model());
    assert_eq!(chunked.progress().iteration, p.iteration);
    assert!(p.loss < whole.initial_loss());
    assert!(whole.step(1).done);
}

#[test]
fn bic_choice_and_three_dimensions_work() {
    // A 3-D twisted flow: a rotation about z whose rate depends on height, contracting towards x*.
    let target = [0.5, -0.5, 1.0];
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    for d in 0..4 {
        let mut x = [2.0 + 0.1 * d as f64, 1.0, 2.0 - 0.2 * d as f64];
        for _ in 0..60 {
            let e = [x[0] - target[0], x[1] - target[1], x[2] - target[2]];
            let w = 2.0 * e[2].tanh();
            let v = [-e[0] - w * e[1], -e[1] + w * e[0], -0.7 * e[2]];
            positions.extend_from_slice(&x);
            velocities.extend_from_slice(&v);
            for i in 0..3 {
                x[i] += 0.05 * v[i];
            }
        }
    }
    let data = TrainingSet::new(3, positions, velocities, target.to_vec()).unwrap();
    let params = SedsParams { components: ComponentCount::Bic { min: 1, max: 4 }, ..SedsParams::default() }
        .check()
        .unwrap();
    let (model, progress) = Seds::fit(&data, &params).unwrap();
    assert!((1..=4).contains(&model.components()));
    assert!(progress.loss.is_finite());
    assert!(model.max_symmetric_eigenvalue() < 0.0);
    let v = model.velocity(&[3.0, 3.0, 3.0]);
    let radial: f64 = v.iter().zip([2.5, 3.5, 2.0]).map(|(a, b)| a * b).sum();
    assert!(radial < 0.0);
}

proptest! {
    /// Stability holds by construction: any finite parameters give `(x - x*)^T f(x) < 0` for `x != x*`.
    /// D = 2, K = 3: each block is 1 + 2 + 3 + 3 + 1 = 10 numbers.
    #[test]
    fn any_parameters_give_a_lyapunov_decrease(
        theta in prop::collection::vec(-3.0f64..3.0, 30),
        x in prop::array::uniform2(-50.0f64..50.0),
        margin in 1e-4f64..1.0,
    ) {
        let model = Seds::from_parameters(2, 3, vec![1.0, -2.0], 0.7, 1.3, margin, theta).unwrap();
        let e = [x[0] - 1.0, x[1] + 2.0];
        prop_assume!(e[0].hypot(e[1]) > 1e-6);
        let v = model.velocity(&x);
        let radial = v[0] * e[0] + v[1] * e[1];
        prop_assert!(radial < 0.0, "dV/dt = {} at {:?}", radial, x);
        prop_assert!(model.max_symmetric_eigenvalue() <= -margin * 1.3 / 0.7 * (1.0 - 1e-9));
    }
}

/// On real handwriting (NShape), SEDS beats the linear base used by the evaluation on Vrmse, and its
/// rollouts from the demonstrations' starts reach the attractor.
#[test]
fn seds_beats_the_linear_system_on_a_lasa_shape() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa/NShape.mat");
    let Ok(bytes) = std::fs::read(path) else {
        eprintln!("skipping: ../shared/lasa not found");
        return;
    };
    let shape = gpmds::lasa::parse_lasa("NShape", &bytes).unwrap();
    let scale = 50.0;
    let pairs: Vec<([f64; 2], [f64; 2])> = shape
        .demos
        .iter()
        .flat_map(|d| {
            d.pos
                .iter()
                .zip(&d.vel)
                .step_by(5)
                .map(move |(p, v)| (p.map(|c| c / scale), v.map(|c| c / scale)))
        })
        .collect();
    let data = TrainingSet::from_pairs(&pairs, [0.0, 0.0]).unwrap();
    let (seds, _) = Seds::fit(&data, &SedsParams::default().check().unwrap()).unwrap();
    let linear = gpmds::dynamics::LinearDynamics::planar(1.5, 0.0, [0.0, 0.0]).unwrap();
    let (e_seds, e_lin) = (rmse(&seds, &data), rmse(&linear, &data));
    eprintln!("NShape velocity RMSE (scaled units): SEDS {e_seds:.3}, linear {e_lin:.3}");
    assert!(e_seds < 0.5 * e_lin, "SEDS {e_seds} vs linear {e_lin}");
    for d in &shape.demos {
        let mut x = d.pos[0].map(|c| c / scale).to_vec();
        for _ in 0..20_000 {
            x = rk4(&seds, &x, 0.01);
        }
        assert!(x[0].hypot(x[1]) < 1e-2, "rollout ended at {x:?}");
    }
}
