//! The scripted drawing benchmark (`?bench=draw` on the web, `GPMDS_BENCH=draw` natively).
//!
//! Phase "fill" offers synthetic curved strokes (as whole demonstrations) until the GP holds about
//! [`TARGET_SELECTED`] points; phase "draw" then replays one pen stroke, one 60 Hz sample per frame,
//! through the same path as real input and records every frame's CPU time (eframe's
//! `frame.info().cpu_usage`, which covers the app's update, tessellation and painting) and the time
//! from each accepted point to the rebuilt field. The report goes to the status and the log.

use crate::demonstration::TrainingPair;

use super::frame_parts::{FrameParts, PartsSummary};
use super::status::{BenchReport, FrameTimes};

/// Selected points to reach before the measured stroke.
pub const TARGET_SELECTED: usize = 1000;
/// Measured frames (one pen sample each).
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
    /// End the measured stroke.
    End,
    /// Nothing.
    Idle,
}

/// The benchmark state machine.
#[derive(Debug, Clone)]
pub struct Bench {
    fill_strokes: usize,
    draw_frame: usize,
    reflect: FrameTimes,
    /// Parts of each measured frame, in order.
    parts: Vec<FrameParts>,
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
            reflect: FrameTimes::with_capacity(4096),
            parts: Vec::with_capacity(DRAW_FRAMES + 8),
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
        match self.report.phase {
            "fill" => {
                if selected >= TARGET_SELECTED || self.fill_strokes >= MAX_FILL_STROKES {
                    self.report.phase = "draw";
                    self.report.selected = selected;
                    return BenchStep::Begin;
                }
                self.fill_strokes += FILL_PER_FRAME;
                BenchStep::Fill((0..FILL_PER_FRAME).map(|_| self.fill_stroke()).collect())
            }
            "draw" => {
                // The CPU time reported now belongs to the previous frame, which fed a sample.
                if self.draw_frame > 0
                    && let Some(ms) = cpu_ms
                {
                    self.cpu.push(ms);
                }
                self.draw_frame += 1;
                if self.draw_frame > DRAW_FRAMES {
                    self.finish();
                    return BenchStep::End;
                }
                let t = self.draw_frame as f64 / 60.0;
                BenchStep::Sample(t, pen_at(t))
            }
            _ => BenchStep::Idle,
        }
    }

    /// Records that `accepted` points entered the GP this frame and the field was rebuilt `ms` after
    /// the first of them.
    pub fn record_reflect(&mut self, accepted: usize, ms: f64) {
        if self.report.phase == "draw" && accepted > 0 {
            self.report.accepted_while_drawing += accepted;
            self.reflect.push(ms as f32);
        }
    }

    /// Records where one measured frame's update time went. Ignored outside the measured stroke.
    /// The i-th recorded frame is the one whose CPU time arrives with the (i+1)-th measured tick.
    pub fn record_parts(&mut self, parts: FrameParts) {
        if self.report.phase == "draw" {
            self.parts.push(parts);
        }
    }

    fn finish(&mut self) {
        let frames: Vec<_> = self.parts.iter().copied().zip(self.cpu.iter().copied()).collect();
        self.report.parts = PartsSummary::of(&frames);
        let r = &mut self.report;
        r.phase = "done";
        r.done = true;
        let mut times = FrameTimes::with_capacity(self.cpu.len());
        for &ms in &self.cpu {
            times.push(ms);
        }
        r.frames = times.len();
        r.p50 = times.percentile(0.5);
        r.p95 = times.percentile(0.95);
        r.max = times.percentile(1.0);
        r.reflect_ms_p95 = self.reflect.percentile(0.95);
        r.reflect_frames = 0;
        log::info!(
            "gpmds bench=draw: {} frames with M ~ {}: frame CPU p50 {:?} ms, p95 {:?} ms, max {:?} ms; \
             {} points accepted while drawing, accepted point -> field p95 {:?} ms (same frame); \
             slowest frames' parts (ms): {:?}",
            r.frames,
            r.selected,
            r.p50,
            r.p95,
            r.max,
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
    fn the_bench_fills_then_draws_then_reports() {
        let mut b = Bench::default();
        assert!(matches!(b.tick(None, 0), BenchStep::Fill(v) if v.len() == FILL_PER_FRAME));
        assert_eq!(b.tick(None, TARGET_SELECTED), BenchStep::Begin);
        let mut samples = 0;
        loop {
            match b.tick(Some(2.0), TARGET_SELECTED) {
                BenchStep::Sample(..) => samples += 1,
                BenchStep::End => break,
                other => panic!("unexpected {other:?}"),
            }
        }
        assert_eq!(samples, DRAW_FRAMES);
        let r = b.report();
        assert!(r.done);
        assert_eq!(r.frames, DRAW_FRAMES);
        assert_eq!(r.p95, Some(2.0));
        assert_eq!(b.tick(None, 0), BenchStep::Idle);
    }
}
