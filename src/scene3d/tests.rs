use super::*;
use crate::dynamics::{BaseDynamics, LinearDynamics};
use crate::model::ModelSettings;

/// Runs `update` until the scene is current; returns the calls it took.
fn settle(scene: &mut Scene, model: &GpMds, fingerprint: u64, budget_ms: f64) -> usize {
    let starts = fig1::starts();
    for calls in 1..100_000 {
        scene.update(model, fingerprint, &starts, fig1::BOUNDS, budget_ms).unwrap();
        if scene.is_current(fingerprint) {
            return calls;
        }
    }
    panic!("the scene never became current");
}

#[test]
fn fig1_trajectories_split_into_reshaped_and_untouched_and_all_reach() {
    let session = fig1::session().unwrap();
    let mut scene = Scene::default();
    settle(&mut scene, session.model(), 1, 1e9);
    let status = scene.status(fig1::starts().len());
    assert_eq!(status.trajectories, fig1::starts().len());
    assert!(status.reshaped >= 4, "the ring above the spiral enters it: {status:?}");
    assert!(status.reshaped < status.trajectories, "far starts never do: {status:?}");
    assert_eq!(status.reached, status.trajectories, "{status:?}");
    // The ring's trajectories wind around z as the spiral does.
    let ring = &scene.trajectories()[0];
    let turned: f64 = ring
        .points
        .windows(2)
        .map(|w| w[0].truncate().perp_dot(w[1].truncate()).atan2(w[0].truncate().dot(w[1].truncate())))
        .sum();
    assert!(turned.abs() > std::f64::consts::TAU, "turned {turned} rad");
}

#[test]
fn the_influence_surface_encloses_the_demonstration() {
    let session = fig1::session().unwrap();
    let mut scene = Scene::default();
    settle(&mut scene, session.model(), 1, 1e9);
    let mesh = scene.mesh();
    assert!(mesh.triangles.len() > 100, "{} triangles", mesh.triangles.len());
    // Every selected sample lies where the variance is below the level, i.e. inside the surface.
    let gp = session.model().gp();
    let iso = ALTERED_VARIANCE * gp.params().signal_std.powi(2);
    for i in 0..gp.len() {
        assert!(gp.predict(gp.input(i)).unwrap().variance < iso);
    }
    // The surface stays within a few length scales of the data.
    let l = gp.params().length_scale;
    for p in &mesh.positions {
        let nearest =
            (0..gp.len()).map(|i| p.distance(DVec3::from_slice(gp.input(i)))).fold(f64::INFINITY, f64::min);
        assert!(nearest < 3.0 * l, "vertex {p} is {nearest} from the data");
    }
}

#[test]
fn spread_over_many_calls_the_scene_equals_the_one_call_build() {
    let session = fig1::session().unwrap();
    let mut once = Scene::default();
    settle(&mut once, session.model(), 7, 1e9);
    let mut spread = Scene::default();
    let calls = settle(&mut spread, session.model(), 7, 0.0);
    assert!(calls > 10, "{calls} calls");
    assert_eq!(once.trajectories(), spread.trajectories());
    assert_eq!(once.mesh(), spread.mesh());
}

#[test]
fn a_new_fingerprint_keeps_the_old_picture_until_the_new_one_is_complete() {
    let session = fig1::session().unwrap();
    let empty = fig1::empty_session().unwrap();
    let mut scene = Scene::default();
    settle(&mut scene, session.model(), 1, 1e9);
    let triangles = scene.mesh().triangles.len();
    scene.update(empty.model(), 2, &fig1::starts(), fig1::BOUNDS, 0.0).unwrap();
    assert!(!scene.is_current(2));
    assert_eq!(scene.mesh().triangles.len(), triangles, "old surface stays meanwhile");
    settle(&mut scene, empty.model(), 2, 1e9);
    assert!(scene.mesh().is_empty(), "no data, no surface");
    assert_eq!(scene.status(1).reshaped, 0);
}

#[test]
fn a_planar_model_is_refused() {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
    let model = GpMds::new(base, ModelSettings::default()).unwrap();
    let mut scene = Scene::default();
    let err = scene.update(&model, 1, &[[0.0; 3]], fig1::BOUNDS, 1.0).unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { expected: 3, got: 2, .. }), "{err}");
    assert!(scene.trajectories().is_empty());
}
