//! The LASA handwriting data set (Khansari-Zadeh & Billard, 2011): one MAT-file per shape with
//! variables `dt` (mean time step) and `demos` (a 1x7 cell of structs with fields `pos` 2xN, `t` 1xN,
//! `vel` 2xN, `acc` 2xN and `dt`; N = 1000, target at the origin).
//!
//! All 30 files of version 2.0, including the four `Multi_Models_*` shapes, have exactly this layout
//! (each with 7 demonstrations); the parser also accepts a 1xK struct array in place of the cell and any
//! K >= 1, N >= 2. The data's licence forbids redistribution: the app and tests read a local copy only.

use thiserror::Error;

use crate::mat::{MatError, MatValue, read_mat};
use crate::recorded::Demonstration2;

/// File stems of the 30 shapes of LASA handwriting data set version 2.0.
pub const SHAPE_NAMES: [&str; 30] = [
    "Angle",
    "BendedLine",
    "CShape",
    "DoubleBendedLine",
    "GShape",
    "heee",
    "JShape",
    "JShape_2",
    "Khamesh",
    "Leaf_1",
    "Leaf_2",
    "Line",
    "LShape",
    "NShape",
    "PShape",
    "RShape",
    "Saeghe",
    "Sharpc",
    "Sine",
    "Snake",
    "Spoon",
    "Sshape",
    "Trapezoid",
    "Worm",
    "WShape",
    "Zshape",
    "Multi_Models_1",
    "Multi_Models_2",
    "Multi_Models_3",
    "Multi_Models_4",
];

/// One LASA shape: its demonstrations in data-set units (millimetres on the tablet), target at (0, 0).
#[derive(Debug, Clone, PartialEq)]
pub struct LasaShape {
    /// Shape name (the caller's label, usually the file stem).
    pub name: String,
    /// The file's mean time step in seconds (`dt` variable).
    pub dt: f64,
    /// The demonstrations, in file order; positions, recorded velocities and accelerations.
    pub demos: Vec<Demonstration2>,
}

/// Why a MAT-file is not a LASA shape.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LasaError {
    /// The bytes are not a readable MAT-file.
    #[error(transparent)]
    Mat(#[from] MatError),
    /// A top-level variable is missing.
    #[error("variable `{0}` not found in the file")]
    MissingVariable(&'static str),
    /// A value has the wrong MATLAB kind.
    #[error("{what} should be a {expected} array, found {found}")]
    WrongKind {
        /// Which value.
        what: String,
        /// Kind required.
        expected: &'static str,
        /// Kind found.
        found: &'static str,
    },
    /// A demonstration lacks a field.
    #[error("demonstration {demo} has no field `{field}`")]
    MissingField {
        /// Demonstration index (0-based).
        demo: usize,
        /// The missing field.
        field: &'static str,
    },
    /// A value has the wrong dimensions.
    #[error("{what} has dimensions {found:?}, expected {expected}")]
    Shape {
        /// Which value.
        what: String,
        /// Required shape in words.
        expected: String,
        /// Dimensions found.
        found: Vec<usize>,
    },
    /// A value is NaN or infinite, or `dt` is not positive.
    #[error("{what} has invalid value {value} at index {index}")]
    BadValue {
        /// Which value.
        what: String,
        /// Column-major index of the offending entry.
        index: usize,
        /// The entry.
        value: f64,
    },
    /// Sample times do not strictly increase.
    #[error("demonstration {demo}: t[{index}] = {t} does not exceed t[{}] = {prev}", index - 1)]
    TimeNotIncreasing {
        /// Demonstration index.
        demo: usize,
        /// Sample index (>= 1).
        index: usize,
        /// Previous time.
        prev: f64,
        /// This time.
        t: f64,
    },
    /// The `demos` variable holds no demonstration.
    #[error("`demos` holds no demonstration")]
    NoDemos,
}

/// Parses one LASA shape file (`bytes` = the whole `.mat` file) and labels it `name`.
///
/// Checks: `dt` is a finite positive scalar; every demonstration has `pos` and `vel` of shape 2xN,
/// `t` of N entries (N >= 2, the same within a demonstration), optional `acc` 2xN, all finite, `t`
/// strictly increasing. Cost O(file size).
pub fn parse_lasa(name: &str, bytes: &[u8]) -> Result<LasaShape, LasaError> {
    let vars = read_mat(bytes)?;
    let find = |var: &'static str| {
        vars.iter().find(|(n, _)| n == var).map(|(_, v)| v).ok_or(LasaError::MissingVariable(var))
    };
    let dt_value = find("dt")?;
    let Some(dt) = dt_value.as_scalar() else {
        return Err(LasaError::Shape {
            what: "dt".into(),
            expected: "a real 1x1 numeric".into(),
            found: dt_value.dims().to_vec(),
        });
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(LasaError::BadValue { what: "dt".into(), index: 0, value: dt });
    }
    let demos_value = find("demos")?;
    let structs: Vec<&MatValue> = match demos_value {
        MatValue::Cell { items, .. } => items.iter().collect(),
        MatValue::Struct { .. } => (0..demos_value.numel()).map(|_| demos_value).collect(),
        other => {
            return Err(LasaError::WrongKind {
                what: "demos".into(),
                expected: "cell or struct",
                found: other.kind(),
            });
        }
    };
    if structs.is_empty() {
        return Err(LasaError::NoDemos);
    }
    let index_in_array = matches!(demos_value, MatValue::Struct { .. });
    let demos = structs
        .iter()
        .enumerate()
        .map(|(k, s)| parse_demo(k, s, if index_in_array { k } else { 0 }))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(LasaShape { name: name.to_owned(), dt, demos })
}

