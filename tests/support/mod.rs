//! Test-only MAT-file writer and synthetic LASA-like data (never derived from the real data set).
#![allow(dead_code)]

use std::cell::Cell;
use std::io::Write as _;

use gpmds::mat::{MatValue, NumericClass};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed, TestRunner};

/// Byte order and compression of a synthetic file.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    pub big_endian: bool,
    pub compress: bool,
}

pub const PLAIN: Layout = Layout { big_endian: false, compress: false };
pub const COMPRESSED: Layout = Layout { big_endian: false, compress: true };

fn u32b(v: u32, be: bool) -> [u8; 4] {
    if be { v.to_be_bytes() } else { v.to_le_bytes() }
}

/// Appends one data element; small form when it fits in 4 bytes and `small` is allowed.
fn element(out: &mut Vec<u8>, ty: u32, data: &[u8], be: bool, small: bool) {
    if small && data.len() <= 4 && !data.is_empty() {
        out.extend_from_slice(&u32b(((data.len() as u32) << 16) | ty, be));
        out.extend_from_slice(data);
        out.resize(out.len() + 4 - data.len(), 0);
        return;
    }
    out.extend_from_slice(&u32b(ty, be));
    out.extend_from_slice(&u32b(data.len() as u32, be));
    out.extend_from_slice(data);
    out.resize(out.len().div_ceil(8) * 8, 0);
}

fn class_code(c: NumericClass) -> (u32, u32) {
    // (mx class, mi type used for the data)
    match c {
        NumericClass::Double => (6, 9),
        NumericClass::Single => (7, 7),
        NumericClass::Int8 => (8, 1),
        NumericClass::UInt8 | NumericClass::Logical => (9, 2),
        NumericClass::Int16 => (10, 3),
        NumericClass::UInt16 => (11, 4),
        NumericClass::Int32 => (12, 5),
        NumericClass::UInt32 => (13, 6),
        NumericClass::Int64 => (14, 12),
        NumericClass::UInt64 => (15, 13),
    }
}

fn encode_numbers(values: &[f64], mi: u32, be: bool) -> Vec<u8> {
    let mut out = Vec::new();
    for &v in values {
        let bytes: Vec<u8> = match (mi, be) {
            (9, false) => v.to_le_bytes().to_vec(),
            (9, true) => v.to_be_bytes().to_vec(),
            (7, false) => (v as f32).to_le_bytes().to_vec(),
            (7, true) => (v as f32).to_be_bytes().to_vec(),
            (1, _) => vec![v as i8 as u8],
            (2, _) => vec![v as u8],
            (3, false) => (v as i16).to_le_bytes().to_vec(),
            (3, true) => (v as i16).to_be_bytes().to_vec(),
            (4, false) => (v as u16).to_le_bytes().to_vec(),
            (4, true) => (v as u16).to_be_bytes().to_vec(),
            (5, false) => (v as i32).to_le_bytes().to_vec(),
            (5, true) => (v as i32).to_be_bytes().to_vec(),
            (6, false) => (v as u32).to_le_bytes().to_vec(),
            (6, true) => (v as u32).to_be_bytes().to_vec(),
            (12, false) => (v as i64).to_le_bytes().to_vec(),
            (12, true) => (v as i64).to_be_bytes().to_vec(),
            (_, false) => (v as u64).to_le_bytes().to_vec(),
            (_, true) => (v as u64).to_be_bytes().to_vec(),
        };
        out.extend_from_slice(&bytes);
    }
    out
}

/// The body (sub-elements) of one miMATRIX element.
pub fn matrix_body(name: &str, v: &MatValue, be: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let (class, flags_extra) = match v {
        MatValue::Numeric { class, imag, .. } => {
            let mut extra = 0;
            if imag.is_some() {
                extra |= 0x0800;
            }
            if *class == NumericClass::Logical {
                extra |= 0x0200;
            }
            (class_code(*class).0, extra)
        }
        MatValue::Char { .. } => (4, 0),
        MatValue::Cell { .. } => (1, 0),
        MatValue::Struct { .. } => (2, 0),
    };
    let mut flags = Vec::new();
    flags.extend_from_slice(&u32b(class | flags_extra, be));
    flags.extend_from_slice(&u32b(0, be));
    element(&mut out, 6, &flags, be, false);
    let dims: Vec<f64> = v.dims().iter().map(|&d| d as f64).collect();
    element(&mut out, 5, &encode_numbers(&dims, 5, be), be, false);
    element(&mut out, 1, name.as_bytes(), be, true);
    match v {
        MatValue::Numeric { class, data, imag, .. } => {
            let mi = class_code(*class).1;
            element(&mut out, mi, &encode_numbers(data, mi, be), be, true);
            if let Some(im) = imag {
                element(&mut out, mi, &encode_numbers(im, mi, be), be, true);
            }
        }
        MatValue::Char { text, .. } => {
            let units: Vec<f64> = text.encode_utf16().map(f64::from).collect();
            element(&mut out, 4, &encode_numbers(&units, 4, be), be, true);
        }
        MatValue::Cell { items, .. } => {
            for item in items {
                element(&mut out, 14, &matrix_body("", item, be), be, false);
            }
        }
        MatValue::Struct { fields, values, .. } => {
            let len = 32usize;
            element(&mut out, 5, &encode_numbers(&[len as f64], 5, be), be, true);
            let mut names = Vec::new();
            for f in fields {
                let mut b = f.as_bytes().to_vec();
                b.resize(len, 0);
                names.extend_from_slice(&b);
            }
            element(&mut out, 1, &names, be, false);
            for value in values {
                element(&mut out, 14, &matrix_body("", value, be), be, false);
            }
        }
    }
    out
}

