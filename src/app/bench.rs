//! The scripted drawing benchmark (`?bench=draw` on the web, `GPMDS_BENCH=draw` natively).
//!
//! Phase "fill" offers synthetic curved strokes (as whole demonstrations) until the GP holds about
//! [`TARGET_SELECTED`] points. Phase "warm" draws the measured pen stroke once, unmeasured, and undoes
//! it: a user at M = 1000 has been drawing for minutes, while the fill runs the frame's drawing code
//! only a few times, and V8 runs WebAssembly functions in its baseline compiler (Liftoff) until they
//! have run often enough to be optimised (TurboFan), so without this the first seconds of the
//! measured stroke time the baseline code. Its frame times are kept as `warmup_p95`. Phase "draw"
//! then replays the same stroke from the same model, one 60 Hz sample per frame, through the same
//! path as real input, and records every frame's CPU time (eframe's `frame.info().cpu_usage`: the
//! wall time of the app's update, tessellation and painting) and the time from each accepted point to
//! the rebuilt field. The report goes to the status and the log.

use crate::demonstration::TrainingPair;

use super::frame_parts::{FrameParts, PartsSummary};
use super::status::{BenchReport, FrameTimes, percentile};

/// Selected points to reach before the measured stroke.
pub const TARGET_SELECTED: usize = 1000;
/// Measured frames (one pen sample each); the warm-up stroke has as many.
pub const DRAW_FRAMES: usize = 240;
/// Fill strokes per frame.
const FILL_PER_FRAME: usize = 3;
/// Give up filling after this many strokes.
const MAX_FILL_STROKES: usize = 800;

/// What the app should do this frame on behalf of the bench.
#[derive(Debug, Clone, PartialEq)]
pub enum BenchStep {
    /// Offer these demonstrations (one stroke each).
    Fill(Vec<Vec<TrainingPair>>),
    /// Begin the measured stroke.
    Begin,
    /// Feed one pen sample of the measured stroke.
    Sample(f64, [f64; 2]),
    /// End the stroke.
    End,
    /// Undo the last stroke (the warm-up one).
    Undo,
    /// Nothing.
    Idle,
}

/// The benchmark state machine.
#[derive(Debug, Clone)]
pub struct Bench {
    fill_strokes: usize,
    /// Pen samples fed so far in the current stroke (warm-up or measured).
    draw_frame: usize,
    /// CPU time of each warm-up frame.
    warm_cpu: Vec<f32>,
    /// This frame fed a sample of the measured stroke (its parts are recorded).
    measuring: bool,
    reflect: FrameTimes,
    /// Parts of each measured frame, in order.
    parts: Vec<FrameParts>,
    /// When each measured frame's update began (`clock::now_ms`), in the same order.
    starts: Vec<f64>,
    /// CPU time of each measured frame, in the same order.
    cpu: Vec<f32>,
    report: BenchReport,
    rng: u64,
}

impl Default for Bench {
    fn default() -> Self {
        Self {
            fill_strokes: 0,
            draw_frame: 0,
            warm_cpu: Vec::with_capacity(DRAW_FRAMES + 8),
            measuring: false,
            reflect: FrameTimes::with_capacity(4096),
            parts: Vec::with_capacity(DRAW_FRAMES + 8),
            starts: Vec::with_capacity(DRAW_FRAMES + 8),
            cpu: Vec::with_capacity(DRAW_FRAMES + 8),
            report: BenchReport { phase: "fill", ..BenchReport::default() },
            rng: 0x2545_F491_4F6C_DD1D,
        }
    }
}

/// The measured pen path at time `t` (seconds): a Lissajous curve over the central view.
pub fn pen_at(t: f64) -> [f64; 2] {
    [1.3 * (0.9 * t).sin(), 0.9 * (1.4 * t + 0.5).sin()]
}

