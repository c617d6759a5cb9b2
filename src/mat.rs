//! A reader for MATLAB level-5 MAT-files (the format `save` writes up to `-v7`): bytes in, values out.
//!
//! Layout handled (MathWorks, *MAT-File Format*, level 5):
//! - a 128-byte header: 116 bytes of text, 8 bytes subsystem offset, a version `0x0100` and the endianness
//!   indicator (`"IM"` as stored = little-endian, `"MI"` = big-endian);
//! - a sequence of data elements, each an 8-byte tag `(type: u32, size: u32)` followed by `size` bytes and
//!   padding to the next multiple of 8, or the *small data element* form (`size <= 4`) packing
//!   `(size << 16) | type` and the data into the 8 bytes of the tag;
//! - `miCOMPRESSED` elements (a zlib stream holding one further element, not padded) and `miMATRIX`
//!   elements: array flags, dimensions, name, then the class-specific sub-elements.
//!
//! Classes read: numeric (`double`, `single`, all integer classes and logical, converted to `f64`,
//! complex parts kept), `char`, `cell` and `struct`. Objects, sparse arrays, function handles and opaque
//! classes give [`MatError::UnsupportedClass`].
//!
//! Robustness: every length field is checked against the bytes that remain before anything is
//! allocated, inflated output is capped (ratio and absolute cap), nesting is limited to [`MAX_DEPTH`],
//! and no input makes the reader panic. Cost: O(file size + inflated size) time and memory.

use std::fmt;

use miniz_oxide::inflate::{TINFLStatus, decompress_to_vec_zlib_with_limit};
use thiserror::Error;

/// Deepest `miMATRIX` nesting (cells in cells, structs in cells, …) the reader follows.
pub const MAX_DEPTH: usize = 32;

/// Cap on the total number of bytes inflated from all `miCOMPRESSED` elements of one file (256 MiB).
pub const MAX_INFLATED: usize = 256 << 20;

/// Deflate cannot expand data by more than about 1032:1; a larger claimed output is corrupt.
const MAX_DEFLATE_RATIO: usize = 1032;

const HEADER_LEN: usize = 128;

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
const MI_UTF8: u32 = 16;
const MI_UTF16: u32 = 17;
const MI_UTF32: u32 = 18;

const FLAG_COMPLEX: u32 = 0x0800;
const FLAG_LOGICAL: u32 = 0x0200;

/// Where in the input something was found.
///
/// `at` counts bytes from the start of the file, or — when `inflated_from` is `Some(p)` — from the start
/// of the zlib output of the `miCOMPRESSED` element whose data begins at file byte `p`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Offset {
    /// Byte offset in the file or in the inflated stream.
    pub at: usize,
    /// File offset of the compressed data this offset lies within, if any.
    pub inflated_from: Option<usize>,
}

impl fmt::Display for Offset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.inflated_from {
            None => write!(f, "byte {}", self.at),
            Some(p) => write!(f, "byte {} of the element inflated from file byte {p}", self.at),
        }
    }
}

