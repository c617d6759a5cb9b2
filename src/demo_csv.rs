//! A small open text format for user recordings, one sample per row:
//!
//! ```text
//! demo,t,x,y
//! 0,0.00,-40.0,12.5
//! 0,0.01,-39.2,12.1
//! 1,0.00,-38.0,20.0
//! ```
//!
//! - The header is `demo,t,x,y` (planar) or `demo,t,x,y,z` (spatial), case-insensitive.
//! - `demo` is any non-empty label; rows with the same label form one demonstration, in row order.
//!   Demonstrations are returned in order of their label's first appearance (rows of different
//!   demonstrations may interleave).
//! - `t` must strictly increase within a demonstration; every value must be a finite decimal number;
//!   each demonstration needs at least [`MIN_SAMPLES`] rows.
//! - Blank lines and lines starting with `#` are ignored; fields may be padded with spaces; `\r\n` is fine.
//!
//! Velocities are not stored: they are estimated by [`central_differences`] (central differences on `t`
//! inside, one-sided at the ends).

use std::collections::HashMap;
use std::fmt::Write as _;

use thiserror::Error;

use crate::recorded::{Demonstration, Demonstration2, Demonstration3, central_differences};

/// Fewest samples a demonstration may have (a velocity needs two).
pub const MIN_SAMPLES: usize = 2;

/// Coordinate column names, in order.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The demonstrations of one CSV file, planar or spatial according to its header.
#[derive(Debug, Clone, PartialEq)]
pub enum CsvDemos {
    /// Header `demo,t,x,y`.
    Planar(Vec<Demonstration2>),
    /// Header `demo,t,x,y,z`.
    Spatial(Vec<Demonstration3>),
}

impl CsvDemos {
    /// Spatial dimension: 2 or 3.
    pub fn dim(&self) -> usize {
        match self {
            CsvDemos::Planar(_) => 2,
            CsvDemos::Spatial(_) => 3,
        }
    }

    /// Number of demonstrations.
    pub fn len(&self) -> usize {
        match self {
            CsvDemos::Planar(d) => d.len(),
            CsvDemos::Spatial(d) => d.len(),
        }
    }

    /// Whether there are no demonstrations (never true for a parsed file).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Why a CSV recording could not be read. Lines and columns are 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CsvError {
    /// The input is not UTF-8.
    #[error("not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 {
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// No header line (the input is empty, blank or only comments).
    #[error("empty file: expected a header `demo,t,x,y` or `demo,t,x,y,z`")]
    Empty,
    /// The first non-blank line is not a recognised header.
    #[error("line {line}: header is `{found}`, expected `demo,t,x,y` or `demo,t,x,y,z`")]
    BadHeader {
        /// Line number.
        line: usize,
        /// The header as written.
        found: String,
    },
    /// A row has the wrong number of fields.
    #[error("line {line}: expected {expected} comma-separated fields, found {found}")]
    FieldCount {
        /// Line number.
        line: usize,
        /// Fields required by the header.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// The `demo` field is empty.
    #[error("line {line}, column 1 (demo): empty demonstration label")]
    EmptyLabel {
        /// Line number.
        line: usize,
    },
    /// A field is not a number.
    #[error("line {line}, column {column} ({name}): `{text}` is not a number")]
    NotANumber {
        /// Line number.
        line: usize,
        /// Column number.
        column: usize,
        /// Column name.
        name: &'static str,
        /// The field as written.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("line {line}, column {column} ({name}): `{text}` is not finite")]
    NonFinite {
        /// Line number.
        line: usize,
        /// Column number.
        column: usize,
        /// Column name.
        name: &'static str,
        /// The field as written.
        text: String,
    },
    /// Time does not strictly increase within a demonstration.
    #[error(
        "line {line}, column 2 (t): demo `{demo}` has t = {t} after t = {prev}; t must strictly increase"
    )]
    TimeNotIncreasing {
        /// Line number.
        line: usize,
        /// Demonstration label.
        demo: String,
        /// Previous time of that demonstration.
        prev: f64,
        /// This row's time.
        t: f64,
    },
    /// The header is not followed by any sample.
    #[error("no samples after the header")]
    NoSamples,
    /// A demonstration has fewer than [`MIN_SAMPLES`] rows.
    #[error("demo `{demo}` has {found} sample(s), need at least {needed}")]
    TooFewSamples {
        /// Demonstration label.
        demo: String,
        /// Rows found.
        found: usize,
        /// Rows required.
        needed: usize,
    },
}

