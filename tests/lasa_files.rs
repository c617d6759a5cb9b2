#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! LASA parsing: synthetic files (always) and the real data set in ../shared/lasa (when present).

mod support;

use std::path::PathBuf;

use gpmds::lasa::{LasaError, SHAPE_NAMES, parse_lasa};
use gpmds::mat::MatValue;
use support::{COMPRESSED, PLAIN, encode_mat, fuzz, notice, num, record, synthetic_demo, synthetic_lasa};

const LASA_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa");

/// Paths of the 30 shape files, or `None` (with a visible notice) when the data set is absent.
fn lasa_files() -> Option<Vec<(String, PathBuf)>> {
    let dir = PathBuf::from(LASA_DIR);
    if !dir.is_dir() {
        notice("skipping: ../shared/lasa not found");
        return None;
    }
    Some(SHAPE_NAMES.iter().map(|n| ((*n).to_owned(), dir.join(format!("{n}.mat")))).collect())
}

#[test]
fn synthetic_file_parses_in_both_layouts() {
    for layout in [PLAIN, COMPRESSED] {
        let shape = parse_lasa("arc", &encode_mat(&synthetic_lasa(3, 50), layout)).unwrap();
        assert_eq!(shape.name, "arc");
        assert_eq!(shape.dt, 0.01);
        assert_eq!(shape.demos.len(), 3);
        let d = &shape.demos[1];
        assert_eq!((d.t.len(), d.pos.len(), d.vel.len()), (50, 50, 50));
        assert_eq!(d.acc.as_ref().map(Vec::len), Some(50));
        // Column-major: column i of the 2xN matrix is sample i.
        assert_eq!(d.pos[49], [0.0, 0.0]);
        assert_eq!(d.pos[0], [-11.0, 0.0]);
        assert_eq!(d.vel[0], [-0.5, 0.5]);
        assert!((d.t[1] - 0.011).abs() < 1e-15);
    }
}

#[test]
fn struct_array_form_is_accepted() {
    let demos: Vec<MatValue> = (0..2).map(|k| synthetic_demo(k, 10)).collect();
    let fields = match &demos[0] {
        MatValue::Struct { fields, .. } => fields.clone(),
        _ => unreachable!(),
    };
    let values = demos
        .iter()
        .flat_map(|d| match d {
            MatValue::Struct { values, .. } => values.clone(),
            _ => unreachable!(),
        })
        .collect();
    let arr = MatValue::Struct { dims: vec![1, 2], fields, values };
    let bytes = encode_mat(&[("dt", num(&[1, 1], vec![0.02])), ("demos", arr)], PLAIN);
    let shape = parse_lasa("s", &bytes).unwrap();
    assert_eq!(shape.demos.len(), 2);
    assert_ne!(shape.demos[0], shape.demos[1]);
}

fn with_demo(demo: MatValue) -> Vec<u8> {
    let vars = vec![
        ("dt", num(&[1, 1], vec![0.01])),
        ("demos", MatValue::Cell { dims: vec![1, 1], items: vec![demo] }),
    ];
    encode_mat(&vars, PLAIN)
}

