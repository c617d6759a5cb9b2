//! End to end on real handwriting: GP-MDS trained on a LASA shape beats its linear base on Vrmse.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)]

use gpmds::dynamics::{BaseDynamics, Dynamics, LinearDynamics};
use gpmds::lasa::parse_lasa;
use gpmds::metrics::vrmse;
use gpmds::model::{GpMds, ModelSettings};

const LASA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa");
const SCALE: f64 = 50.0;

/// A model trained in coordinates divided by `SCALE`, evaluated in the data's units.
struct Scaled<'a>(&'a dyn Dynamics, [f64; 2]);

impl Dynamics for Scaled<'_> {
    fn dim(&self) -> usize {
        2
    }
    fn attractor(&self) -> &[f64] {
        &self.1
    }
    fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
        self.0.velocity_into(&[x[0] / SCALE, x[1] / SCALE], out);
        out.iter_mut().for_each(|v| *v *= SCALE);
    }
}

#[test]
fn gpmds_beats_the_linear_base_on_lasa_shapes() {
    let dir = std::path::Path::new(LASA);
    if !dir.is_dir() {
        eprintln!("skipping: ../shared/lasa not found");
        return;
    }
    for name in ["NShape", "Sshape"] {
        let shape = parse_lasa(name, &std::fs::read(dir.join(format!("{name}.mat"))).unwrap()).unwrap();
        let base = BaseDynamics::Linear(LinearDynamics::planar(1.5, 0.0, [0.0, 0.0]).unwrap());
        let mut model = GpMds::new(base.clone(), ModelSettings::default()).unwrap();
        let mut offered = 0;
        for demo in &shape.demos {
            model.begin_stroke();
            for (p, v) in demo.pos.iter().zip(&demo.vel).step_by(5) {
                model.offer(&[p[0] / SCALE, p[1] / SCALE], &[v[0] / SCALE, v[1] / SCALE]).unwrap();
                offered += 1;
            }
        }
        let base_err = vrmse(&shape.demos, &Scaled(&base, [0.0, 0.0])).unwrap();
        let model_err = vrmse(&shape.demos, &Scaled(&model, [0.0, 0.0])).unwrap();
        eprintln!(
            "{name}: {} of {offered} samples selected; Vrmse base {base_err:.2}, GP-MDS {model_err:.2}",
            model.len()
        );
        assert!(model.len() < offered / 2, "selection kept {} of {offered}", model.len());
        assert!(model_err < 0.5 * base_err, "{name}: GP-MDS {model_err} vs base {base_err}");
    }
}