/// [`parse_csv`] on raw bytes, which must be UTF-8.
pub fn parse_csv_bytes(bytes: &[u8]) -> Result<CsvDemos, CsvError> {
    let text = std::str::from_utf8(bytes).map_err(|e| CsvError::NotUtf8 { offset: e.valid_up_to() })?;
    parse_csv(text)
}

/// Parses a recording in the format described in the [module docs](self) and estimates velocities.
/// Cost O(rows).
///
/// ```
/// use gpmds::demo_csv::{CsvDemos, parse_csv};
/// let CsvDemos::Planar(demos) = parse_csv("demo,t,x,y\na,0,0,0\na,1,2,0\n")? else {
///     return Err("expected a planar file".into());
/// };
/// assert_eq!(demos[0].vel, vec![[2.0, 0.0], [2.0, 0.0]]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn parse_csv(text: &str) -> Result<CsvDemos, CsvError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(CsvError::Empty);
    };
    let names: Vec<String> = header.split(',').map(|f| f.trim().to_ascii_lowercase()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    match names.as_slice() {
        ["demo", "t", "x", "y"] => Ok(CsvDemos::Planar(parse_rows::<2>(lines)?)),
        ["demo", "t", "x", "y", "z"] => Ok(CsvDemos::Spatial(parse_rows::<3>(lines)?)),
        _ => Err(CsvError::BadHeader { line: header_line, found: header.to_owned() }),
    }
}

/// One demonstration being collected.
struct Group<const D: usize> {
    label: String,
    t: Vec<f64>,
    pos: Vec<[f64; D]>,
}

/// Parses the data rows `(line number, trimmed text)` of a `D`-dimensional file.
fn parse_rows<'a, const D: usize>(
    rows: impl Iterator<Item = (usize, &'a str)>,
) -> Result<Vec<Demonstration<D>>, CsvError> {
    let mut groups: Vec<Group<D>> = Vec::new();
    let mut index: HashMap<&'a str, usize> = HashMap::new();
    for (line, row) in rows {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != D + 2 {
            return Err(CsvError::FieldCount { line, expected: D + 2, found: fields.len() });
        }
        let label = fields[0];
        if label.is_empty() {
            return Err(CsvError::EmptyLabel { line });
        }
        let number = |column: usize, name: &'static str| -> Result<f64, CsvError> {
            let text = fields[column - 1];
            let Ok(value) = text.parse::<f64>() else {
                return Err(CsvError::NotANumber { line, column, name, text: text.to_owned() });
            };
            if !value.is_finite() {
                return Err(CsvError::NonFinite { line, column, name, text: text.to_owned() });
            }
            Ok(value)
        };
        let t = number(2, "t")?;
        let mut x = [0.0; D];
        for (k, xk) in x.iter_mut().enumerate() {
            *xk = number(k + 3, AXES[k])?;
        }
        let g = *index.entry(label).or_insert_with(|| {
            groups.push(Group { label: label.to_owned(), t: Vec::new(), pos: Vec::new() });
            groups.len() - 1
        });
        let group = &mut groups[g];
        if let Some(&prev) = group.t.last()
            && t <= prev
        {
            return Err(CsvError::TimeNotIncreasing { line, demo: group.label.clone(), prev, t });
        }
        group.t.push(t);
        group.pos.push(x);
    }
    if groups.is_empty() {
        return Err(CsvError::NoSamples);
    }
    groups
        .into_iter()
        .map(|g| {
            if g.t.len() < MIN_SAMPLES {
                return Err(CsvError::TooFewSamples { demo: g.label, found: g.t.len(), needed: MIN_SAMPLES });
            }
            let vel = central_differences(&g.t, &g.pos);
            Ok(Demonstration { t: g.t, pos: g.pos, vel, acc: None })
        })
        .collect()
}

/// Writes demonstrations in the format of the [module docs](self), labelled `0, 1, …`, with the
/// shortest decimal form of each `f64` (so [`parse_csv`] reads back exactly the same `t` and `pos`;
/// velocities are re-estimated). Columns are `x, y, z` for `D <= 3` and `x1, x2, …` beyond (which
/// [`parse_csv`] does not read). Cost O(total samples).
pub fn write_csv<const D: usize>(demos: &[Demonstration<D>]) -> String {
    let mut out = String::from("demo,t");
    for k in 0..D {
        match AXES.get(k) {
            Some(a) if D <= AXES.len() => {
                out.push(',');
                out.push_str(a);
            }
            _ => {
                let _ = write!(out, ",x{}", k + 1);
            }
        }
    }
    out.push('\n');
    for (id, demo) in demos.iter().enumerate() {
        for (t, x) in demo.t.iter().zip(&demo.pos) {
            let _ = write!(out, "{id},{t}");
            for v in x {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
    }
    out
}
