//! Where one frame's update time goes: wall time of its parts, for the drawing benchmark.
//!
//! The app fills a [`FrameParts`] every frame with [`Lap`] splits; the bench keeps one per measured
//! frame and reports per-part percentiles and the mean parts of its slowest frames (the frames that
//! set the p95), because per-part percentiles of different frames do not add up.

use serde::Serialize;

use super::status::nearest_rank;
use crate::clock;

/// Wall time (ms) of the parts of one frame's update. `update` is the whole update; the other parts
/// are disjoint pieces of it, and `update` minus their sum is everything unlisted (egui layout,
/// input handling, the status report).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct FrameParts {
    /// Offering pen samples to the session (selection and GP insertion).
    pub gp: f32,
    /// The render grid (GP means and gains) when it changed.
    pub grid: f32,
    /// Tracing or respacing streamlines when the grid changed.
    pub lines: f32,
    /// The colour-map texture (recolouring and upload when the grid changed) and its quad.
    pub heat: f32,
    /// Moving and painting the particles.
    pub particles: f32,
    /// Streamline, stroke, point, trajectory and legend shapes.
    pub shapes: f32,
    /// The side panel.
    pub panel: f32,
    /// Convergence-layer rollouts (zero while a stroke is drawn: the pass is paused).
    pub convergence: f32,
    /// The whole update.
    pub update: f32,
}

impl FrameParts {
    /// Number of parts.
    pub const LEN: usize = 9;

    /// The parts in declaration order.
    pub fn to_array(self) -> [f32; Self::LEN] {
        [
            self.gp,
            self.grid,
            self.lines,
            self.heat,
            self.particles,
            self.shapes,
            self.panel,
            self.convergence,
            self.update,
        ]
    }

    /// Inverse of [`Self::to_array`].
    pub fn from_array(a: [f32; Self::LEN]) -> Self {
        let [gp, grid, lines, heat, particles, shapes, panel, convergence, update] = a;
        Self { gp, grid, lines, heat, particles, shapes, panel, convergence, update }
    }
}

/// A stopwatch that hands out consecutive intervals. O(1) per split.
#[derive(Debug, Clone, Copy)]
pub struct Lap {
    last: f64,
}

impl Lap {
    /// Starts timing now.
    pub fn start() -> Self {
        Self { last: clock::now_ms() }
    }

    /// Milliseconds since the previous split (or the start); restarts the interval.
    pub fn split(&mut self) -> f32 {
        let now = clock::now_ms();
        let ms = (now - self.last).max(0.0);
        self.last = now;
        ms as f32
    }
}

/// Summary of many frames' parts: per-part nearest-rank percentiles, and the mean parts of the
/// frames whose CPU time is at or above the p95 frame's.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PartsSummary {
    /// Per-part median, ms.
    pub p50: FrameParts,
    /// Per-part 95th percentile, ms (each part over its own distribution).
    pub p95: FrameParts,
    /// Mean parts over the slowest frames (CPU time >= the p95 frame's), ms.
    pub slowest: FrameParts,
    /// Mean CPU time of those slowest frames, ms.
    pub slowest_cpu: f32,
    /// How many frames that mean is over.
    pub slowest_frames: usize,
}

impl PartsSummary {
    /// Summarises `frames` (parts, frame CPU ms) pairs. Non-finite CPU times are skipped.
    /// O(n log n) in the number of frames.
    pub fn of(frames: &[(FrameParts, f32)]) -> Self {
        let frames: Vec<_> = frames.iter().filter(|(_, cpu)| cpu.is_finite()).copied().collect();
        if frames.is_empty() {
            return Self::default();
        }
        let pick = |q: f64| {
            FrameParts::from_array(std::array::from_fn(|k| {
                let mut v: Vec<f32> = frames.iter().map(|(p, _)| p.to_array()[k]).collect();
                v.sort_by(f32::total_cmp);
                v[nearest_rank(v.len(), q)]
            }))
        };
        let mut cpus: Vec<f32> = frames.iter().map(|(_, c)| *c).collect();
        cpus.sort_by(f32::total_cmp);
        let threshold = cpus[nearest_rank(cpus.len(), 0.95)];
        let slow: Vec<_> = frames.iter().filter(|(_, c)| *c >= threshold).collect();
        let n = slow.len() as f32;
        let slowest = FrameParts::from_array(std::array::from_fn(|k| {
            slow.iter().map(|(p, _)| p.to_array()[k]).sum::<f32>() / n
        }));
        let slowest_cpu = slow.iter().map(|(_, c)| c).sum::<f32>() / n;
        Self { p50: pick(0.5), p95: pick(0.95), slowest, slowest_cpu, slowest_frames: slow.len() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(gp: f32, update: f32) -> FrameParts {
        FrameParts { gp, update, ..FrameParts::default() }
    }

    #[test]
    fn array_round_trip_keeps_every_part() {
        let p = FrameParts::from_array(std::array::from_fn(|k| k as f32));
        assert_eq!(p.to_array(), std::array::from_fn(|k| k as f32));
        assert_eq!(p.panel, 6.0);
        assert_eq!(p.update, 8.0);
    }

    #[test]
    fn slowest_frames_are_the_ones_at_or_above_the_p95_cpu_time() {
        // 20 frames: CPU 1..=20 ms; gp = cpu / 10, update = cpu. p95 (nearest rank) is 19.
        let frames: Vec<_> = (1..=20).map(|c| (parts(c as f32 / 10.0, c as f32), c as f32)).collect();
        let s = PartsSummary::of(&frames);
        assert_eq!(s.slowest_frames, 2);
        assert!((s.slowest_cpu - 19.5).abs() < 1e-6);
        assert!((s.slowest.gp - 1.95).abs() < 1e-6);
        assert_eq!(s.p50.update, 10.0);
        assert_eq!(s.p95.update, 19.0);
    }

    #[test]
    fn empty_or_non_finite_input_gives_the_empty_summary() {
        assert_eq!(PartsSummary::of(&[]), PartsSummary::default());
        assert_eq!(PartsSummary::of(&[(parts(1.0, 1.0), f32::NAN)]), PartsSummary::default());
    }

    #[test]
    fn laps_measure_consecutive_intervals_that_add_up() {
        let t0 = clock::now_ms();
        let mut lap = Lap::start();
        std::thread::sleep(std::time::Duration::from_millis(6));
        let a = lap.split();
        std::thread::sleep(std::time::Duration::from_millis(3));
        let b = lap.split();
        let total = (clock::now_ms() - t0) as f32;
        // A sleep lasts at least its duration; the two splits cover disjoint parts of the total.
        assert!(a >= 6.0 && b >= 3.0, "splits {a} and {b} ms");
        assert!(a + b <= total + 1e-3, "splits {a} + {b} ms within the {total} ms elapsed");
        assert!(b < a + 3.0 + (total - 9.0), "the second split restarted at the first ({a}, {b}, {total})");
    }
}
