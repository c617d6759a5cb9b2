//! The seed's incremental selection criterion and the decision record it produces.
//!
//! For a candidate with target `theta = (phi, kappa)` and the current GP prediction
//! `theta_hat = (phi_hat, kappa_hat)` at the same place:
//!
//! * speed error `J1 = |kappa - kappa_hat| / (1 + kappa)`,
//! * angle error `J2 = min_k |phi - phi_hat + 2 k pi|` (3-D: the angle of `R_hat^T R`).
//!
//! The candidate enters the GP if `J1 > J1_max` or `J2 > J2_max` (each test can be switched off).
//!
//! **Samples at rest.** Before either test, a sample slower than `rest_ratio |f(x)|`
//! ([`crate::model::ModelSettings::rest_ratio`], default 0.2), or, when the stroke's reference speed
//! `v` is known ([`crate::model::GpMds::set_stroke_speed`]: a recorded demonstration's median speed, in
//! `gpmds-eval` and in a session's [`crate::session::Operation::Demonstration`]), slower than `stroke_rest_ratio v`
//! ([`crate::model::ModelSettings::stroke_rest_ratio`], default 0.4), is rejected as [`Reason::AtRest`] and
//! contributes nothing, neither angle nor speed, and `J1`, `J2` are not computed for it. Such samples
//! are where a demonstration starts or stops (LASA's start at rest) or where the pen pauses: their
//! direction is noise, and `1 + kappa -> 0` makes `J1` unbounded, so the seed's criterion would select
//! nearly all of them and plant slow zones with random directions exactly where demonstrations begin.
//! A first-order system cannot reproduce a start from rest anyway (its speed is a function of `x`), so
//! nothing is lost for reproduction; speed-ups and slow-downs down to `rest_ratio` times the base speed
//! are still learned. Set `rest_ratio = 0` to recover the seed's rule.
//!
//! **A stroke's start.** With [`crate::model::ModelSettings::start_rest_ratio`] `r > 0` (default 0,
//! off; 0.8 in `gpmds-eval`'s held-out protocol) and a reference speed `v`, a stroke's first samples are
//! at rest too, until one moves at `r v` or faster: the acceleration from rest, where the pen turns
//! before it settles on its path. Over a base that already brings the neighbouring starts onto their
//! paths, those rows only turn the neighbours away (EVALUATION.md, "Held-out: the start of a
//! correction"); where the starts must be learnt (over a base far from the data) the rule stays off.
//!
//! **Funnel.** With [`crate::model::ModelSettings::funnel`] on, each sample that passes the rest test
//! brings virtual samples beside it ([`crate::model::FunnelParams`]); each is judged by the same `J1`
//! and `J2` against the model as it is then, and counted in [`Decision::funnel`].
//!
//! **Angle branch.** `J2` is a wrapped distance and cannot see which of the equal angles
//! `phi + 2 k pi` a target holds; the model chooses it by [`crate::model::AngleBranch`] before judging.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Selection thresholds. `None` switches a test off. Validate with [`SelectionParams::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SelectionParams {
    /// Speed-error threshold `J1_max` (dimensionless, default 0.3).
    pub j1_max: Option<f64>,
    /// Angle-error threshold `J2_max` in radians (default 10°).
    pub j2_max: Option<f64>,
    /// Ignore the demonstrated speed: targets get `kappa = 0` (only the direction is learned).
    pub direction_only: bool,
}

impl Default for SelectionParams {
    fn default() -> Self {
        Self { j1_max: Some(0.3), j2_max: Some(10f64.to_radians()), direction_only: false }
    }
}

impl SelectionParams {
    /// Validates: `J1_max` finite and `>= 0`, `J2_max` in `[0, pi]`.
    pub fn check(self) -> Result<Self> {
        if let Some(j1) = self.j1_max
            && !(j1.is_finite() && j1 >= 0.0)
        {
            return Err(Error::OutOfRange { what: "j1_max", value: j1, allowed: "finite and >= 0" });
        }
        if let Some(j2) = self.j2_max
            && !(0.0..=std::f64::consts::PI).contains(&j2)
        {
            return Err(Error::OutOfRange { what: "j2_max", value: j2, allowed: "0 <= j2_max <= pi" });
        }
        Ok(self)
    }

