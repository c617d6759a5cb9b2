//! How well a model reproduces the loaded demonstrations' velocities (Vrmse and e_dot,
//! [`crate::metrics`]), at once or a bounded number of samples per frame.
//!
//! At M = 1000 one model evaluation costs O(M) and a LASA shape has 7000 samples: tens of
//! milliseconds in the browser, which a frame cannot spare each time the model changes. A
//! [`MetricsJob`] evaluates the samples in order across frames and gives the same numbers as
//! [`demo_metrics`] (one model evaluation per sample, shared by both metrics).

use super::demos::LoadedDemos;
use crate::clock;
use crate::dynamics::Dynamics;
use crate::metrics::{direction_error, edot_with, vrmse_with};

/// Fit of a model to the loaded demonstrations ([`crate::metrics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoMetrics {
    /// Velocity RMSE in data units / s (world RMSE times `s`: the metric of the scaled model).
    pub vrmse: f64,
    /// Mean directional error `1 - cos`, in [0, 2].
    pub edot: f64,
}

/// Vrmse and e_dot of `model` (world units) on `demos`, reported in data units. Errors: a model that
/// is not planar. Cost: two model evaluations per sample.
pub fn demo_metrics(demos: &LoadedDemos, model: &dyn Dynamics) -> crate::Result<DemoMetrics> {
    check_planar(model)?;
    let field = |x: &[f64; 2]| {
        let mut out = [0.0; 2];
        model.velocity_into(x, &mut out);
        out
    };
    let vrmse = vrmse_with(demos.demos(), field)? * demos.scale();
    let edot = edot_with(demos.demos(), field)?;
    Ok(DemoMetrics { vrmse, edot })
}

fn check_planar(model: &dyn Dynamics) -> crate::Result<()> {
    if model.dim() == 2 {
        return Ok(());
    }
    Err(crate::Error::DimensionMismatch { what: "model dimension", expected: 2, got: model.dim() })
}

/// Samples evaluated between two looks at the clock.
const SAMPLES_PER_CHECK: usize = 8;

/// [`demo_metrics`] for one model revision, spread over calls of [`MetricsJob::step`]. Identity:
/// per demonstration `k`, `sq_k = sum_i |f(x_ki) - xdot_ki|^2` and `dir_k = sum_i e(f(x_ki), xdot_ki)`
/// are accumulated in sample order; Vrmse `= s (1/K) sum_k sqrt(sq_k / N_k)`, e_dot
/// `= (1/K) sum_k dir_k / N_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsJob {
    revision: u64,
    demo: usize,
    next: usize,
    sq: f64,
    dir: f64,
    vrmse_sum: f64,
    edot_sum: f64,
    finished: Option<DemoMetrics>,
}

impl MetricsJob {
    /// A job for the model of this `revision` (the caller's fingerprint of the model).
    pub fn new(revision: u64) -> Self {
        Self { revision, demo: 0, next: 0, sq: 0.0, dir: 0.0, vrmse_sum: 0.0, edot_sum: 0.0, finished: None }
    }

    /// True once every sample was evaluated (further steps return the metrics at once).
    pub fn is_done(&self) -> bool {
        self.finished.is_some()
    }

    /// The revision it evaluates.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Evaluates samples of `demos` against `model` for about `budget_ms` (at least
    /// [`SAMPLES_PER_CHECK`] samples); the metrics once every sample is done. Errors: a model that is
    /// not planar, demonstrations without samples. O(samples evaluated) model evaluations.
    pub fn step(
        &mut self,
        demos: &LoadedDemos,
        model: &dyn Dynamics,
        budget_ms: f64,
    ) -> crate::Result<Option<DemoMetrics>> {
        if self.finished.is_some() {
            return Ok(self.finished);
        }
        check_planar(model)?;
        let all = demos.demos();
        if all.is_empty() || all.iter().any(|d| d.pos.is_empty() || d.pos.len() != d.vel.len()) {
            return Err(crate::Error::TooFewPoints { what: "demonstration", needed: 1, got: 0 });
        }
        let t0 = clock::now_ms();
        let mut out = [0.0; 2];
        while let Some(d) = all.get(self.demo) {
            for _ in 0..SAMPLES_PER_CHECK {
                let Some((x, v)) = d.pos.get(self.next).zip(d.vel.get(self.next)) else { break };
                model.velocity_into(x, &mut out);
                self.sq += (out[0] - v[0]).powi(2) + (out[1] - v[1]).powi(2);
                self.dir += direction_error(&out, v);
                self.next += 1;
            }
            if self.next == d.pos.len() {
                let n = d.pos.len() as f64;
                self.vrmse_sum += (self.sq / n).sqrt();
                self.edot_sum += self.dir / n;
                (self.demo, self.next, self.sq, self.dir) = (self.demo + 1, 0, 0.0, 0.0);
            }
            if clock::now_ms() - t0 >= budget_ms {
                break;
            }
        }
        if self.demo < all.len() {
            return Ok(None);
        }
        let k = all.len() as f64;
        self.finished =
            Some(DemoMetrics { vrmse: self.vrmse_sum / k * demos.scale(), edot: self.edot_sum / k });
        Ok(self.finished)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]
    use super::*;
    use crate::dynamics::LinearDynamics;

    #[test]
    fn a_job_spread_over_many_steps_gives_the_metrics_computed_at_once() {
        let csv = crate::draw_script::demo_set_csv();
        let demos = LoadedDemos::from_bytes("set.csv", csv.as_bytes()).unwrap();
        let model = LinearDynamics::planar(1.0, 0.6, [0.0, 0.0]).unwrap();
        let at_once = demo_metrics(&demos, &model).unwrap();
        let mut job = MetricsJob::new(7);
        let mut steps = 0;
        let stepped = loop {
            steps += 1;
            // A zero budget: one check's worth of samples per step.
            if let Some(m) = job.step(&demos, &model, 0.0).unwrap() {
                break m;
            }
        };
        assert!(steps >= 7000 / SAMPLES_PER_CHECK, "{steps} steps");
        assert!((stepped.vrmse - at_once.vrmse).abs() <= 1e-12 * at_once.vrmse, "{stepped:?} {at_once:?}");
        assert!((stepped.edot - at_once.edot).abs() <= 1e-12, "{stepped:?} {at_once:?}");
        assert!(at_once.vrmse > 0.0 && at_once.edot > 0.0);
        assert_eq!(job.revision(), 7);
        assert!(job.is_done() && job.step(&demos, &model, 0.0).unwrap() == Some(stepped));
        let spatial = LinearDynamics::new(vec![-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0], vec![0.0; 3]);
        let spatial = spatial.unwrap();
        assert!(MetricsJob::new(0).step(&demos, &spatial, 1.0).is_err(), "a 3-D model is refused");
    }
}
