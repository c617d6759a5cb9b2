//! The orbit benchmark (`?bench=orbit`): the Fig. 1 scene grown to M >= 500, its build timed frame by
//! frame; then the camera turned by 2 degrees a frame for [`ORBIT_FRAMES`] frames while each frame's
//! CPU time (eframe's, as for the 2-D benchmarks) is recorded; then one more stroke offered and the
//! scene's rebuild for it timed frame by frame.

use gpmds::interactive::status::percentile;
use gpmds::scene3d::OrbitReport;

/// GP size the benchmark's scene grows to.
pub const BENCH_M: usize = 500;
/// Frames measured while orbiting.
pub const ORBIT_FRAMES: usize = 180;

#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The scene is built for the loaded session.
    #[default]
    Building,
    Orbiting,
    /// The stroke was asked for; the scene is rebuilt for it.
    Rebuilding,
    Done,
}

/// What the view does this frame for the benchmark.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Tick {
    /// Turn the camera by this (radians).
    pub turn: f64,
    /// Offer the benchmark's stroke now.
    pub add_stroke: bool,
}

/// The benchmark's state.
#[derive(Debug, Default)]
pub struct OrbitBench {
    phase: Phase,
    /// Wall time of each frame's scene step while the scene was built, then rebuilt (ms).
    building: Vec<f32>,
    rebuilding: Vec<f32>,
    /// Frame CPU times while orbiting (ms).
    orbiting: Vec<f32>,
    m: usize,
    stroke_m: usize,
}

impl OrbitBench {
    /// A benchmark over a scene of `m` GP points.
    pub fn new(m: usize) -> Self {
        Self { m, ..Self::default() }
    }

    /// Advances the benchmark with the previous frame's CPU time `cpu_ms`; `building` while the
    /// scene is not current.
    pub fn tick(&mut self, cpu_ms: Option<f32>, building: bool) -> Tick {
        match self.phase {
            Phase::Building if !building => self.phase = Phase::Orbiting,
            Phase::Orbiting => {
                if let Some(ms) = cpu_ms {
                    self.orbiting.push(ms);
                }
                if self.orbiting.len() >= ORBIT_FRAMES {
                    self.phase = Phase::Rebuilding;
                    return Tick { turn: 0.0, add_stroke: true };
                }
                return Tick { turn: 2f64.to_radians(), add_stroke: false };
            }
            Phase::Rebuilding if !building && !self.rebuilding.is_empty() => self.phase = Phase::Done,
            _ => {}
        }
        Tick::default()
    }

    /// Records the GP size after the benchmark's stroke.
    pub fn stroke_added(&mut self, m: usize) {
        self.stroke_m = m;
    }

    /// Records one frame's scene step (ms) while the scene is built or rebuilt.
    pub fn record_step(&mut self, ms: f64) {
        match self.phase {
            Phase::Building => self.building.push(ms as f32),
            Phase::Rebuilding => self.rebuilding.push(ms as f32),
            Phase::Orbiting | Phase::Done => {}
        }
    }

    /// All measured.
    pub fn done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// The report so far.
    pub fn report(&self) -> OrbitReport {
        let max = |v: &[f32]| v.iter().copied().filter(|x| x.is_finite()).reduce(f32::max);
        OrbitReport {
            m: self.m,
            frames: self.orbiting.len(),
            p50: percentile(&self.orbiting, 0.5),
            p95: percentile(&self.orbiting, 0.95),
            max: max(&self.orbiting),
            build_max: max(&self.building),
            stroke_m: self.stroke_m,
            stroke_build_max: max(&self.rebuilding),
            stroke_frames: self.rebuilding.len(),
            done: self.done(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phases_follow_in_order_and_measure_what_they_name() {
        let mut b = OrbitBench::new(500);
        b.record_step(30.0);
        assert_eq!(b.tick(Some(99.0), true), Tick::default(), "still building");
        assert_eq!(b.tick(Some(99.0), false), Tick::default(), "built: orbiting from the next frame");
        for _ in 0..ORBIT_FRAMES - 1 {
            assert!(b.tick(Some(5.0), false).turn > 0.0);
        }
        b.record_step(1.0); // not counted while orbiting
        let last = b.tick(Some(7.0), false);
        assert!(last.add_stroke && last.turn == 0.0);
        b.stroke_added(520);
        b.record_step(12.0);
        b.tick(None, true);
        b.record_step(20.0);
        assert!(!b.done());
        b.tick(None, false);
        let r = b.report();
        assert!(r.done);
        assert_eq!((r.frames, r.m, r.stroke_m, r.stroke_frames), (ORBIT_FRAMES, 500, 520, 2));
        assert_eq!((r.build_max, r.stroke_build_max, r.max), (Some(30.0), Some(20.0), Some(7.0)));
    }
}