/// Why a MAT-file could not be read. Every variant names the byte offset of the problem.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum MatError {
    /// The input ended before a structure it announced.
    #[error("truncated at {at}: {what} needs {needed} bytes but only {available} remain")]
    Truncated {
        /// Where the missing structure starts.
        at: Offset,
        /// What was being read.
        what: &'static str,
        /// Bytes it needs.
        needed: usize,
        /// Bytes left.
        available: usize,
    },
    /// The 128-byte header is missing or not a level-5 MAT-file header.
    #[error("not a MATLAB v5 MAT-file: {reason} (header byte {at})")]
    BadHeader {
        /// Header byte that failed the check.
        at: usize,
        /// What was wrong.
        reason: String,
    },
    /// A data element type that is unknown or not allowed where it appeared.
    #[error("unsupported data type {data_type} ({}) for {context} at {at}", type_name(*data_type))]
    UnsupportedType {
        /// Where the element's tag starts.
        at: Offset,
        /// The `mi*` type code found.
        data_type: u32,
        /// Which part of the file expected something else.
        context: &'static str,
    },
    /// An array class this reader does not decode (object, sparse, function handle, opaque, unknown).
    #[error("unsupported array class {class} ({}) at {at}", class_name(*class))]
    UnsupportedClass {
        /// Where the array's flags start.
        at: Offset,
        /// The `mx*` class code.
        class: u8,
    },
    /// A `miCOMPRESSED` element is not a valid zlib stream or inflates past the size cap.
    #[error("cannot inflate the compressed element at file byte {at}: {reason}")]
    Decompress {
        /// File offset of the compressed data.
        at: usize,
        /// What the inflater reported.
        reason: String,
    },
    /// Sizes or counts inside an element contradict each other.
    #[error("inconsistent element at {at}: {reason}")]
    Inconsistent {
        /// Where the offending element starts.
        at: Offset,
        /// What did not fit.
        reason: String,
    },
    /// Arrays are nested deeper than [`MAX_DEPTH`].
    #[error("arrays nested deeper than {limit} levels at {at}")]
    TooDeep {
        /// Where the too-deep array starts.
        at: Offset,
        /// The nesting limit.
        limit: usize,
    },
}

/// Storage class of a numeric array (all are read into `f64`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumericClass {
    /// `double` (`mxDOUBLE_CLASS`).
    Double,
    /// `single`.
    Single,
    /// `int8`.
    Int8,
    /// `uint8`.
    UInt8,
    /// `int16`.
    Int16,
    /// `uint16`.
    UInt16,
    /// `int32`.
    Int32,
    /// `uint32`.
    UInt32,
    /// `int64` (values beyond 2^53 lose precision in `f64`).
    Int64,
    /// `uint64` (values beyond 2^53 lose precision in `f64`).
    UInt64,
    /// `logical` (stored as a numeric class with the logical flag; values are 0 or 1).
    Logical,
}

/// One MATLAB array. All element data is in MATLAB's column-major order: entry `(r, c)` of an
/// `R x C` array is at index `r + R * c`.
#[derive(Debug, Clone, PartialEq)]
pub enum MatValue {
    /// A numeric or logical array.
    Numeric {
        /// Storage class in the file.
        class: NumericClass,
        /// Dimensions (at least two).
        dims: Vec<usize>,
        /// Real parts, column-major, `product(dims)` entries.
        data: Vec<f64>,
        /// Imaginary parts for complex arrays.
        imag: Option<Vec<f64>>,
    },
    /// A character array; `text` holds the characters in column-major order (a row vector reads as the
    /// string itself).
    Char {
        /// Dimensions.
        dims: Vec<usize>,
        /// The characters.
        text: String,
    },
    /// A cell array.
    Cell {
        /// Dimensions.
        dims: Vec<usize>,
        /// The cells, column-major.
        items: Vec<MatValue>,
    },
    /// A struct array: every element has the same fields.
    Struct {
        /// Dimensions.
        dims: Vec<usize>,
        /// Field names in file order.
        fields: Vec<String>,
        /// Field values, element-major: field `f` of element `e` is `values[e * fields.len() + f]`.
        /// Use [`MatValue::field_of`] rather than indexing by hand.
        values: Vec<MatValue>,
    },
}

impl MatValue {
    /// The array's dimensions.
    pub fn dims(&self) -> &[usize] {
        match self {
            MatValue::Numeric { dims, .. }
            | MatValue::Char { dims, .. }
            | MatValue::Cell { dims, .. }
            | MatValue::Struct { dims, .. } => dims,
        }
    }

    /// Number of elements, `product(dims)` (saturating).
    pub fn numel(&self) -> usize {
        self.dims().iter().fold(1usize, |acc, &d| acc.saturating_mul(d))
    }

