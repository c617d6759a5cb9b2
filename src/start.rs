//! Where the interactive app and its benchmarks start: the original-dynamics choice (plain slider
//! values, checked by [`BaseSettings::build`]) and the model settings.

use crate::dynamics::{BaseDynamics, LinearDynamics, Preset, PresetDynamics};
use crate::model::ModelSettings;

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
/// world units.
pub fn app_model_settings() -> ModelSettings {
    let mut s = ModelSettings::default();
    s.gp.length_scale = 0.15;
    s
}
