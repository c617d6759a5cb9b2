//! Iso-surfaces: `level_set` of the distance field `|x - c|` sampled on a 32^3 grid (a sphere of
//! radius 0.6, about 9,800 triangles), `clipped` of that mesh by a plane through its centre, and, for
//! scale, sampling the volume itself (`Volume::from_fn`).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use gpmds::surface::{Volume, level_set};

const CENTRE: DVec3 = DVec3::new(0.05, -0.03, 0.02);

fn sphere_volume(n: usize) -> Volume {
    Volume::from_fn(DVec3::splat(-1.0), DVec3::splat(1.0), [n; 3], |x| (x - CENTRE).length())
        .unwrap_or_else(|e| unreachable!("{e}"))
}

fn bench_surface(c: &mut Criterion) {
    let volume = sphere_volume(32);
    let mesh = level_set(&volume, 0.6).unwrap_or_else(|e| unreachable!("{e}"));
    let mut group = c.benchmark_group("surface");
    group.measurement_time(Duration::from_secs(3));
    group.bench_function("volume_from_fn/sphere_32^3", |b| b.iter(|| sphere_volume(black_box(32))));
    group.bench_function("level_set/sphere_32^3", |b| b.iter(|| level_set(black_box(&volume), 0.6)));
    group.bench_function("clipped/sphere_32^3_through_centre", |b| {
        b.iter(|| black_box(&mesh).clipped(CENTRE, DVec3::Z))
    });
    group.finish();
}

criterion_group!(benches, bench_surface);
criterion_main!(benches);