    /// Applies the criterion to measured errors (the GP must be non-empty; the first point is
    /// accepted by the caller).
    pub fn judge(&self, j1: f64, j2: f64) -> Reason {
        let speed = self.j1_max.is_some_and(|t| j1 > t);
        let angle = self.j2_max.is_some_and(|t| j2 > t);
        match (speed, angle) {
            (true, true) => Reason::SpeedAndAngleError,
            (true, false) => Reason::SpeedError,
            (false, true) => Reason::AngleError,
            (false, false) => Reason::WellPredicted,
        }
    }
}

/// Why a candidate was accepted or rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Reason {
    /// Accepted: the GP was empty.
    FirstPoint,
    /// Accepted: `J1 > J1_max`.
    SpeedError,
    /// Accepted: `J2 > J2_max`.
    AngleError,
    /// Accepted: both errors above their thresholds.
    SpeedAndAngleError,
    /// Rejected: the GP already predicts it within both thresholds.
    WellPredicted,
    /// Rejected: within the guard radius of the attractor.
    NearAttractor,
    /// Rejected: `|f(x)|` or `|xdot|` too small to define a rotation.
    CannotCompare,
    /// Rejected: inconsistent with its stroke neighbours.
    Outlier,
    /// Rejected: slower than `rest_ratio |f(x)|`, too slow to tell a direction (a pen at rest).
    AtRest,
}

impl Reason {
    /// True for the accepting reasons.
    pub fn accepts(self) -> bool {
        matches!(
            self,
            Reason::FirstPoint | Reason::SpeedError | Reason::AngleError | Reason::SpeedAndAngleError
        )
    }

    /// A short human-readable explanation.
    pub fn describe(self) -> &'static str {
        match self {
            Reason::FirstPoint => "accepted: first point",
            Reason::SpeedError => "accepted: speed error J1 above threshold",
            Reason::AngleError => "accepted: angle error J2 above threshold",
            Reason::SpeedAndAngleError => "accepted: J1 and J2 above thresholds",
            Reason::WellPredicted => "rejected: already well predicted",
            Reason::NearAttractor => "rejected: too close to the attractor",
            Reason::CannotCompare => "rejected: speed too small to compare directions",
            Reason::Outlier => "rejected: outlier against its stroke neighbours",
            Reason::AtRest => "rejected: at rest (too slow against the flow to tell a direction)",
        }
    }
}

/// The record of one offered sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Whether the sample entered the GP.
    pub accepted: bool,
    /// Speed error `J1` against the prediction before the decision (NaN when not computed).
    pub j1: f64,
    /// Angle error `J2` in radians (NaN when not computed).
    pub j2: f64,
    /// Why.
    pub reason: Reason,
    /// Index of a training point removed, if any: a conflicting point of an earlier stroke replaced by
    /// this one, an earlier stroke's funnel row it displaces, or the point the budget pruned.
    pub pruned: Option<usize>,
    /// Rows the funnel ([`crate::model::FunnelParams`]) added with this sample, after its own row.
    #[serde(default)]
    pub funnel: u8,
}

impl Decision {
    pub(crate) fn rejected(reason: Reason) -> Self {
        Self { accepted: false, j1: f64::NAN, j2: f64::NAN, reason, pruned: None, funnel: 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_and_switches() {
        let p = SelectionParams::default();
        assert_eq!(p.judge(0.31, 0.0), Reason::SpeedError);
        assert_eq!(p.judge(0.29, 0.2), Reason::AngleError);
        assert_eq!(p.judge(0.5, 0.5), Reason::SpeedAndAngleError);
        assert_eq!(p.judge(0.29, 0.17), Reason::WellPredicted);
        let angle_only = SelectionParams { j1_max: None, ..p };
        assert_eq!(angle_only.judge(10.0, 0.0), Reason::WellPredicted);
        assert!(SelectionParams { j2_max: Some(4.0), ..p }.check().is_err());
        assert!(SelectionParams { j1_max: Some(f64::NAN), ..p }.check().is_err());
        assert!(Reason::AngleError.accepts() && !Reason::Outlier.accepts());
    }
}
