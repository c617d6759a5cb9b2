#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! CSV recordings: round trips and every kind of bad input.

use gpmds::demo_csv::{CsvDemos, CsvError, MIN_SAMPLES, parse_csv, parse_csv_bytes, write_csv};
use gpmds::recorded::{Demonstration, central_differences};

fn planar(text: &str) -> Vec<Demonstration<2>> {
    match parse_csv(text).unwrap() {
        CsvDemos::Planar(d) => d,
        other => panic!("expected planar, got {other:?}"),
    }
}

#[test]
fn round_trip_is_exact_for_positions_and_times() {
    let a = Demonstration::from_positions(
        vec![0.0, 0.1 + 0.2, 0.7, 1.0e3],
        vec![[-123.456, 1e-7], [0.1 + 0.2, -0.0], [f64::MAX / 4.0, 5e-300], [0.0, 0.0]],
    )
    .unwrap();
    let b = Demonstration::from_positions(vec![-1.0, -0.5], vec![[1.0, 2.0], [3.0, 4.0]]).unwrap();
    let text = write_csv(&[a.clone(), b.clone()]);
    assert!(text.starts_with("demo,t,x,y\n"), "{text}");
    let back = planar(&text);
    assert_eq!(back, vec![a, b]);
}

#[test]
fn spatial_round_trip() {
    let a = Demonstration::from_positions(
        vec![0.0, 1.0, 2.5],
        vec![[1.0, 2.0, 3.0], [0.5, 1.0, 1.5], [0.0, 0.0, 0.0]],
    )
    .unwrap();
    let text = write_csv(std::slice::from_ref(&a));
    assert!(text.starts_with("demo,t,x,y,z\n"));
    let CsvDemos::Spatial(back) = parse_csv(&text).unwrap() else { panic!("not spatial") };
    assert_eq!(back, vec![a]);
    assert_eq!(parse_csv(&text).unwrap().dim(), 3);
}

#[test]
fn velocities_are_central_differences() {
    let demos = planar("demo,t,x,y\nA,0,0,0\nA,1,1,2\nA,3,5,2\n");
    assert_eq!(demos[0].vel, vec![[1.0, 2.0], [5.0 / 3.0, 2.0 / 3.0], [2.0, 0.0]]);
    assert_eq!(demos[0].vel, central_differences(&demos[0].t, &demos[0].pos));
}

#[test]
fn lenient_layout_is_accepted() {
    let text = "# a recording\r\n\r\n Demo , T , X , Y \r\nb, 0, 1, 1\r\na,0,0,0\r\n# comment\r\nb,1,2,2\r\na,2,4,0\r\n";
    let demos = planar(text);
    assert_eq!(demos.len(), 2);
    // Order of first appearance: b, then a.
    assert_eq!(demos[0].pos, vec![[1.0, 1.0], [2.0, 2.0]]);
    assert_eq!(demos[1].t, vec![0.0, 2.0]);
}

#[test]
fn bad_inputs_name_line_and_column() {
    assert_eq!(parse_csv(""), Err(CsvError::Empty));
    assert_eq!(parse_csv("\n# only a comment\n  \n"), Err(CsvError::Empty));
    assert_eq!(parse_csv("demo,t,x,y\n"), Err(CsvError::NoSamples));
    assert_eq!(
        parse_csv("\nid,time,x,y\n"),
        Err(CsvError::BadHeader { line: 2, found: "id,time,x,y".into() })
    );
    assert_eq!(
        parse_csv("demo,t,x,y\n0,0,1\n"),
        Err(CsvError::FieldCount { line: 2, expected: 4, found: 3 })
    );
    assert_eq!(parse_csv("demo,t,x,y\n,0,1,2\n"), Err(CsvError::EmptyLabel { line: 2 }));

    let err = parse_csv("demo,t,x,y\n0,0,1,2\n0,1,1,abc\n").unwrap_err();
    assert_eq!(err, CsvError::NotANumber { line: 3, column: 4, name: "y", text: "abc".into() });
    assert_eq!(err.to_string(), "line 3, column 4 (y): `abc` is not a number");

    let err = parse_csv("demo,t,x,y\n0,0,NaN,2\n").unwrap_err();
    assert_eq!(err, CsvError::NonFinite { line: 2, column: 3, name: "x", text: "NaN".into() });
    assert!(matches!(parse_csv("demo,t,x,y\n0,inf,0,2\n"), Err(CsvError::NonFinite { column: 2, .. })));

    let err = parse_csv("demo,t,x,y\n0,0,0,0\n0,1,0,0\n0,1,0,0\n").unwrap_err();
    assert_eq!(err, CsvError::TimeNotIncreasing { line: 4, demo: "0".into(), prev: 1.0, t: 1.0 });
    // Interleaving: time only needs to increase within each demo.
    assert!(parse_csv("demo,t,x,y\n0,0,0,0\n1,0,0,0\n0,1,0,0\n1,1,0,0\n").is_ok());

    let err = parse_csv("demo,t,x,y\n0,0,0,0\n0,1,0,0\n1,0,0,0\n").unwrap_err();
    assert_eq!(err, CsvError::TooFewSamples { demo: "1".into(), found: 1, needed: MIN_SAMPLES });

    assert_eq!(parse_csv_bytes(b"demo,t,x,y\n0,0,\xff,0\n"), Err(CsvError::NotUtf8 { offset: 15 }));
    let z = parse_csv("demo,t,x,y,z\n0,0,0,0\n").unwrap_err();
    assert_eq!(z, CsvError::FieldCount { line: 2, expected: 5, found: 4 });
}

#[test]
fn from_positions_validates() {
    use gpmds::Error;
    let ok = Demonstration::from_positions(vec![0.0, 1.0], vec![[0.0, 0.0], [1.0, 1.0]]);
    assert!(ok.is_ok());
    let err = Demonstration::from_positions(vec![0.0], vec![[0.0, 0.0], [1.0, 1.0]]).unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { expected: 2, got: 1, .. }));
    let err = Demonstration::from_positions(vec![0.0], vec![[0.0, 0.0]]).unwrap_err();
    assert!(matches!(err, Error::TooFewPoints { needed: 2, got: 1, .. }));
    let err = Demonstration::from_positions(vec![0.0, 1.0], vec![[0.0, f64::NAN], [1.0, 1.0]]).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }));
    let err = Demonstration::from_positions(vec![1.0, 0.5], vec![[0.0, 0.0], [1.0, 1.0]]).unwrap_err();
    assert!(matches!(err, Error::OutOfRange { value: -0.5, .. }));
}