#[test]
fn ill_formed_shapes_give_typed_errors() {
    let n = 4;
    let t = || num(&[1, n], vec![0.0, 1.0, 2.0, 3.0]);
    let p = || num(&[2, n], vec![0.0; 2 * n]);
    // Missing variables.
    let only_dt = encode_mat(&[("dt", num(&[1, 1], vec![0.01]))], PLAIN);
    assert_eq!(parse_lasa("x", &only_dt), Err(LasaError::MissingVariable("demos")));
    let only_demos = encode_mat(&synthetic_lasa(1, 4)[1..], PLAIN);
    assert_eq!(parse_lasa("x", &only_demos), Err(LasaError::MissingVariable("dt")));
    // Bad dt.
    let bad_dt = encode_mat(&[("dt", num(&[1, 1], vec![-1.0])), synthetic_lasa(1, 4).remove(1)], PLAIN);
    assert!(matches!(parse_lasa("x", &bad_dt), Err(LasaError::BadValue { value: -1.0, .. })));
    // Missing vel.
    let err = parse_lasa("x", &with_demo(record(&[("pos", p()), ("t", t())]))).unwrap_err();
    assert_eq!(err, LasaError::MissingField { demo: 0, field: "vel" });
    // pos is 3xN.
    let err = parse_lasa(
        "x",
        &with_demo(record(&[("pos", num(&[3, n], vec![0.0; 3 * n])), ("t", t()), ("vel", p())])),
    )
    .unwrap_err();
    assert!(matches!(&err, LasaError::Shape { found, .. } if found == &vec![3, n]), "{err}");
    assert!(err.to_string().contains("demos{0}.pos"), "{err}");
    // NaN in vel.
    let mut v = vec![0.0; 2 * n];
    v[5] = f64::NAN;
    let err = parse_lasa("x", &with_demo(record(&[("pos", p()), ("t", t()), ("vel", num(&[2, n], v))])))
        .unwrap_err();
    assert!(matches!(err, LasaError::BadValue { index: 5, .. }), "{err}");
    // Time going back.
    let err = parse_lasa(
        "x",
        &with_demo(record(&[("pos", p()), ("t", num(&[1, n], vec![0.0, 1.0, 1.0, 2.0])), ("vel", p())])),
    )
    .unwrap_err();
    assert!(matches!(err, LasaError::TimeNotIncreasing { index: 2, .. }), "{err}");
    // A cell of numbers instead of structs.
    let err = parse_lasa("x", &with_demo(num(&[1, 1], vec![1.0]))).unwrap_err();
    assert!(matches!(err, LasaError::WrongKind { expected: "struct", found: "numeric", .. }), "{err}");
    // Not a MAT-file at all.
    assert!(matches!(parse_lasa("x", b"demo,t,x,y"), Err(LasaError::Mat(_))));
}

#[test]
fn every_real_file_parses() {
    let Some(files) = lasa_files() else { return };
    for (name, path) in files {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let shape = parse_lasa(&name, &bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(shape.demos.len(), 7, "{name}");
        assert!(shape.dt.is_finite() && shape.dt > 0.0, "{name}: dt = {}", shape.dt);
        for (k, d) in shape.demos.iter().enumerate() {
            assert_eq!((d.t.len(), d.pos.len(), d.vel.len()), (1000, 1000, 1000), "{name} demo {k}");
            assert_eq!(d.acc.as_ref().map(Vec::len), Some(1000), "{name} demo {k}");
            let last = d.pos[999];
            assert!(last[0].hypot(last[1]) < 1e-6, "{name} demo {k} ends at {last:?}");
            // Starts away from the target (tens of millimetres).
            assert!(d.pos[0][0].hypot(d.pos[0][1]) > 1.0, "{name} demo {k}");
            assert_eq!(d.t[0], 0.0);
            // Recorded velocity agrees in sign with the position increments (column-major read).
            let mid = 500;
            let dx = d.pos[mid + 1][0] - d.pos[mid - 1][0];
            let dy = d.pos[mid + 1][1] - d.pos[mid - 1][1];
            let dot = dx * d.vel[mid][0] + dy * d.vel[mid][1];
            assert!(dot >= 0.0, "{name} demo {k}: velocity opposes motion");
        }
    }
}

#[test]
fn truncated_real_file_is_an_error() {
    let Some(files) = lasa_files() else { return };
    let bytes = std::fs::read(&files[0].1).unwrap();
    let cuts = 150;
    for c in 0..cuts {
        // Spread cuts across the whole file, plus every byte of the header and the first elements.
        let cut = if c < 60 { c * 3 } else { (c - 60) * bytes.len() / (cuts - 60) };
        assert!(parse_lasa("cut", &bytes[..cut]).is_err(), "cut at {cut} parsed");
    }
}

#[test]
fn mutated_real_file_never_panics() {
    let Some(files) = lasa_files() else { return };
    let base = std::fs::read(&files[3].1).unwrap();
    // Edits within the header, the first variable and the start of the big zlib stream.
    let c = fuzz("lasa real file", 300, 0x4c41_5341, &base, 3, 4096, |b| parse_lasa("m", b).is_ok());
    assert!(c.err > 100, "{c:?}");
}

#[test]
fn mutated_synthetic_file_never_panics() {
    let base = encode_mat(&synthetic_lasa(2, 5), PLAIN);
    let c = fuzz("lasa synthetic", 300, 0x5359_4e54, &base, 5, usize::MAX, |b| parse_lasa("m", b).is_ok());
    assert!(c.err > 100, "{c:?}");
}
