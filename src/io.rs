//! JSON persistence of a whole model, with a format tag and version; loading validates everything.

use serde::{Deserialize, Serialize};

use crate::dynamics::{BaseDynamics, Dynamics};
use crate::error::{Error, Result};
use crate::model::{GpMds, ModelSettings};

/// Format tag written into every model file.
pub const MODEL_FORMAT: &str = "gpmds-model";
/// The model-file version this build writes and reads.
pub const MODEL_VERSION: u32 = 1;

/// One training point: position and target theta.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// Position (length D).
    pub x: Vec<f64>,
    /// Target theta (length 2 in 2-D, 4 in 3-D).
    pub theta: Vec<f64>,
}

/// The on-disk form of a [`GpMds`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Always [`MODEL_VERSION`] when written by this build.
    pub version: u32,
    /// Original dynamics.
    pub base: BaseDynamics,
    /// All settings.
    pub settings: ModelSettings,
    /// Training set in insertion order.
    pub training: Vec<TrainingRecord>,
}

/// Checks the format tag and version of a parsed file header.
pub(crate) fn check_header(format: &str, expected: &str, version: u32, supported: u32) -> Result<()> {
    if format != expected {
        return Err(Error::Format(format!("format tag is {format:?}, expected {expected:?}")));
    }
    if version != supported {
        return Err(Error::UnsupportedVersion { found: version, supported });
    }
    Ok(())
}

/// Parses JSON text into `T`, mapping serde's message (with line/column) to [`Error::Format`].
pub(crate) fn parse_json<T: for<'de> Deserialize<'de>>(text: &str) -> Result<T> {
    serde_json::from_str(text).map_err(|e| Error::Format(e.to_string()))
}

impl GpMds {
    /// The model as a [`ModelFile`].
    pub fn to_file(&self) -> ModelFile {
        let training = (0..self.len())
            .map(|i| {
                let (x, theta) = self.training_point(i);
                TrainingRecord { x: x.to_vec(), theta: theta.to_vec() }
            })
            .collect();
        ModelFile {
            format: MODEL_FORMAT.to_owned(),
            version: MODEL_VERSION,
            base: self.base().clone(),
            settings: *self.settings(),
            training,
        }
    }

    /// Pretty JSON of [`GpMds::to_file`].
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_file()).unwrap_or_default()
    }

    /// Rebuilds a model from a file: header, base dynamics (stability re-checked), settings and every
    /// training record are validated. Rebuilding adds the records in order and ends with
    /// [`GpMds::end_stroke`] (canonical weights), so predictions equal the saved model's bit for bit when
    /// it was saved at rest (after a completed stroke, as the session and the app save) and built by adds
    /// (a removal's downdated factor differs from a fresh one in rounding); otherwise they agree to within
    /// rounding (see [`crate::gp`]). O(M^3 / 3).
    pub fn from_file(file: ModelFile) -> Result<Self> {
        check_header(&file.format, MODEL_FORMAT, file.version, MODEL_VERSION)?;
        let mut model = GpMds::new(file.base, file.settings)?;
        let dim = model.dim();
        let n = model.modulation().theta_len();
        for (i, r) in file.training.iter().enumerate() {
            if r.x.len() != dim || r.theta.len() != n {
                return Err(Error::Format(format!(
                    "training record {i}: x has {} values and theta {}, expected {dim} and {n}",
                    r.x.len(),
                    r.theta.len()
                )));
            }
            model
                .insert_trained(&r.x, &r.theta)
                .map_err(|e| Error::Format(format!("training record {i}: {e}")))?;
        }
        model.end_stroke();
        Ok(model)
    }

    /// Parses and validates JSON written by [`GpMds::to_json`].
    pub fn from_json(text: &str) -> Result<Self> {
        Self::from_file(parse_json(text)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Preset, PresetDynamics};

    fn trained() -> GpMds {
        let base = BaseDynamics::Preset(PresetDynamics::new(Preset::Bend, [0.1, -0.2]).unwrap());
        let mut model = GpMds::new(base, ModelSettings::default()).unwrap();
        for k in 0..50 {
            let t = k as f64 * 0.05;
            model.offer(&[0.7 * t.cos(), 0.7 * t.sin()], &[-t.sin() / 3.0, t.cos()]).unwrap();
        }
        model.end_stroke();
        model
    }

    #[test]
    fn round_trip_is_exact() {
        let model = trained();
        let back = GpMds::from_json(&model.to_json()).unwrap();
        assert_eq!(back.to_file(), model.to_file());
        for x in [[0.3, 0.4], [-0.5, 0.7], [0.69, 0.05]] {
            assert_eq!(back.velocity(&x), model.velocity(&x));
        }
    }

    #[test]
    fn corrupt_files_are_typed_errors() {
        let good = trained().to_json();
        let cases = [
            good.replace("gpmds-model", "something-else"),
            good.replace("\"version\": 1", "\"version\": 99"),
            good[..good.len() / 2].to_owned(),
            good.replacen("\"length_scale\": 0.1", "\"length_scale\": -3.0", 1),
            "{}".to_owned(),
            "not json".to_owned(),
        ];
        for text in cases {
            assert!(GpMds::from_json(&text).is_err(), "accepted {:.80}", text);
        }
        assert!(matches!(
            GpMds::from_json(&good.replace("\"version\": 1", "\"version\": 99")),
            Err(Error::UnsupportedVersion { found: 99, .. })
        ));
        let mut file = trained().to_file();
        file.training[3].theta.push(1.0);
        assert!(matches!(GpMds::from_file(file), Err(Error::Format(_))));
        let mut file = trained().to_file();
        file.training[0].x[0] = f64::NAN;
        assert!(GpMds::from_file(file).is_err());
        let unstable = good.replacen("\"kind\": \"preset\"", "\"kind\": \"linear\"", 1);
        assert!(GpMds::from_json(&unstable).is_err());
    }
}
