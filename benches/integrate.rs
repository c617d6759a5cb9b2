//! Rollouts (fixed-step RK4 against adaptive Dopri5 at similar accuracy) and the stability diagnostic.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use gpmds::dynamics::{Preset, PresetDynamics};
use gpmds::geometry::Rect;
use gpmds::integrate::{Method, RolloutParams, rollout};
use gpmds::stability::{StabilityParams, check_grid, find_equilibria};

fn bench_rollouts(c: &mut Criterion) {
    let bend = PresetDynamics::new(Preset::Bend, [0.0, 0.0]).unwrap_or_else(|e| unreachable!("{e}"));
    let rk4 = RolloutParams::default().check().unwrap_or_else(|e| unreachable!("{e}"));
    let dopri = RolloutParams {
        method: Method::Dopri5 { rtol: 1e-6, atol: 1e-9 },
        step: 0.2,
        ..RolloutParams::default()
    }
    .check()
    .unwrap_or_else(|e| unreachable!("{e}"));
    let rect = Rect::new([-2.0, -2.0], [2.0, 2.0]).unwrap_or_else(|e| unreachable!("{e}"));
    let stability = StabilityParams::default().check().unwrap_or_else(|e| unreachable!("{e}"));

    let mut group = c.benchmark_group("integrate");
    group.measurement_time(Duration::from_secs(3));
    group.bench_function("rollout/bend/rk4_h=0.01", |b| {
        b.iter(|| rollout(black_box(&bend), &[1.8, 1.5], &rk4))
    });
    group.bench_function("rollout/bend/dopri5_rtol=1e-6", |b| {
        b.iter(|| rollout(black_box(&bend), &[1.8, 1.5], &dopri))
    });
    group.bench_function("check_grid/bend/10x10", |b| {
        b.iter(|| check_grid(black_box(&bend), &rect, 10, 10, &stability))
    });
    group.bench_function("find_equilibria/bend/n=64", |b| {
        b.iter(|| find_equilibria(black_box(&bend), &rect, 64))
    });
    group.finish();
}

criterion_group!(benches, bench_rollouts);
criterion_main!(benches);
