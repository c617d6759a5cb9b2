//! The app's drawing frame, natively: the `?bench=draw` session (same fill strokes, same pen path) replayed
//! through `Session::push_sample` and the render cache, so the parts of a frame can be profiled and
//! compared without a browser. One iteration replays the whole measured stroke (240 pen samples).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use gpmds::app::bench::{Bench, BenchStep, DRAW_FRAMES, TARGET_SELECTED};
use gpmds::app::canvas::WorldRect;
use gpmds::app::controls::{BaseSettings, app_model_settings};
use gpmds::app::render::{FieldKey, RenderCache};
use gpmds::demonstration::DemoParams;
use gpmds::session::Session;

/// What the browser bench shows: a 990 x 800 point canvas at about 235 points per world unit.
const SCALE: f64 = 235.0;
const VISIBLE: WorldRect = WorldRect { min: [-2.1, -1.7], max: [2.1, 1.7] };

/// The session at the start of the measured stroke, and the bench positioned there.
fn filled() -> (Session, Bench) {
    let base = BaseSettings::default().build().unwrap_or_else(|e| unreachable!("{e}"));
    let mut session = Session::new(base, app_model_settings(), DemoParams::default())
        .unwrap_or_else(|e| unreachable!("{e}"));
    let mut bench = Bench::default();
    loop {
        match bench.tick(None, session.model().len()) {
            BenchStep::Fill(strokes) => {
                for pairs in strokes {
                    let _ = session.add_pairs(pairs);
                }
            }
            BenchStep::Begin => break,
            _ => unreachable!("the bench fills, then begins"),
        }
    }
    assert!(session.model().len() >= TARGET_SELECTED);
    (session, bench)
}

/// Replays the measured stroke; `rebuild` runs after every sample, as the app's frame does.
fn replay(mut session: Session, mut bench: Bench, mut rebuild: impl FnMut(&Session)) -> usize {
    let _ = session.begin_stroke();
    for _ in 0..DRAW_FRAMES {
        if let BenchStep::Sample(t, x) = bench.tick(Some(1.0), session.model().len()) {
            let _ = session.push_sample(t, &x);
        }
        rebuild(&session);
    }
    session.model().len()
}

fn bench_draw(c: &mut Criterion) {
    let start = filled();
    let mut group = c.benchmark_group("draw_stroke_240_frames");
    group.sample_size(10);
    group.bench_function("gp_only", |b| {
        b.iter_batched(|| start.clone(), |(s, bn)| replay(s, bn, |_| {}), BatchSize::LargeInput)
    });
    let key =
        |s: &Session| FieldKey { epoch: 0, revision: s.model().revision(), spacing_px: 24.0, coarse: true };
    // Baseline: what every frame cost before the cache followed changes: a fresh grid and a full
    // Jobard-Lefer rebuild after each sample.
    group.bench_function("gp_and_rebuild_every_frame", |b| {
        b.iter_batched(
            || start.clone(),
            |(s, bn)| {
                replay(s, bn, |s| {
                    black_box(RenderCache::default().get(key(s), s.model(), VISIBLE, SCALE).lines.len());
                })
            },
            BatchSize::LargeInput,
        )
    });
    // The app: one cache across frames (rank-one grid updates, respaced streamlines).
    group.bench_function("gp_and_render_cache", |b| {
        b.iter_batched(
            || (start.clone(), RenderCache::default()),
            |((s, bn), mut cache)| {
                replay(s, bn, |s| {
                    black_box(cache.get(key(s), s.model(), VISIBLE, SCALE).lines.len());
                })
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_draw);
criterion_main!(benches);