    /// A short name of the kind of array, for messages: `"numeric"`, `"char"`, `"cell"`, `"struct"`.
    pub fn kind(&self) -> &'static str {
        match self {
            MatValue::Numeric { .. } => "numeric",
            MatValue::Char { .. } => "char",
            MatValue::Cell { .. } => "cell",
            MatValue::Struct { .. } => "struct",
        }
    }

    /// Dimensions and real data of a numeric array; `None` for other kinds.
    pub fn as_numeric(&self) -> Option<(&[usize], &[f64])> {
        match self {
            MatValue::Numeric { dims, data, .. } => Some((dims, data)),
            _ => None,
        }
    }

    /// The value of a real 1x1 numeric array.
    pub fn as_scalar(&self) -> Option<f64> {
        match self.as_numeric() {
            Some((_, [v])) => Some(*v),
            _ => None,
        }
    }

    /// The text of a char array.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            MatValue::Char { text, .. } => Some(text),
            _ => None,
        }
    }

    /// The items of a cell array, column-major.
    pub fn as_cell(&self) -> Option<&[MatValue]> {
        match self {
            MatValue::Cell { items, .. } => Some(items),
            _ => None,
        }
    }

    /// Field `name` of element `index` (column-major) of a struct array. O(number of fields).
    pub fn field_of(&self, index: usize, name: &str) -> Option<&MatValue> {
        let MatValue::Struct { fields, values, .. } = self else {
            return None;
        };
        let f = fields.iter().position(|n| n == name)?;
        values.get(index.checked_mul(fields.len())?.checked_add(f)?)
    }

    /// Field `name` of the first element of a struct array (the usual 1x1 case).
    pub fn field(&self, name: &str) -> Option<&MatValue> {
        self.field_of(0, name)
    }
}

/// Human-readable name of an `mi*` data type code.
fn type_name(t: u32) -> &'static str {
    match t {
        MI_INT8 => "miINT8",
        MI_UINT8 => "miUINT8",
        MI_INT16 => "miINT16",
        MI_UINT16 => "miUINT16",
        MI_INT32 => "miINT32",
        MI_UINT32 => "miUINT32",
        MI_SINGLE => "miSINGLE",
        MI_DOUBLE => "miDOUBLE",
        MI_INT64 => "miINT64",
        MI_UINT64 => "miUINT64",
        MI_MATRIX => "miMATRIX",
        MI_COMPRESSED => "miCOMPRESSED",
        MI_UTF8 => "miUTF8",
        MI_UTF16 => "miUTF16",
        MI_UTF32 => "miUTF32",
        _ => "unknown",
    }
}

/// Human-readable name of an `mx*` class code.
fn class_name(c: u8) -> &'static str {
    match c {
        1 => "cell",
        2 => "struct",
        3 => "object",
        4 => "char",
        5 => "sparse",
        6 => "double",
        7 => "single",
        8 => "int8",
        9 => "uint8",
        10 => "int16",
        11 => "uint16",
        12 => "int32",
        13 => "uint32",
        14 => "int64",
        15 => "uint64",
        16 => "function handle",
        17 => "opaque",
        _ => "unknown",
    }
}

/// Byte order and location context shared by all readers of one stream.
#[derive(Debug, Clone, Copy)]
struct Ctx {
    big_endian: bool,
    inflated_from: Option<usize>,
}

impl Ctx {
    fn offset(&self, at: usize) -> Offset {
        Offset { at, inflated_from: self.inflated_from }
    }

    fn bytes<const N: usize>(&self, chunk: &[u8]) -> [u8; N] {
        let mut a = [0u8; N];
        for (d, s) in a.iter_mut().zip(chunk) {
            *d = *s;
        }
        if self.big_endian {
            a.reverse();
        }
        a
    }

    fn u32(&self, chunk: &[u8]) -> u32 {
        u32::from_le_bytes(self.bytes(chunk))
    }
}

/// One data element: its type, its data bytes, and where the tag and the data start.
#[derive(Debug, Clone, Copy)]
struct Element<'a> {
    ty: u32,
    data: &'a [u8],
    tag_at: usize,
    data_at: usize,
}

