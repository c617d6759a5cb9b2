//! The fixed-size modulation maths (`src/modulation.rs`) on seeded random inputs: the 2-D and 3-D targets
//! `theta(f, xdot)`, `M(theta) f`, and the 3-D rotation distance, each over a batch of 1024 pairs (a
//! third of the 3-D pairs nearly antiparallel), plus a GP-MDS velocity (M = 200, the modulation on top
//! of one GP prediction).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gpmds::dynamics::{BaseDynamics, Dynamics as _, LinearDynamics};
use gpmds::model::{GpMds, ModelSettings};
use gpmds::modulation::{Theta2, Theta3, apply_2d, apply_3d, relative_rotation_angle, theta_2d, theta_3d};
use rand::rngs::StdRng;
use rand::{Rng as _, SeedableRng as _};

const N: usize = 1024;

fn v3(rng: &mut StdRng) -> [f64; 3] {
    std::array::from_fn(|_| rng.random_range(-1.0..1.0))
}

fn bench_modulation(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(16);
    let pairs2: Vec<([f64; 2], [f64; 2])> = (0..N)
        .map(|_| {
            let f = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            (f, [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
        })
        .collect();
    let pairs3: Vec<([f64; 3], [f64; 3])> = (0..N)
        .map(|i| {
            let f = v3(&mut rng);
            let xdot = if i % 3 == 0 {
                let e = v3(&mut rng);
                std::array::from_fn(|k| -2.0 * f[k] + 1e-7 * e[k])
            } else {
                v3(&mut rng)
            };
            (f, xdot)
        })
        .collect();
    let thetas2: Vec<Theta2> = pairs2.iter().map(|(f, x)| theta_2d(*f, *x, 1e-9).unwrap()).collect();
    let thetas3: Vec<Theta3> = pairs3.iter().map(|(f, x)| theta_3d(*f, *x, 1e-9).unwrap()).collect();

    let mut group = c.benchmark_group("modulation");
    group.bench_function("theta_2d/1024", |b| {
        b.iter(|| {
            pairs2.iter().map(|(f, x)| theta_2d(black_box(*f), *x, 1e-9).map_or(0.0, |t| t.phi)).sum::<f64>()
        })
    });
    group.bench_function("apply_2d/1024", |b| {
        b.iter(|| thetas2.iter().zip(&pairs2).map(|(t, (f, _))| apply_2d(black_box(*t), *f)[0]).sum::<f64>())
    });
    group.bench_function("theta_3d/1024", |b| {
        b.iter(|| {
            pairs3.iter().map(|(f, x)| theta_3d(black_box(*f), *x, 1e-9).map_or(0.0, |t| t.r[0])).sum::<f64>()
        })
    });
    group.bench_function("apply_3d/1024", |b| {
        b.iter(|| thetas3.iter().zip(&pairs3).map(|(t, (f, _))| apply_3d(black_box(*t), *f)[0]).sum::<f64>())
    });
    group.bench_function("relative_rotation_angle/1024", |b| {
        b.iter(|| thetas3.windows(2).map(|w| relative_rotation_angle(black_box(w[0].r), w[1].r)).sum::<f64>())
    });

    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
    let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
    while model.len() < 200 {
        let x = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        model.insert_trained(&x, &[rng.random_range(-3.1..3.1), rng.random_range(-0.5..0.5)]).unwrap();
    }
    let probes: Vec<[f64; 2]> =
        (0..64).map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]).collect();
    group.bench_function("gpmds_velocity_2d/m200/64_points", |b| {
        b.iter(|| {
            let mut out = [0.0; 2];
            probes
                .iter()
                .map(|x| {
                    model.velocity_into(black_box(x), &mut out);
                    out[0]
                })
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_modulation);
criterion_main!(benches);
