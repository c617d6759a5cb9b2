//! The orbit benchmark (`?bench=orbit`): the Fig. 1 scene grown to M >= 500, its rebuild timed frame
//! by frame, then the camera turned by 2 degrees a frame for [`ORBIT_FRAMES`] frames while each
//! frame's CPU time (eframe's, as for the 2-D benchmarks) is recorded.

use gpmds::interactive::status::percentile;
use gpmds::scene3d::OrbitReport;

/// GP size the benchmark's scene grows to.
pub const BENCH_M: usize = 500;
/// Frames measured while orbiting.
pub const ORBIT_FRAMES: usize = 180;

/// The benchmark's state.
#[derive(Debug, Default)]
pub struct OrbitBench {
    /// Wall time of each frame's scene step while the scene was being built (ms).
    building: Vec<f32>,
    /// Frame CPU times while orbiting (ms).
    orbiting: Vec<f32>,
    settled: bool,
    m: usize,
}

impl OrbitBench {
    /// A benchmark over a scene of `m` GP points.
    pub fn new(m: usize) -> Self {
        Self { m, ..Self::default() }
    }

    /// Records the previous frame's CPU time `cpu_ms`; `building` while the scene is not current.
    /// Returns the camera's turn for this frame (radians), zero until the scene has settled or
    /// after the last frame.
    pub fn tick(&mut self, cpu_ms: Option<f32>, building: bool) -> f64 {
        if self.done() {
            return 0.0;
        }
        if !self.settled {
            self.settled = !building;
            return 0.0;
        }
        if let Some(ms) = cpu_ms {
            self.orbiting.push(ms);
        }
        2f64.to_radians()
    }

    /// Records one frame's scene step (ms) while the scene is being built.
    pub fn record_step(&mut self, ms: f64) {
        if !self.settled {
            self.building.push(ms as f32);
        }
    }

    /// All frames measured.
    pub fn done(&self) -> bool {
        self.orbiting.len() >= ORBIT_FRAMES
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
            done: self.done(),
        }
    }
}
