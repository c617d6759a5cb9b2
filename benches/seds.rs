//! SEDS training cost on seeded synthetic 2-D demonstrations (7 x 100 pairs, K = 5), next to its EM
//! initialisation alone (the baseline every SEDS fit pays), one field evaluation, and one LASA shape
//! (NShape, 7 demonstrations subsampled to 200 pairs each) when ../shared/lasa is present.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use gpmds::dynamics::{Dynamics, Preset, PresetDynamics};
use gpmds::seds::{Gmm, GmmParams, Seds, SedsParams, SplitMix64, TrainingSet};
use std::hint::black_box;

fn demos() -> TrainingSet {
    let flow = PresetDynamics::new(Preset::SCurve, [0.0, 0.0]).unwrap();
    let mut rng = SplitMix64::new(7);
    let mut pairs = Vec::new();
    for d in 0..7 {
        let angle = 2.4 + 0.08 * d as f64 + 0.02 * rng.next_f64();
        let mut x = [2.5 * angle.cos(), 2.5 * angle.sin()];
        for _ in 0..100 {
            let v = flow.velocity(&x);
            pairs.push((x, [v[0], v[1]]));
            x = [x[0] + 0.06 * v[0], x[1] + 0.06 * v[1]];
        }
    }
    TrainingSet::from_pairs(&pairs, [0.0, 0.0]).unwrap()
}

fn bench(c: &mut Criterion) {
    let data = demos();
    let params = SedsParams::default().check().unwrap();
    let mut group = c.benchmark_group("seds");
    group.sample_size(10);
    group.bench_function("train_k5_700pairs", |b| {
        b.iter_batched(|| data.clone(), |d| Seds::fit(&d, &params).unwrap(), BatchSize::SmallInput)
    });
    let joint: Vec<f64> = data
        .positions()
        .chunks_exact(2)
        .zip(data.velocities().chunks_exact(2))
        .flat_map(|(x, v)| [x[0], x[1], v[0], v[1]])
        .collect();
    let em = GmmParams { components: 5, max_iterations: 100, ..GmmParams::default() }.check().unwrap();
    group.bench_function("em_only_k5_700pairs", |b| b.iter(|| Gmm::fit(black_box(&joint), 4, &em).unwrap()));
    let (model, progress) = Seds::fit(&data, &params).unwrap();
    eprintln!("trained: {} L-BFGS iterations, training MSE {:.5}", progress.iteration, progress.loss);
    group.sample_size(100);
    group.bench_function("velocity_k5", |b| b.iter(|| model.velocity(black_box(&[0.4, -1.1]))));
    group.sample_size(10);
    match lasa_nshape() {
        Some(data) => {
            group.bench_function("train_k5_lasa_nshape_7x200pairs", |b| {
                b.iter_batched(|| data.clone(), |d| Seds::fit(&d, &params).unwrap(), BatchSize::SmallInput)
            });
        }
        None => eprintln!("skipping the LASA case: ../shared/lasa not found"),
    }
    group.finish();
}

/// NShape's 7 demonstrations, every 5th sample, in coordinates divided by 50 (as `gpmds-eval`).
fn lasa_nshape() -> Option<TrainingSet> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa/NShape.mat");
    let shape = gpmds::lasa::parse_lasa("NShape", &std::fs::read(path).ok()?).ok()?;
    let pairs: Vec<([f64; 2], [f64; 2])> = shape
        .demos
        .iter()
        .flat_map(|d| {
            d.pos.iter().zip(&d.vel).step_by(5).map(|(p, v)| (p.map(|c| c / 50.0), v.map(|c| c / 50.0)))
        })
        .collect();
    TrainingSet::from_pairs(&pairs, [0.0, 0.0]).ok()
}

criterion_group!(benches, bench);
criterion_main!(benches);
