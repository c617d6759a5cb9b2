//! The app's drawing frame, natively: the `?bench=draw` session (same fill strokes, same pen path) replayed
//! through `Session::push_sample` and the render cache, so the parts of a frame can be profiled and
//! compared without a browser. One iteration replays the whole measured stroke (240 pen samples).

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use gpmds::demonstration::DemoParams;
use gpmds::draw_script::{DRAW_FRAMES, FillStrokes, TARGET_SELECTED, pen_sample};
use gpmds::geometry::Rect;
use gpmds::render::{FieldKey, RenderCache};
use gpmds::session::Session;
use gpmds::start::{BaseSettings, app_model_settings};

/// What the browser bench shows: a 990 x 800 point canvas at about 235 points per world unit.
const SCALE: f64 = 235.0;
fn visible() -> Rect {
    Rect::new([-2.1, -1.7], [2.1, 1.7]).unwrap_or_else(|e| unreachable!("{e}"))
}

/// The session at the start of the measured stroke.
fn filled() -> Session {
    let base = BaseSettings::default().build().unwrap_or_else(|e| unreachable!("{e}"));
    let mut session = Session::new(base, app_model_settings(), DemoParams::default())
        .unwrap_or_else(|e| unreachable!("{e}"));
    let mut fill = FillStrokes::default();
    while let Some(strokes) = fill.next_batch(session.model().len()) {
        for pairs in strokes {
            let _ = session.add_pairs(pairs);
        }
    }
    assert!(session.model().len() >= TARGET_SELECTED);
    session
}

/// Replays the measured stroke; `rebuild` runs after every sample, as the app's frame does.
fn replay(mut session: Session, mut rebuild: impl FnMut(&Session)) -> usize {
    let _ = session.begin_stroke();
    for frame in 1..=DRAW_FRAMES {
        let (t, x) = pen_sample(frame);
        let _ = session.push_sample(t, &x);
        rebuild(&session);
    }
    session.model().len()
}

fn bench_draw(c: &mut Criterion) {
    let start = filled();
    let mut group = c.benchmark_group("draw_stroke_240_frames");
    group.sample_size(10);
    group.bench_function("gp_only", |b| {
        b.iter_batched(|| start.clone(), |s| replay(s, |_| {}), BatchSize::LargeInput)
    });
    let key =
        |s: &Session| FieldKey { epoch: 0, revision: s.model().revision(), spacing_px: 24.0, coarse: true };
    // Baseline: what every frame cost before the cache followed changes: a fresh grid and a full
    // Jobard-Lefer rebuild after each sample.
    group.bench_function("gp_and_rebuild_every_frame", |b| {
        b.iter_batched(
            || start.clone(),
            |s| {
                replay(s, |s| {
                    black_box(RenderCache::default().get(key(s), s.model(), visible(), SCALE).lines.len());
                })
            },
            BatchSize::LargeInput,
        )
    });
    // The app: one cache across frames (rank-one grid updates, respaced streamlines).
    group.bench_function("gp_and_render_cache", |b| {
        b.iter_batched(
            || (start.clone(), RenderCache::default()),
            |(s, mut cache)| {
                replay(s, |s| {
                    black_box(cache.get(key(s), s.model(), visible(), SCALE).lines.len());
                })
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_draw);
criterion_main!(benches);