/// Walks the data elements of one byte slice; `base` is the slice's offset in its stream.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    base: usize,
    ctx: Ctx,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8], base: usize, ctx: Ctx) -> Self {
        Self { bytes, pos: 0, base, ctx }
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn at_end(&self) -> bool {
        self.remaining() == 0
    }

    fn offset(&self) -> Offset {
        self.ctx.offset(self.base + self.pos)
    }

    /// Reads the next element (either tag form) and skips its padding.
    fn element(&mut self, what: &'static str) -> Result<Element<'a>, MatError> {
        let tag_at = self.base + self.pos;
        let rest = self.bytes.get(self.pos..).unwrap_or_default();
        let (Some(w0), Some(w1)) = (rest.get(0..4), rest.get(4..8)) else {
            return Err(MatError::Truncated {
                at: self.ctx.offset(tag_at),
                what,
                needed: 8,
                available: rest.len(),
            });
        };
        let first = self.ctx.u32(w0);
        if first >> 16 != 0 {
            // Small data element: (size << 16) | type, then up to 4 bytes of data in the tag.
            let size = (first >> 16) as usize;
            let Some(data) = w1.get(..size) else {
                return Err(MatError::Inconsistent {
                    at: self.ctx.offset(tag_at),
                    reason: format!("small data element claims {size} bytes (at most 4 fit)"),
                });
            };
            self.pos += 8;
            return Ok(Element { ty: first & 0xffff, data, tag_at, data_at: tag_at + 4 });
        }
        let size = self.ctx.u32(w1) as usize;
        let Some(data) = rest.get(8..).and_then(|r| r.get(..size)) else {
            return Err(MatError::Truncated {
                at: self.ctx.offset(tag_at + 8),
                what,
                needed: size,
                available: rest.len() - 8,
            });
        };
        self.pos += 8 + size;
        if first != MI_COMPRESSED {
            self.pos += ((8 - size % 8) % 8).min(self.remaining());
        }
        Ok(Element { ty: first, data, tag_at, data_at: tag_at + 8 })
    }

    /// Reads the next element and requires one of the `allowed` types.
    fn next_of(&mut self, allowed: &[u32], what: &'static str) -> Result<Element<'a>, MatError> {
        let el = self.element(what)?;
        if allowed.contains(&el.ty) {
            Ok(el)
        } else {
            Err(MatError::UnsupportedType { at: self.ctx.offset(el.tag_at), data_type: el.ty, context: what })
        }
    }
}

/// Reads every variable of a level-5 MAT-file, in file order, as `(name, value)` pairs.
///
/// Errors name the problem and its byte offset (see [`MatError`]); no input panics. Cost: O(n) in the
/// file size plus the inflated size (at most [`MAX_INFLATED`] bytes).
///
/// ```
/// // A 128-byte header followed by nothing: a valid, empty file.
/// let mut bytes = vec![b' '; 128];
/// bytes[124..128].copy_from_slice(&[0x00, 0x01, b'I', b'M']);
/// assert!(gpmds::mat::read_mat(&bytes).unwrap().is_empty());
/// assert!(gpmds::mat::read_mat(&bytes[..100]).is_err());
/// ```
pub fn read_mat(bytes: &[u8]) -> Result<Vec<(String, MatValue)>, MatError> {
    let ctx = read_header(bytes)?;
    let body = bytes.get(HEADER_LEN..).unwrap_or_default();
    let mut reader = Reader::new(body, HEADER_LEN, ctx);
    let mut budget = MAX_INFLATED;
    let mut vars = Vec::new();
    while !reader.at_end() {
        let el = reader.element("variable")?;
        match el.ty {
            MI_MATRIX => vars.push(parse_matrix(&el, ctx, 0)?),
            MI_COMPRESSED => {
                let inflated = inflate(&el, &mut budget)?;
                let inner_ctx = Ctx { inflated_from: Some(el.data_at), ..ctx };
                let mut inner = Reader::new(&inflated, 0, inner_ctx);
                while !inner.at_end() {
                    let e = inner.next_of(&[MI_MATRIX], "compressed variable")?;
                    vars.push(parse_matrix(&e, inner_ctx, 0)?);
                }
            }
            other => {
                return Err(MatError::UnsupportedType {
                    at: ctx.offset(el.tag_at),
                    data_type: other,
                    context: "top-level variable",
                });
            }
        }
    }
    Ok(vars)
}

/// Checks the header and returns the byte order it announces.
fn read_header(bytes: &[u8]) -> Result<Ctx, MatError> {
    let Some(header) = bytes.get(..HEADER_LEN) else {
        return Err(MatError::Truncated {
            at: Offset { at: 0, inflated_from: None },
            what: "128-byte header",
            needed: HEADER_LEN,
            available: bytes.len(),
        });
    };
    let big_endian = match &header[126..128] {
        b"IM" => false,
        b"MI" => true,
        other => {
            return Err(MatError::BadHeader {
                at: 126,
                reason: format!("endianness indicator is {other:02x?}, expected \"IM\" or \"MI\""),
            });
        }
    };
    let ctx = Ctx { big_endian, inflated_from: None };
    let version = u16::from_le_bytes(ctx.bytes(&header[124..126]));
    if version != 0x0100 {
        return Err(MatError::BadHeader {
            at: 124,
            reason: format!("version is {version:#06x}, expected 0x0100 (level 5; v7.3 files are HDF5)"),
        });
    }
    Ok(ctx)
}

/// Inflates one `miCOMPRESSED` element, charging its output to `budget`.
fn inflate(el: &Element<'_>, budget: &mut usize) -> Result<Vec<u8>, MatError> {
    let limit = el.data.len().saturating_mul(MAX_DEFLATE_RATIO).saturating_add(1024).min(*budget);
    match decompress_to_vec_zlib_with_limit(el.data, limit) {
        Ok(out) => {
            *budget -= out.len().min(*budget);
            Ok(out)
        }
        Err(e) => {
            let reason = match e.status {
                TINFLStatus::HasMoreOutput => format!("output exceeds the {limit}-byte cap"),
                TINFLStatus::FailedCannotMakeProgress => "zlib stream ends early".to_owned(),
                TINFLStatus::Adler32Mismatch => "zlib checksum mismatch".to_owned(),
                other => format!("invalid zlib stream ({other:?})"),
            };
            Err(MatError::Decompress { at: el.data_at, reason })
        }
    }
}

/// Decodes the data of a numeric element (any integer or float `mi*` type) into `f64`.
fn numbers(el: &Element<'_>, ctx: Ctx, what: &'static str) -> Result<Vec<f64>, MatError> {
    let width = match el.ty {
        MI_INT8 | MI_UINT8 => 1,
        MI_INT16 | MI_UINT16 => 2,
        MI_INT32 | MI_UINT32 | MI_SINGLE => 4,
        MI_DOUBLE | MI_INT64 | MI_UINT64 => 8,
        other => {
            return Err(MatError::UnsupportedType {
                at: ctx.offset(el.tag_at),
                data_type: other,
                context: what,
            });
        }
    };
    if !el.data.len().is_multiple_of(width) {
        return Err(MatError::Inconsistent {
            at: ctx.offset(el.tag_at),
            reason: format!(
                "{what}: {} bytes is not a whole number of {}-byte {} values",
                el.data.len(),
                width,
                type_name(el.ty)
            ),
        });
    }
    let chunks = el.data.chunks_exact(width);
    let out = match el.ty {
        MI_INT8 => chunks.map(|c| f64::from(i8::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_UINT8 => chunks.map(|c| f64::from(c[0])).collect(),
        MI_INT16 => chunks.map(|c| f64::from(i16::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_UINT16 => chunks.map(|c| f64::from(u16::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_INT32 => chunks.map(|c| f64::from(i32::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_UINT32 => chunks.map(|c| f64::from(u32::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_SINGLE => chunks.map(|c| f64::from(f32::from_le_bytes(ctx.bytes(c)))).collect(),
        MI_INT64 => chunks.map(|c| i64::from_le_bytes(ctx.bytes(c)) as f64).collect(),
        MI_UINT64 => chunks.map(|c| u64::from_le_bytes(ctx.bytes(c)) as f64).collect(),
        _ => chunks.map(|c| f64::from_le_bytes(ctx.bytes(c))).collect(),
    };
    Ok(out)
}

/// Decodes the body of one `miMATRIX` element into its name and value.
fn parse_matrix(el: &Element<'_>, ctx: Ctx, depth: usize) -> Result<(String, MatValue), MatError> {
    let at = ctx.offset(el.tag_at);
    if depth > MAX_DEPTH {
        return Err(MatError::TooDeep { at, limit: MAX_DEPTH });
    }
    if el.data.is_empty() {
        // An empty miMATRIX stands for the empty double array [] (used for unset cells).
        let value =
            MatValue::Numeric { class: NumericClass::Double, dims: vec![0, 0], data: Vec::new(), imag: None };
        return Ok((String::new(), value));
    }
    let mut r = Reader::new(el.data, el.data_at, ctx);

    let flags_at = r.offset();
    let flags_el = r.next_of(&[MI_UINT32], "array flags")?;
    let Some(word) = flags_el.data.get(0..4) else {
        return Err(MatError::Inconsistent {
            at: flags_at,
            reason: format!("array flags hold {} bytes, need at least 4", flags_el.data.len()),
        });
    };
    let flags = ctx.u32(word);
    let class = (flags & 0xff) as u8;
    let complex = flags & FLAG_COMPLEX != 0;
    let logical = flags & FLAG_LOGICAL != 0;

    let dims_at = r.offset();
    let dims_el = r.next_of(&[MI_INT32], "dimensions")?;
    let raw_dims = numbers(&dims_el, ctx, "dimensions")?;
    if raw_dims.len() < 2 {
        return Err(MatError::Inconsistent {
            at: dims_at,
            reason: format!("dimensions array has {} entries, need at least 2", raw_dims.len()),
        });
    }
    if let Some(bad) = raw_dims.iter().find(|d| **d < 0.0) {
        return Err(MatError::Inconsistent { at: dims_at, reason: format!("negative dimension {bad}") });
    }
    let dims: Vec<usize> = raw_dims.iter().map(|&d| d as usize).collect();
    let Some(numel) = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d)) else {
        return Err(MatError::Inconsistent {
            at: dims_at,
            reason: format!("dimensions {dims:?} overflow the element count"),
        });
    };

    let name_el = r.next_of(&[MI_INT8, MI_UINT8, MI_UTF8], "array name")?;
    let name = String::from_utf8_lossy(name_el.data).into_owned();

    let value = match class {
        1 => {
            let mut items = Vec::with_capacity(numel.min(r.remaining() / 8));
            for _ in 0..numel {
                let cell = r.next_of(&[MI_MATRIX], "cell element")?;
                items.push(parse_matrix(&cell, ctx, depth + 1)?.1);
            }
            MatValue::Cell { dims, items }
        }
        2 => parse_struct(&mut r, ctx, depth, dims, numel)?,
        4 => {
            let text = if r.at_end() { String::new() } else { decode_chars(&r.element("char data")?, ctx)? };
            MatValue::Char { dims, text }
        }
        6..=15 => {
            let class = if logical {
                NumericClass::Logical
            } else {
                match class {
                    6 => NumericClass::Double,
                    7 => NumericClass::Single,
                    8 => NumericClass::Int8,
                    9 => NumericClass::UInt8,
                    10 => NumericClass::Int16,
                    11 => NumericClass::UInt16,
                    12 => NumericClass::Int32,
                    13 => NumericClass::UInt32,
                    14 => NumericClass::Int64,
                    _ => NumericClass::UInt64,
                }
            };
            let data = numeric_part(&mut r, ctx, numel, "real part")?;
            let imag = if complex { Some(numeric_part(&mut r, ctx, numel, "imaginary part")?) } else { None };
            MatValue::Numeric { class, dims, data, imag }
        }
        other => return Err(MatError::UnsupportedClass { at: flags_at, class: other }),
    };
    Ok((name, value))
}

/// Reads one numeric sub-element and checks it holds exactly `numel` values.
fn numeric_part(
    r: &mut Reader<'_>,
    ctx: Ctx,
    numel: usize,
    what: &'static str,
) -> Result<Vec<f64>, MatError> {
    let at = r.offset();
    let el = r.element(what)?;
    let values = numbers(&el, ctx, what)?;
    if values.len() != numel {
        return Err(MatError::Inconsistent {
            at,
            reason: format!("{what} holds {} values but the dimensions give {numel}", values.len()),
        });
    }
    Ok(values)
}

/// Reads the field-name length, the field names and the field values of a struct array.
fn parse_struct(
    r: &mut Reader<'_>,
    ctx: Ctx,
    depth: usize,
    dims: Vec<usize>,
    numel: usize,
) -> Result<MatValue, MatError> {
    let len_at = r.offset();
    let len_el = r.next_of(&[MI_INT32], "field name length")?;
    let name_len = match numbers(&len_el, ctx, "field name length")?.as_slice() {
        [n] if *n >= 0.0 => *n as usize,
        other => {
            return Err(MatError::Inconsistent {
                at: len_at,
                reason: format!("field name length must be one non-negative int32, got {other:?}"),
            });
        }
    };
    let names_at = r.offset();
    let names_el = r.next_of(&[MI_INT8, MI_UINT8], "field names")?;
    let names = names_el.data;
    let fields: Vec<String> = if names.is_empty() {
        Vec::new()
    } else if name_len == 0 || !names.len().is_multiple_of(name_len) {
        return Err(MatError::Inconsistent {
            at: names_at,
            reason: format!("{} bytes of field names do not split into {name_len}-byte names", names.len()),
        });
    } else {
        names
            .chunks_exact(name_len)
            .map(|chunk| {
                let end = chunk.iter().position(|&b| b == 0).unwrap_or(chunk.len());
                String::from_utf8_lossy(&chunk[..end]).into_owned()
            })
            .collect()
    };
    let Some(count) = numel.checked_mul(fields.len()) else {
        return Err(MatError::Inconsistent {
            at: names_at,
            reason: format!("{numel} elements x {} fields overflows", fields.len()),
        });
    };
    let mut values = Vec::with_capacity(count.min(r.remaining() / 8));
    for _ in 0..count {
        let el = r.next_of(&[MI_MATRIX], "struct field value")?;
        values.push(parse_matrix(&el, ctx, depth + 1)?.1);
    }
    Ok(MatValue::Struct { dims, fields, values })
}

/// Decodes char data stored as UTF-8/UTF-16/UTF-32 or as 8/16-bit code units.
fn decode_chars(el: &Element<'_>, ctx: Ctx) -> Result<String, MatError> {
    match el.ty {
        MI_UTF8 | MI_UINT8 | MI_INT8 => Ok(String::from_utf8_lossy(el.data).into_owned()),
        MI_UINT16 | MI_UTF16 => {
            let units = numbers(&Element { ty: MI_UINT16, ..*el }, ctx, "char data")?;
            Ok(char::decode_utf16(units.iter().map(|&u| u as u16))
                .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
                .collect())
        }
        MI_UTF32 | MI_UINT32 | MI_INT32 => {
            let units = numbers(&Element { ty: MI_UINT32, ..*el }, ctx, "char data")?;
            Ok(units
                .iter()
                .map(|&u| char::from_u32(u as u32).unwrap_or(char::REPLACEMENT_CHARACTER))
                .collect())
        }
        other => Err(MatError::UnsupportedType {
            at: ctx.offset(el.tag_at),
            data_type: other,
            context: "char data",
        }),
    }
}
