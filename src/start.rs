//! Where the interactive app and its benchmarks start: the original-dynamics choice (plain slider
//! values, checked by [`BaseSettings::build`]), the model sliders ([`ModelSliders`], checked by the
//! model) and the starting model settings.

use crate::dynamics::{BaseDynamics, LinearDynamics, Preset, PresetDynamics};
use crate::gp::GpParams;
use crate::model::{Budget, ModelSettings, PruneRule};

/// Which family of original dynamics is selected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// `xdot = A (x - x*)` from the rate and swirl sliders.
    Linear,
    /// One of the nonlinear presets.
    Preset(Preset),
}

impl BaseKind {
    /// The family's name, as the panel shows it.
    pub fn label(self) -> &'static str {
        match self {
            BaseKind::Linear => "linear",
            BaseKind::Preset(p) => p.label(),
        }
    }
}

/// Slider values for the original dynamics (unchecked: [`BaseSettings::build`] validates them).
///
/// Equality is of the system they describe, floats compared bit for bit: the rate and swirl of a
/// preset (unused) do not count, and a NaN equals itself, so an absurd value cannot make the panel
/// report a change every frame (which would re-apply the base, and end the stroke, every frame).
#[derive(Debug, Clone, Copy)]
pub struct BaseSettings {
    /// Family.
    pub kind: BaseKind,
    /// Contraction rate (1/s) of the linear system, > 0.
    pub rate: f64,
    /// Swirl angle in degrees (|swirl| < 90); 0 is a node, larger spirals more.
    pub swirl_deg: f64,
    /// The attractor x*.
    pub attractor: [f64; 2],
}

impl PartialEq for BaseSettings {
    fn eq(&self, other: &Self) -> bool {
        let linear_same = || same_bits(self.rate, other.rate) && same_bits(self.swirl_deg, other.swirl_deg);
        self.kind == other.kind
            && same_bits(self.attractor[0], other.attractor[0])
            && same_bits(self.attractor[1], other.attractor[1])
            && (self.kind != BaseKind::Linear || linear_same())
    }
}

/// Float equality for change detection: bit for bit (NaN equals itself, -0 differs from 0).
pub fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

impl Default for BaseSettings {
    fn default() -> Self {
        Self { kind: BaseKind::Linear, rate: 1.0, swirl_deg: 30.0, attractor: [0.0, 0.0] }
    }
}

impl BaseSettings {
    /// The checked dynamics; errors are the core's (e.g. a swirl of +-90 degrees). Cost O(1).
    pub fn build(&self) -> crate::Result<BaseDynamics> {
        Ok(match self.kind {
            BaseKind::Linear => BaseDynamics::Linear(LinearDynamics::planar(
                self.rate,
                self.swirl_deg.to_radians(),
                self.attractor,
            )?),
            BaseKind::Preset(p) => BaseDynamics::Preset(PresetDynamics::new(p, self.attractor)?),
        })
    }
}

/// The app's starting model settings: the core defaults with a length scale suited to a view of a few
/// world units, and the funnel on (strokes attract the paths next to them; EVALUATION.md).
pub fn app_model_settings() -> ModelSettings {
    let mut s = ModelSettings::default();
    s.gp.length_scale = 0.15;
    s.funnel = Some(crate::model::FunnelParams::default());
    s
}

/// Slider values for the model (unchecked; the core validates them). Equality compares floats bit
/// for bit, as for [`BaseSettings`].
#[derive(Debug, Clone, Copy)]
pub struct ModelSliders {
    /// GP length scale l.
    pub length_scale: f64,
    /// GP signal std sigma_f.
    pub signal_std: f64,
    /// GP noise std sigma_n.
    pub noise_std: f64,
    /// J1 test on.
    pub j1_on: bool,
    /// J1 threshold.
    pub j1: f64,
    /// J2 test on.
    pub j2_on: bool,
    /// J2 threshold in degrees.
    pub j2_deg: f64,
    /// Learn directions only (kappa = 0).
    pub direction_only: bool,
    /// The funnel on ([`crate::model::FunnelParams`], its default shape).
    pub funnel_on: bool,
    /// Cap the training set.
    pub budget_on: bool,
    /// Largest M.
    pub max_points: usize,
    /// Pruning rule.
    pub prune: PruneRule,
    /// Speed floor.
    pub speed_floor: f64,
    /// Inner blend radius (M = I inside).
    pub blend_inner: f64,
    /// Outer blend radius (full modulation outside).
    pub blend_outer: f64,
}

impl PartialEq for ModelSliders {
    fn eq(&self, o: &Self) -> bool {
        let floats = [
            (self.length_scale, o.length_scale),
            (self.signal_std, o.signal_std),
            (self.noise_std, o.noise_std),
            (self.j1, o.j1),
            (self.j2_deg, o.j2_deg),
            (self.speed_floor, o.speed_floor),
            (self.blend_inner, o.blend_inner),
            (self.blend_outer, o.blend_outer),
        ];
        floats.iter().all(|&(a, b)| same_bits(a, b))
            && (self.j1_on, self.j2_on, self.direction_only, self.budget_on, self.funnel_on)
                == (o.j1_on, o.j2_on, o.direction_only, o.budget_on, o.funnel_on)
            && (self.max_points, self.prune) == (o.max_points, o.prune)
    }
}

impl Default for ModelSliders {
    fn default() -> Self {
        Self::from_settings(&app_model_settings())
    }
}

impl ModelSliders {
    /// The sliders showing `s`.
    pub fn from_settings(s: &ModelSettings) -> Self {
        Self {
            length_scale: s.gp.length_scale,
            signal_std: s.gp.signal_std,
            noise_std: s.gp.noise_std,
            j1_on: s.selection.j1_max.is_some(),
            j1: s.selection.j1_max.unwrap_or(0.3),
            j2_on: s.selection.j2_max.is_some(),
            j2_deg: s.selection.j2_max.map_or(10.0, f64::to_degrees),
            direction_only: s.selection.direction_only,
            funnel_on: s.funnel.is_some(),
            budget_on: s.budget.is_some(),
            max_points: s.budget.map_or(1000, |b| b.max_points),
            prune: s.budget.map_or(PruneRule::OldestNearby, |b| b.rule),
            speed_floor: s.guards.speed_floor,
            blend_inner: s.guards.blend_inner,
            blend_outer: s.guards.blend_outer,
        }
    }

    /// Settings from the sliders over `current` (fields without a slider are kept). Unchecked.
    pub fn settings(&self, current: &ModelSettings) -> ModelSettings {
        let mut s = *current;
        s.gp = GpParams {
            length_scale: self.length_scale,
            signal_std: self.signal_std,
            noise_std: self.noise_std,
        };
        s.selection.j1_max = self.j1_on.then_some(self.j1);
        s.selection.j2_max = self.j2_on.then_some(self.j2_deg.to_radians());
        s.selection.direction_only = self.direction_only;
        s.funnel = self.funnel_on.then(|| current.funnel.unwrap_or_default());
        s.budget = self.budget_on.then_some(Budget { max_points: self.max_points, rule: self.prune });
        s.guards.speed_floor = self.speed_floor;
        s.guards.blend_inner = self.blend_inner;
        s.guards.blend_outer = self.blend_outer;
        s
    }
}