impl Bench {
    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A curved synthetic demonstration of 40 pairs in `[-1.9, 1.9] x [-1.3, 1.3]`, away from the
    /// attractor at the origin, moving at 0.8 units/s along its own tangent.
    fn fill_stroke(&mut self) -> Vec<TrainingPair> {
        let (mut c, heading, turn) = loop {
            let c = [-1.9 + 3.8 * self.uniform(), -1.3 + 2.6 * self.uniform()];
            if c[0].hypot(c[1]) > 0.4 {
                break (c, std::f64::consts::TAU * self.uniform(), 3.0 * (self.uniform() - 0.5));
            }
        };
        let mut out = Vec::with_capacity(40);
        for k in 0..40 {
            let a = heading + turn * f64::from(k) / 40.0;
            let d = [a.cos(), a.sin()];
            c = [c[0] + 0.015 * d[0], c[1] + 0.015 * d[1]];
            out.push(TrainingPair { x: c.to_vec(), xdot: vec![0.8 * d[0], 0.8 * d[1]] });
        }
        out
    }

    /// The step for this frame. `cpu_ms` is the previous frame's CPU time, `selected` the GP size.
    pub fn tick(&mut self, cpu_ms: Option<f32>, selected: usize) -> BenchStep {
        self.measuring = false;
        match self.report.phase {
            "fill" => {
                if selected >= TARGET_SELECTED || self.fill_strokes >= MAX_FILL_STROKES {
                    self.report.phase = "warm";
                    return BenchStep::Begin;
                }
                self.fill_strokes += FILL_PER_FRAME;
                BenchStep::Fill((0..FILL_PER_FRAME).map(|_| self.fill_stroke()).collect())
            }
            "warm" => match self.stroke_step(cpu_ms, false) {
                Some(step) => step,
                None => {
                    self.report.phase = "undo";
                    self.report.warmup_frames = self.warm_cpu.len();
                    self.report.warmup_p95 = percentile(&self.warm_cpu, 0.95);
                    BenchStep::End
                }
            },
            "undo" => {
                self.report.phase = "begin";
                BenchStep::Undo
            }
            "begin" => {
                self.report.phase = "draw";
                self.report.selected = selected;
                self.draw_frame = 0;
                BenchStep::Begin
            }
            "draw" => match self.stroke_step(cpu_ms, true) {
                Some(step) => step,
                None => {
                    self.finish();
                    BenchStep::End
                }
            },
            _ => BenchStep::Idle,
        }
    }

    /// The next pen sample of the stroke, `None` after the last one. Keeps the CPU time reported now,
    /// which belongs to the previous frame (the one that fed a sample), in the measured or the warm-up
    /// list.
    fn stroke_step(&mut self, cpu_ms: Option<f32>, measured: bool) -> Option<BenchStep> {
        if self.draw_frame > 0
            && let Some(ms) = cpu_ms
        {
            if measured { &mut self.cpu } else { &mut self.warm_cpu }.push(ms);
        }
        self.draw_frame += 1;
        if self.draw_frame > DRAW_FRAMES {
            return None;
        }
        self.measuring = measured;
        let t = self.draw_frame as f64 / 60.0;
        Some(BenchStep::Sample(t, pen_at(t)))
    }

    /// Records that `accepted` points entered the GP this frame and the field was rebuilt `ms` after
    /// the first of them.
    pub fn record_reflect(&mut self, accepted: usize, ms: f64) {
        if self.report.phase == "draw" && accepted > 0 {
            self.report.accepted_while_drawing += accepted;
            self.reflect.push(ms as f32);
        }
    }

    /// Records where this frame's update time went and when the update began (`start_ms`, on
    /// [`super::clock::now_ms`]), if it fed a sample of the measured stroke (then its CPU time arrives
    /// with the next tick, so the i-th parts and the i-th CPU time are one frame's).
    pub fn record_parts(&mut self, parts: FrameParts, start_ms: f64) {
        if self.measuring {
            self.parts.push(parts);
            self.starts.push(start_ms);
        }
    }

