#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! MAT-file reader: round trips through a test-only writer, typed errors, and robustness against
//! truncated and mutated input (synthetic files only; the real data set is exercised in lasa_files.rs).

mod support;

use gpmds::mat::{MAX_DEPTH, MatError, MatValue, NumericClass, read_mat};
use support::{COMPRESSED, Layout, PLAIN, encode_mat, fuzz, num, record, synthetic_lasa};

fn assorted() -> Vec<(&'static str, MatValue)> {
    vec![
        ("x", num(&[2, 3], vec![1.0, -2.0, 3.5, 4.0, 5.0, f64::MAX])),
        ("abc", MatValue::Char { dims: vec![1, 5], text: "héllo".to_owned() }),
        ("empty", num(&[0, 0], vec![])),
        (
            "i16",
            MatValue::Numeric {
                class: NumericClass::Int16,
                dims: vec![1, 3],
                data: vec![-3.0, 0.0, 7.0],
                imag: None,
            },
        ),
        (
            "u8",
            MatValue::Numeric {
                class: NumericClass::UInt8,
                dims: vec![1, 2],
                data: vec![0.0, 255.0],
                imag: None,
            },
        ),
        (
            "f32",
            MatValue::Numeric { class: NumericClass::Single, dims: vec![1, 1], data: vec![0.5], imag: None },
        ),
        (
            "mask",
            MatValue::Numeric {
                class: NumericClass::Logical,
                dims: vec![1, 3],
                data: vec![1.0, 0.0, 1.0],
                imag: None,
            },
        ),
        (
            "z",
            MatValue::Numeric {
                class: NumericClass::Double,
                dims: vec![1, 2],
                data: vec![1.0, 2.0],
                imag: Some(vec![-1.0, 0.25]),
            },
        ),
        (
            "nested",
            MatValue::Cell {
                dims: vec![2, 1],
                items: vec![
                    record(&[
                        ("a", num(&[1, 1], vec![1.0])),
                        ("bb", MatValue::Char { dims: vec![1, 2], text: "hi".into() }),
                    ]),
                    num(&[1, 1], vec![2.0]),
                ],
            },
        ),
        (
            "arr",
            MatValue::Struct {
                dims: vec![1, 2],
                fields: vec!["p".into(), "q".into()],
                values: vec![
                    num(&[1, 1], vec![1.0]),
                    num(&[1, 1], vec![2.0]),
                    num(&[1, 1], vec![3.0]),
                    num(&[1, 1], vec![4.0]),
                ],
            },
        ),
    ]
}

fn owned(vars: &[(&str, MatValue)]) -> Vec<(String, MatValue)> {
    vars.iter().map(|(n, v)| ((*n).to_owned(), v.clone())).collect()
}

#[test]
fn round_trip_all_layouts() {
    let vars = assorted();
    for big_endian in [false, true] {
        for compress in [false, true] {
            let bytes = encode_mat(&vars, Layout { big_endian, compress });
            let read = read_mat(&bytes).unwrap_or_else(|e| panic!("be={big_endian} z={compress}: {e}"));
            assert_eq!(read, owned(&vars), "be={big_endian} z={compress}");
        }
    }
}

#[test]
fn accessors() {
    let bytes = encode_mat(&assorted(), PLAIN);
    let vars = read_mat(&bytes).unwrap();
    let get = |n: &str| &vars.iter().find(|(k, _)| k == n).unwrap().1;
    assert_eq!(get("x").dims(), &[2, 3]);
    assert_eq!(get("x").numel(), 6);
    assert_eq!(get("abc").as_str(), Some("héllo"));
    assert_eq!(get("f32").as_scalar(), Some(0.5));
    assert_eq!(get("x").as_scalar(), None);
    let nested = get("nested").as_cell().unwrap();
    assert_eq!(nested[0].field("a").and_then(MatValue::as_scalar), Some(1.0));
    assert_eq!(nested[0].field("missing"), None);
    assert_eq!(get("arr").field_of(1, "p").and_then(MatValue::as_scalar), Some(3.0));
    assert_eq!(get("arr").field_of(1, "q").and_then(MatValue::as_scalar), Some(4.0));
    assert_eq!(get("arr").field_of(2, "q"), None);
    assert_eq!(get("arr").kind(), "struct");
}