/// A whole MAT-file holding `vars`.
pub fn encode_mat(vars: &[(&str, MatValue)], layout: Layout) -> Vec<u8> {
    let be = layout.big_endian;
    let mut out = b"MATLAB 5.0 MAT-file, synthetic test data".to_vec();
    out.resize(116, b' ');
    out.resize(124, 0);
    if be {
        out.extend_from_slice(&[0x01, 0x00, b'M', b'I']);
    } else {
        out.extend_from_slice(&[0x00, 0x01, b'I', b'M']);
    }
    for (name, v) in vars {
        let mut m = Vec::new();
        element(&mut m, 14, &matrix_body(name, v, be), be, false);
        if layout.compress {
            let z = miniz_oxide::deflate::compress_to_vec_zlib(&m, 6);
            out.extend_from_slice(&u32b(15, be));
            out.extend_from_slice(&u32b(z.len() as u32, be));
            out.extend_from_slice(&z);
        } else {
            out.extend_from_slice(&m);
        }
    }
    out
}

/// A real double array with the given dims and column-major data.
pub fn num(dims: &[usize], data: Vec<f64>) -> MatValue {
    MatValue::Numeric { class: NumericClass::Double, dims: dims.to_vec(), data, imag: None }
}

/// A 1x1 struct.
pub fn record(fields: &[(&str, MatValue)]) -> MatValue {
    MatValue::Struct {
        dims: vec![1, 1],
        fields: fields.iter().map(|(n, _)| (*n).to_owned()).collect(),
        values: fields.iter().map(|(_, v)| v.clone()).collect(),
    }
}

/// One synthetic demonstration: a quarter-circle arc ending exactly at the origin.
pub fn synthetic_demo(k: usize, n: usize) -> MatValue {
    let dt = 0.01 * (1.0 + k as f64 * 0.1);
    let r = 10.0 + k as f64;
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    let mut acc = Vec::new();
    let mut t = Vec::new();
    for i in 0..n {
        let s = i as f64 / (n - 1) as f64; // 0..1
        let a = std::f64::consts::FRAC_PI_2 * s;
        pos.extend_from_slice(&[-r * (1.0 - s) * a.cos(), r * (1.0 - s) * a.sin()]);
        vel.extend_from_slice(&[s - 0.5, 0.5 - s]);
        acc.extend_from_slice(&[1.0, -1.0]);
        t.push(i as f64 * dt);
    }
    // end exactly at the target
    let last = pos.len() - 2;
    pos[last] = 0.0;
    pos[last + 1] = 0.0;
    record(&[
        ("pos", num(&[2, n], pos)),
        ("t", num(&[1, n], t)),
        ("vel", num(&[2, n], vel)),
        ("acc", num(&[2, n], acc)),
        ("dt", num(&[1, 1], vec![dt])),
    ])
}

/// A LASA-shaped file content: `dt` and a 1xK `demos` cell.
pub fn synthetic_lasa(k: usize, n: usize) -> Vec<(&'static str, MatValue)> {
    let demos: Vec<MatValue> = (0..k).map(|i| synthetic_demo(i, n)).collect();
    vec![("dt", num(&[1, 1], vec![0.01])), ("demos", MatValue::Cell { dims: vec![1, k], items: demos })]
}

/// Written straight to the process's stderr so it shows even when the harness captures test output.
pub fn notice(msg: &str) {
    let _ = writeln!(std::io::stderr(), "{msg}");
}

/// Outcome counts of a mutation run.
#[derive(Debug, Clone, Copy)]
pub struct FuzzCounts {
    pub ok: usize,
    pub err: usize,
}

/// Runs `cases` seeded mutations of `base` (1..=max_edits random byte overwrites within the first
/// `window` bytes) through `parse`, which returns whether the input was accepted. A panic inside `parse`
/// fails the run (proptest reports it with the minimal edit list). Returns how many inputs were
/// accepted and rejected.
pub fn fuzz(
    label: &str,
    cases: u32,
    seed: u64,
    base: &[u8],
    max_edits: usize,
    window: usize,
    parse: impl Fn(&[u8]) -> bool,
) -> FuzzCounts {
    let config = Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let (ok, err) = (Cell::new(0usize), Cell::new(0usize));
    let window = window.min(base.len());
    let edits = prop::collection::vec((0..window, any::<u8>()), 1..=max_edits);
    let result = runner.run(&edits, |edits| {
        let mut bytes = base.to_vec();
        for (at, b) in edits {
            bytes[at] = b;
        }
        let counter = if parse(&bytes) { &ok } else { &err };
        counter.set(counter.get() + 1);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{label}: {e}");
    }
    let counts = FuzzCounts { ok: ok.get(), err: err.get() };
    notice(&format!(
        "{label}: {} mutated inputs, {} accepted, {} rejected, 0 panics",
        cases, counts.ok, counts.err
    ));
    counts
}

/// A seeded xorshift64 generator for the long randomised tests (soak, loader fuzz): reproducible
/// across platforms, no dependency. The seed must be non-zero.
pub struct XorShift(pub u64);

impl XorShift {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `0..n` (0 for `n = 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}
