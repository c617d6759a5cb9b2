//! Tests of the repair offer ([`GpMds::offer_repair`]).

use super::*;
use crate::dynamics::LinearDynamics;

/// `xdot = -x`: at `(1, y)` the base moves left.
fn linear() -> BaseDynamics {
    BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap())
}

/// The angle between the reshaped flow at `x` and `v`.
fn flow_error(model: &GpMds, x: &[f64; 2], v: &[f64; 2]) -> f64 {
    angle_between(&model.velocity(x), v).unwrap()
}

/// A model that learnt a stroke turning the flow upwards along `x = 1.05`, next to `(1, 0)` where the
/// base alone points the way the sample `(1, 0), (-1, 0)` does.
fn turned() -> GpMds {
    let mut model = GpMds::new(linear(), ModelSettings::default()).unwrap();
    model.begin_stroke();
    for i in 0..8 {
        let y = -0.1 + 0.03 * f64::from(i);
        model.offer(&[1.05, y], &[0.0, 1.0]).unwrap();
    }
    model.end_stroke();
    model
}

#[test]
fn a_sample_the_base_reproduced_and_later_rows_turned_away_is_learnt_again_without_funnel_rows() {
    let mut model = turned();
    let (x, v) = ([1.0, 0.0], [-1.0, 0.0]);
    assert!(angle_between(&model.base().velocity(&x), &v).unwrap() < 1e-12);
    let j2 = model.settings().selection.j2_max.unwrap();
    assert!(flow_error(&model, &x, &v) > j2, "the stroke beside it turned the flow at the sample");
    let rows = model.len();
    model.begin_stroke();
    let decision = model.offer_repair(&x, &v).unwrap().expect("a damaged sample is offered");
    assert!(decision.accepted && decision.funnel == 0, "{decision:?}");
    assert_eq!(model.len(), rows + 1, "one row, no funnel rows");
    assert!(flow_error(&model, &x, &v) < j2, "repaired: {}", flow_error(&model, &x, &v));
}

#[test]
fn samples_that_are_not_damaged_leave_the_model_alone() {
    let mut model = turned();
    let revision = model.revision();
    // Far from the stroke the reshaped flow is the base's, which already points the sample's way.
    assert!(model.offer_repair(&[-1.0, -1.0], &[1.0, 1.0]).unwrap().is_none());
    // The base is off by 90 degrees there: that is learning, for `offer`, not a repair.
    assert!(model.offer_repair(&[-1.0, -1.0], &[-1.0, 1.0]).unwrap().is_none());
    // Where the stroke itself was learnt, the flow follows it.
    assert!(model.offer_repair(&[1.05, 0.02], &[0.0, 1.0]).unwrap().is_none());
    // A sample at rest or a zero base velocity defines no direction.
    assert!(model.offer_repair(&[1.0, 0.0], &[0.0, 0.0]).unwrap().is_none());
    assert_eq!(model.revision(), revision);
}

#[test]
fn without_j2_nothing_is_a_repair_and_bad_input_is_refused() {
    let mut model = turned();
    let revision = model.revision();
    assert!(model.offer_repair(&[1.0, f64::NAN], &[-1.0, 0.0]).is_err());
    assert!(model.offer_repair(&[1.0], &[-1.0, 0.0]).is_err());
    assert_eq!(model.revision(), revision, "refused input changes nothing");
    let mut settings = *model.settings();
    settings.selection.j2_max = None;
    model.set_settings(settings).unwrap();
    let rows = model.len();
    assert!(model.offer_repair(&[1.0, 0.0], &[-1.0, 0.0]).unwrap().is_none());
    assert_eq!(model.len(), rows);
}

#[test]
fn the_angle_between_vectors_is_unsigned_and_refuses_zero_vectors() {
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(angle_between(&[1.0, 0.0], &[0.0, 2.0]).unwrap(), std::f64::consts::FRAC_PI_2));
    assert!(close(angle_between(&[1.0, 0.0], &[0.0, -2.0]).unwrap(), std::f64::consts::FRAC_PI_2));
    assert!(close(angle_between(&[1.0, 0.0], &[-3.0, 0.0]).unwrap(), std::f64::consts::PI));
    assert!(close(angle_between(&[1.0, 1.0, 0.0], &[0.0, 0.0, 5.0]).unwrap(), std::f64::consts::FRAC_PI_2));
    assert!(angle_between(&[0.0, 0.0], &[1.0, 0.0]).is_none());
    assert!(angle_between(&[1.0, f64::NAN], &[1.0, 0.0]).is_none());
}