/// A hand-written little-endian file: a 1x1 double `a = 2.5` whose name uses the small element form.
#[test]
fn hand_written_small_elements() {
    let mut b = vec![b' '; 116];
    b.resize(124, 0);
    b.extend_from_slice(&[0x00, 0x01, b'I', b'M']);
    let mut body = Vec::new();
    body.extend_from_slice(&[6, 0, 0, 0, 8, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0]); // flags: double
    body.extend_from_slice(&[5, 0, 0, 0, 8, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]); // dims 1x1
    body.extend_from_slice(&[1, 0, 1, 0, b'a', 0, 0, 0]); // small: miINT8, 1 byte
    body.extend_from_slice(&[9, 0, 0, 0, 8, 0, 0, 0]);
    body.extend_from_slice(&2.5f64.to_le_bytes());
    b.extend_from_slice(&[14, 0, 0, 0, body.len() as u8, 0, 0, 0]);
    b.extend_from_slice(&body);
    assert_eq!(read_mat(&b).unwrap(), vec![("a".to_owned(), num(&[1, 1], vec![2.5]))]);
}

fn header() -> Vec<u8> {
    let mut b = vec![b' '; 116];
    b.resize(124, 0);
    b.extend_from_slice(&[0x00, 0x01, b'I', b'M']);
    b
}

#[test]
fn typed_errors() {
    // Too short for a header.
    assert!(matches!(read_mat(&[0; 10]), Err(MatError::Truncated { needed: 128, available: 10, .. })));
    // Wrong endianness marker.
    let mut b = header();
    b[126] = b'X';
    assert!(matches!(read_mat(&b), Err(MatError::BadHeader { at: 126, .. })));
    // Wrong version.
    let mut b = header();
    b[124] = 2;
    assert!(matches!(read_mat(&b), Err(MatError::BadHeader { at: 124, .. })));
    // Unknown top-level element type.
    let mut b = header();
    b.extend_from_slice(&[99, 0, 0, 0, 0, 0, 0, 0]);
    let err = read_mat(&b).unwrap_err();
    assert!(matches!(err, MatError::UnsupportedType { data_type: 99, .. }), "{err}");
    assert!(err.to_string().contains("byte 128"), "{err}");
    // Element longer than the file.
    let mut b = header();
    b.extend_from_slice(&[14, 0, 0, 0, 0, 1, 0, 0, 1, 2, 3]);
    assert!(matches!(read_mat(&b), Err(MatError::Truncated { needed: 256, available: 3, .. })));
    // Corrupt zlib stream.
    let mut b = header();
    b.extend_from_slice(&[15, 0, 0, 0, 4, 0, 0, 0, 1, 2, 3, 4]);
    assert!(matches!(read_mat(&b), Err(MatError::Decompress { at: 136, .. })));
}

#[test]
fn unsupported_class_and_inconsistent_sizes() {
    // Replace the class of a numeric array by 5 (sparse).
    let mut bytes = encode_mat(&[("s", num(&[1, 1], vec![1.0]))], PLAIN);
    let flags_at = 128 + 8 + 8;
    bytes[flags_at] = 5;
    let err = read_mat(&bytes).unwrap_err();
    assert!(matches!(err, MatError::UnsupportedClass { class: 5, .. }), "{err}");
    assert!(err.to_string().contains("sparse"), "{err}");
    // Claim 1x2 while storing one value.
    let mut bytes = encode_mat(&[("s", num(&[1, 1], vec![1.0]))], PLAIN);
    let dims_at = 128 + 8 + 16 + 8;
    bytes[dims_at + 4] = 2;
    let err = read_mat(&bytes).unwrap_err();
    assert!(matches!(err, MatError::Inconsistent { .. }), "{err}");
    assert!(err.to_string().contains("1 values but the dimensions give 2"), "{err}");
    // Inside a compressed element, offsets name the compressed element.
    let mut inner = encode_mat(&[("s", num(&[1, 1], vec![1.0]))], PLAIN);
    inner[dims_at + 4] = 2;
    let z = miniz_oxide::deflate::compress_to_vec_zlib(&inner[128..], 6);
    let mut b = header();
    b.extend_from_slice(&[15, 0, 0, 0]);
    b.extend_from_slice(&(z.len() as u32).to_le_bytes());
    b.extend_from_slice(&z);
    let err = read_mat(&b).unwrap_err();
    assert!(err.to_string().contains("inflated from file byte 136"), "{err}");
}

