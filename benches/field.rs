//! Field rendering data: evenly spaced streamlines (what the app recomputes on every model change)
//! against naive grid seeding of independent streamlines, and velocity grids.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gpmds::dynamics::{LinearDynamics, Preset, PresetDynamics};
use gpmds::field::{
    SpacingParams, StreamlineParams, evenly_spaced_streamlines, sample_grid, trace_streamline,
};
use gpmds::geometry::Rect;

fn bench_streamlines(c: &mut Criterion) {
    let rect = Rect::new([-2.0, -2.0], [2.0, 2.0]).unwrap_or_else(|e| unreachable!("{e}"));
    let d_sep = rect.width() / 30.0;
    let linear = LinearDynamics::planar(1.0, 0.6, [0.1, -0.05]).unwrap_or_else(|e| unreachable!("{e}"));
    let bend = PresetDynamics::new(Preset::Bend, [0.1, -0.05]).unwrap_or_else(|e| unreachable!("{e}"));
    let spacing = SpacingParams::default().check().unwrap_or_else(|e| unreachable!("{e}"));
    let single = StreamlineParams {
        step: 0.25 * d_sep,
        max_length: 20.0,
        attractor_radius: 0.5 * d_sep,
        min_speed: 1e-12,
    }
    .check()
    .unwrap_or_else(|e| unreachable!("{e}"));

    let mut group = c.benchmark_group("field");
    group.bench_function("evenly_spaced/linear/d_sep=w_over_30", |b| {
        b.iter(|| evenly_spaced_streamlines(black_box(&linear), &rect, d_sep, &spacing))
    });
    group.bench_function("evenly_spaced/bend/d_sep=w_over_30", |b| {
        b.iter(|| evenly_spaced_streamlines(black_box(&bend), &rect, d_sep, &spacing))
    });
    // Naive baseline: one independent streamline from each of 30 x 30 cell centres (no spacing).
    group.bench_function("naive_30x30_seeds/linear", |b| {
        b.iter(|| {
            let mut points = 0;
            for j in 0..30 {
                for i in 0..30 {
                    let seed = rect.lerp((i as f64 + 0.5) / 30.0, (j as f64 + 0.5) / 30.0);
                    if let Ok(line) = trace_streamline(black_box(&linear), &rect, seed, &single) {
                        points += line.len();
                    }
                }
            }
            points
        })
    });
    group.bench_function("sample_grid/linear/64x64", |b| {
        b.iter(|| sample_grid(black_box(&linear), &rect, 64, 64))
    });
    group.finish();
}

criterion_group!(benches, bench_streamlines);
criterion_main!(benches);