/// Dimensions and column-major data of a numeric array.
type NumericView<'a> = (&'a [usize], &'a [f64]);

/// Reads demonstration `k`, element `element` of the struct `s`.
fn parse_demo(k: usize, s: &MatValue, element: usize) -> Result<Demonstration2, LasaError> {
    if !matches!(s, MatValue::Struct { .. }) {
        return Err(LasaError::WrongKind {
            what: format!("demos{{{k}}}"),
            expected: "struct",
            found: s.kind(),
        });
    }
    let field = |name: &'static str| s.field_of(element, name);
    let numeric = |name: &'static str| -> Result<Option<NumericView<'_>>, LasaError> {
        let Some(v) = field(name) else { return Ok(None) };
        let Some(pair) = v.as_numeric() else {
            return Err(LasaError::WrongKind {
                what: format!("demos{{{k}}}.{name}"),
                expected: "numeric",
                found: v.kind(),
            });
        };
        let what = || format!("demos{{{k}}}.{name}");
        if let Some((index, &value)) = pair.1.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LasaError::BadValue { what: what(), index, value });
        }
        Ok(Some(pair))
    };
    let Some((t_dims, t)) = numeric("t")? else {
        return Err(LasaError::MissingField { demo: k, field: "t" });
    };
    let n = t.len();
    let is_vector = t_dims.len() == 2 && (t_dims[0] == 1 || t_dims[1] == 1);
    if !is_vector || n < 2 {
        return Err(LasaError::Shape {
            what: format!("demos{{{k}}}.t"),
            expected: "a 1xN vector with N >= 2".into(),
            found: t_dims.to_vec(),
        });
    }
    if let Some(i) = (1..n).find(|&i| t[i] <= t[i - 1]) {
        return Err(LasaError::TimeNotIncreasing { demo: k, index: i, prev: t[i - 1], t: t[i] });
    }
    let planar = |name: &'static str| -> Result<Option<Vec<[f64; 2]>>, LasaError> {
        let Some((dims, data)) = numeric(name)? else { return Ok(None) };
        if dims != [2, n] {
            return Err(LasaError::Shape {
                what: format!("demos{{{k}}}.{name}"),
                expected: format!("2x{n} (matching t)"),
                found: dims.to_vec(),
            });
        }
        Ok(Some(data.chunks_exact(2).map(|c| [c[0], c[1]]).collect()))
    };
    let Some(pos) = planar("pos")? else { return Err(LasaError::MissingField { demo: k, field: "pos" }) };
    let Some(vel) = planar("vel")? else { return Err(LasaError::MissingField { demo: k, field: "vel" }) };
    let acc = planar("acc")?;
    Ok(Demonstration2 { t: t.to_vec(), pos, vel, acc })
}