#[test]
fn nesting_depth_is_bounded() {
    let mut v = num(&[1, 1], vec![1.0]);
    for _ in 0..MAX_DEPTH {
        v = MatValue::Cell { dims: vec![1, 1], items: vec![v] };
    }
    assert!(read_mat(&encode_mat(&[("ok", v.clone())], PLAIN)).is_ok());
    let deeper = MatValue::Cell { dims: vec![1, 1], items: vec![v] };
    let err = read_mat(&encode_mat(&[("deep", deeper)], PLAIN)).unwrap_err();
    assert!(matches!(err, MatError::TooDeep { limit: MAX_DEPTH, .. }), "{err}");
}

#[test]
fn huge_claimed_sizes_do_not_allocate() {
    // A cell claiming 2^31 x 2^31 elements with no data: must fail fast on the first missing cell.
    let mut bytes = encode_mat(
        &[("c", MatValue::Cell { dims: vec![1, 1], items: vec![num(&[1, 1], vec![1.0])] })],
        PLAIN,
    );
    let dims_at = 128 + 8 + 16 + 8;
    bytes[dims_at..dims_at + 8].copy_from_slice(&[0xff, 0xff, 0xff, 0x7f, 0xff, 0xff, 0xff, 0x7f]);
    assert!(read_mat(&bytes).is_err());
}

/// Every strict prefix of a valid file is an error, unless it ends exactly between two variables, in
/// which case it reads as the variables before the cut.
fn check_all_prefixes(bytes: &[u8], boundaries: &[usize]) -> usize {
    let mut checked = 0;
    for cut in 0..bytes.len() {
        let result = read_mat(&bytes[..cut]);
        if boundaries.contains(&cut) {
            assert!(result.is_ok(), "cut {cut} at a variable boundary: {result:?}");
        } else {
            assert!(result.is_err(), "cut {cut} of {} parsed", bytes.len());
        }
        checked += 1;
    }
    checked
}

#[test]
fn every_truncation_is_an_error() {
    let vars = synthetic_lasa(2, 6);
    for layout in [PLAIN, COMPRESSED] {
        let bytes = encode_mat(&vars, layout);
        let first = encode_mat(&vars[..1], layout).len();
        let checked = check_all_prefixes(&bytes, &[128, first]);
        assert_eq!(checked, bytes.len());
        support::notice(&format!("mat truncation ({layout:?}): {checked} cut points, 0 panics"));
    }
}

#[test]
fn mutated_plain_files_never_panic() {
    // Uncompressed: every edit lands on structure or data the reader walks.
    let base = encode_mat(&synthetic_lasa(2, 5), PLAIN);
    let c = fuzz("mat plain", 1500, 0x6770_6d64, &base, 5, usize::MAX, |b| read_mat(b).is_ok());
    assert_eq!(c.ok + c.err, 1500);
    assert!(c.err > 500, "{c:?}: most random edits of tags should be rejected");
    assert!(c.ok > 0, "{c:?}: edits of data bytes should still parse");
}

#[test]
fn mutated_headers_and_tags_never_panic() {
    // The first 256 bytes: header, variable tags, array flags, dims, names, length fields.
    let base = encode_mat(&synthetic_lasa(1, 4), PLAIN);
    let c = fuzz("mat header+tags", 500, 0x6c61_7361, &base, 3, 256, |b| read_mat(b).is_ok());
    assert!(c.err > 100, "{c:?}");
}

#[test]
fn mutated_compressed_files_never_panic() {
    let base = encode_mat(&synthetic_lasa(2, 5), COMPRESSED);
    let c = fuzz("mat compressed", 1000, 0x7a6c_6962, &base, 3, usize::MAX, |b| read_mat(b).is_ok());
    assert!(c.err > 500, "{c:?}: zlib checksums should catch most edits");
}