    fn finish(&mut self) {
        let frames: Vec<_> = self.parts.iter().copied().zip(self.cpu.iter().copied()).collect();
        self.report.parts = PartsSummary::of(&frames);
        let r = &mut self.report;
        r.phase = "done";
        r.done = true;
        r.frames = self.cpu.len();
        r.timeline = self.starts.iter().zip(&self.cpu).map(|(&t, &ms)| [t, f64::from(ms)]).collect();
        r.p50 = percentile(&self.cpu, 0.5);
        r.p95 = percentile(&self.cpu, 0.95);
        r.max = percentile(&self.cpu, 1.0);
        r.reflect_ms_p95 = self.reflect.percentile(0.95);
        r.reflect_frames = 0;
        log::info!(
            "gpmds bench=draw: {} frames with M ~ {}: frame CPU p50 {:?} ms, p95 {:?} ms, max {:?} ms \
             (warm-up stroke p95 {:?} ms); \
             {} points accepted while drawing, accepted point -> field p95 {:?} ms (same frame); \
             slowest frames' parts (ms): {:?}",
            r.frames,
            r.selected,
            r.p50,
            r.p95,
            r.max,
            r.warmup_p95,
            r.accepted_while_drawing,
            r.reflect_ms_p95,
            r.parts.slowest
        );
    }

    /// The report so far.
    pub fn report(&self) -> &BenchReport {
        &self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_fills_warms_up_undoes_then_measures_the_same_stroke() {
        let mut b = Bench::default();
        assert!(matches!(b.tick(None, 0), BenchStep::Fill(v) if v.len() == FILL_PER_FRAME));
        assert_eq!(b.tick(None, TARGET_SELECTED), BenchStep::Begin);
        let stroke = |b: &mut Bench, ms: f32| {
            let mut pens = Vec::new();
            loop {
                match b.tick(Some(ms), TARGET_SELECTED + 7) {
                    BenchStep::Sample(t, x) => pens.push((t, x)),
                    BenchStep::End => return pens,
                    other => panic!("unexpected {other:?}"),
                }
            }
        };
        let warm = stroke(&mut b, 9.0);
        assert_eq!(warm.len(), DRAW_FRAMES);
        assert_eq!(b.report().phase, "undo");
        assert_eq!(b.report().warmup_p95, Some(9.0));
        assert_eq!(b.tick(None, TARGET_SELECTED + 40), BenchStep::Undo);
        assert_eq!(b.tick(None, TARGET_SELECTED), BenchStep::Begin);
        assert_eq!(b.report().selected, TARGET_SELECTED, "M is taken after the undo");
        // The app records every frame's parts; this one fed no sample.
        b.record_parts(FrameParts { update: -1.0, ..FrameParts::default() }, -1.0);
        // Measured frame k (k = 1..) spends k ms in the update and k + 100 ms of frame CPU, reported
        // with the next tick: parts and CPU times must pair up frame by frame.
        let mut measured = Vec::new();
        let mut cpu = None;
        loop {
            let update = match b.tick(cpu, TARGET_SELECTED + 7) {
                BenchStep::Sample(t, x) => {
                    measured.push((t, x));
                    measured.len() as f32
                }
                BenchStep::End => -1.0, // not a measured frame: ignored
                other => panic!("unexpected {other:?}"),
            };
            b.record_parts(FrameParts { update, ..FrameParts::default() }, f64::from(update) * 1000.0);
            if update < 0.0 {
                break;
            }
            cpu = Some(update + 100.0);
        }
        assert_eq!(measured, warm, "the measured stroke replays the warm-up one");
        let r = b.report();
        assert!(r.done);
        assert_eq!((r.frames, r.warmup_frames), (DRAW_FRAMES, DRAW_FRAMES));
        assert_eq!(r.p50, Some(100.0 + (DRAW_FRAMES / 2) as f32), "warm-up frames are not measured");
        assert!(r.parts.slowest_frames > 0);
        assert_eq!(r.parts.slowest.update + 100.0, r.parts.slowest_cpu, "parts and CPU of one frame");
        assert_eq!(r.timeline.len(), DRAW_FRAMES);
        assert!(r.timeline.iter().all(|&[t, ms]| ms == t / 1000.0 + 100.0), "start and CPU of one frame");
        assert_eq!(b.tick(None, 0), BenchStep::Idle);
    }
}
