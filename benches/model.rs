//! GP-MDS decision benches: the cost of judging one offered sample at M = 1000 with each angle-branch
//! rule, in the same run (the rule the project used before issue 11, `NearestPrediction`, is the
//! baseline). Model over `xdot = -x` trained on 1000 random inputs in `[-1, 1]^2` with angle targets
//! uniform in `[-3.1, 3.1]` (a third near the seam, where the local rule does its extra pass; seeded);
//! the offered samples repeat training inputs with their own velocities, so they are judged and
//! rejected (well predicted) and the model does not change between iterations.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use gpmds::dynamics::{BaseDynamics, Dynamics as _, LinearDynamics};
use gpmds::model::{AngleBranch, GpMds, ModelSettings};
use rand::rngs::StdRng;
use rand::{Rng as _, SeedableRng as _};
use std::hint::black_box;

const M: usize = 1000;

/// Offered samples `(x, xdot)`.
type Probes = Vec<([f64; 2], [f64; 2])>;

fn trained(branch: AngleBranch) -> (GpMds, Probes) {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
    let settings = ModelSettings { branch, ..ModelSettings::default() };
    let mut model = GpMds::new(base, settings).unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    while model.len() < M {
        let x = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let theta = [rng.random_range(-3.1..3.1), rng.random_range(-0.5..0.5)];
        model.insert_trained(&x, &theta).unwrap();
    }
    let probes = (0..64)
        .map(|i| {
            let x = model.training_point(i * 7).0;
            let x = [x[0], x[1]];
            let v = model.velocity(&x);
            (x, [v[0], v[1]])
        })
        .collect();
    (model, probes)
}

fn bench_offer(c: &mut Criterion) {
    let mut group = c.benchmark_group("offer_judged_at_m1000");
    for (name, branch) in [
        ("nearest_prediction_baseline", AngleBranch::NearestPrediction),
        ("local_targets", AngleBranch::LocalTargets),
        ("principal", AngleBranch::Principal),
    ] {
        let (mut model, probes) = trained(branch);
        let mut k = 0;
        group.bench_with_input(BenchmarkId::new(name, M), &M, |b, _| {
            b.iter(|| {
                k = (k + 1) % probes.len();
                let (x, v) = &probes[k];
                black_box(model.offer(x, v).unwrap())
            })
        });
        assert_eq!(model.len(), M, "the probes must not change the model");
    }
    group.finish();
}

criterion_group!(benches, bench_offer);
criterion_main!(benches);
