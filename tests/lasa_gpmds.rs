//! End to end on real handwriting: GP-MDS trained on a LASA shape beats its linear base on Vrmse.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)]

use gpmds::dynamics::{BaseDynamics, LinearDynamics};
use gpmds::lasa::parse_lasa;
use gpmds::metrics::vrmse;
use gpmds::model::{GpMds, ModelSettings};
use gpmds::scaling::Scaled;

const LASA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa");
const SCALE: f64 = 50.0;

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
        let model_len = model.len();
        let base_err = vrmse(&shape.demos, &Scaled::new(base, SCALE, vec![0.0, 0.0]).unwrap()).unwrap();
        let model_err = vrmse(&shape.demos, &Scaled::new(model, SCALE, vec![0.0, 0.0]).unwrap()).unwrap();
        eprintln!(
            "{name}: {model_len} of {offered} samples selected; Vrmse base {base_err:.2}, GP-MDS {model_err:.2}"
        );
        assert!(model_len < offered / 2, "selection kept {model_len} of {offered}");
        assert!(model_err < 0.5 * base_err, "{name}: GP-MDS {model_err} vs base {base_err}");
    }
}
