//! Sessions as URL fragments: `s1.` + base64url (RFC 4648 §5, no padding) of the raw-deflated session
//! JSON, so a whole session fits in a link (`https://…/#s1.…`).
//!
//! `decode(encode(json)) == json` for every string. Decoding never panics: every malformed input is a
//! typed [`ShareError`], and inflation is capped at [`MAX_INFLATED`] bytes so a small link cannot
//! expand into gigabytes.

use miniz_oxide::deflate::compress_to_vec;
use miniz_oxide::inflate::{DecompressError, TINFLStatus, decompress_to_vec_with_limit};
use thiserror::Error;

use crate::session::Session;

/// Version tag every encoded string starts with.
pub const PREFIX: &str = "s1.";
/// Largest inflated JSON accepted by [`decode`], bytes (8 MiB).
pub const MAX_INFLATED: usize = 8 << 20;
/// Deflate level used by [`encode`] (0–10; 9 = best ratio of the standard levels).
const LEVEL: u8 = 9;
/// The base64url alphabet.
const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// Why a shared string could not be turned back into a session.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ShareError {
    /// The string does not start with [`PREFIX`].
    #[error("not a gpmds share link: expected it to start with `{PREFIX}`, found `{found}`")]
    BadPrefix {
        /// The first characters found (at most 8).
        found: String,
    },
    /// A character outside the base64url alphabet, or a length no encoder produces.
    #[error("corrupt share link: {0}")]
    BadBase64(String),
    /// The bytes are not a valid deflate stream.
    #[error("corrupt share link: compressed data is invalid ({0})")]
    BadDeflate(String),
    /// The data inflates to more than [`MAX_INFLATED`] bytes.
    #[error("share link expands to more than {limit} bytes")]
    TooLarge {
        /// The cap, bytes.
        limit: usize,
    },
    /// The inflated data is not UTF-8.
    #[error("corrupt share link: the session text is not UTF-8 (byte {offset})")]
    NotUtf8 {
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The JSON is not a valid session ([`Session::from_json`]'s error).
    #[error("the shared session is invalid: {0}")]
    Session(#[from] crate::Error),
}

/// base64url without padding. Output length `ceil(4 n / 3)`; O(n).
pub fn base64url_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], chunk.get(1).copied().unwrap_or(0), chunk.get(2).copied().unwrap_or(0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..=chunk.len() {
            out.push(char::from(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize]));
        }
    }
    out
}

/// Value of one base64url character.
fn sextet(c: u8) -> Option<u32> {
    let v = match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'-' => 62,
        b'_' => 63,
        _ => return None,
    };
    Some(u32::from(v))
}

/// Inverse of [`base64url_encode`]. Rejects padding, other alphabets, a length `= 1 (mod 4)` and
/// non-zero trailing bits, so every accepted string has exactly one decoding. O(n).
pub fn base64url_decode(text: &str) -> Result<Vec<u8>, ShareError> {
    let bytes = text.as_bytes();
    if bytes.len() % 4 == 1 {
        return Err(ShareError::BadBase64(format!("length {} is not a valid base64 length", bytes.len())));
    }
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3 + 2);
    for (c, chunk) in bytes.chunks(4).enumerate() {
        let mut n = 0u32;
        for (i, &ch) in chunk.iter().enumerate() {
            let Some(v) = sextet(ch) else {
                let at = 4 * c + i;
                return Err(ShareError::BadBase64(format!("invalid character {:?} at {at}", char::from(ch))));
            };
            n |= v << (18 - 6 * i);
        }
        let produced = chunk.len() - 1;
        let unused_mask = (1u32 << (24 - 8 * produced)) - 1;
        if produced < 3 && n & unused_mask != 0 {
            return Err(ShareError::BadBase64("non-zero trailing bits".into()));
        }
        out.extend((0..produced).map(|k| (n >> (16 - 8 * k)) as u8));
    }
    Ok(out)
}

/// `PREFIX + base64url(deflate(json))`. Cost O(n) (deflate at level 9).
///
/// ```
/// use gpmds::share::{decode_text, encode};
/// let link = encode("{\"hello\": [1, 2, 3]}");
/// assert!(link.starts_with("s1."));
/// assert_eq!(decode_text(&link).unwrap(), "{\"hello\": [1, 2, 3]}");
/// ```
pub fn encode(json: &str) -> String {
    let mut out = String::from(PREFIX);
    out.push_str(&base64url_encode(&compress_to_vec(json.as_bytes(), LEVEL)));
    out
}

/// [`encode`] of [`Session::to_json`].
pub fn encode_session(session: &Session) -> String {
    encode(&session.to_json())
}

/// Inverse of [`encode`]: the JSON text. Surrounding whitespace and a leading `#` are ignored. Errors:
/// every variant of [`ShareError`] except `Session`. Cost O(inflated size), at most [`MAX_INFLATED`].
pub fn decode_text(link: &str) -> Result<String, ShareError> {
    let link = link.trim();
    let link = link.strip_prefix('#').unwrap_or(link);
    let Some(body) = link.strip_prefix(PREFIX) else {
        return Err(ShareError::BadPrefix { found: link.chars().take(8).collect() });
    };
    let packed = base64url_decode(body)?;
    let bytes = decompress_to_vec_with_limit(&packed, MAX_INFLATED).map_err(inflate_error)?;
    String::from_utf8(bytes).map_err(|e| ShareError::NotUtf8 { offset: e.utf8_error().valid_up_to() })
}

fn inflate_error(e: DecompressError) -> ShareError {
    match e.status {
        TINFLStatus::HasMoreOutput => ShareError::TooLarge { limit: MAX_INFLATED },
        status => ShareError::BadDeflate(format!("{status:?}")),
    }
}

/// Decodes a link and replays the session it holds. A bad link is an error; nothing else changes.
pub fn decode_session(link: &str) -> Result<Session, ShareError> {
    Ok(Session::from_json(&decode_text(link)?)?)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;
    use crate::demonstration::{DemoParams, TrainingPair};
    use crate::dynamics::{BaseDynamics, Dynamics as _, LinearDynamics};
    use crate::model::ModelSettings;
    use proptest::prelude::*;

    fn session() -> Session {
        let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap());
        let mut s = Session::new(base, ModelSettings::default(), DemoParams::default()).unwrap();
        let pairs = (0..40)
            .map(|k| TrainingPair { x: vec![-0.8 + 0.04 * k as f64, 0.5], xdot: vec![0.7, 0.0] })
            .collect();
        s.add_pairs(pairs).unwrap();
        s
    }

    #[test]
    fn sessions_round_trip_through_a_link() {
        let s = session();
        let link = encode_session(&s);
        assert!(link.starts_with(PREFIX));
        assert!(link.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_' || b == b'.'));
        assert!(link.len() < s.to_json().len(), "{} vs {}", link.len(), s.to_json().len());
        let back = decode_session(&format!("#{link}")).unwrap();
        assert_eq!(back.to_json(), s.to_json());
        let probe = [0.1, 0.5];
        assert_eq!(back.model().velocity(&probe), s.model().velocity(&probe));
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        let vectors = [("", ""), ("f", "Zg"), ("fo", "Zm8"), ("foo", "Zm9v"), ("foob", "Zm9vYg")];
        for (plain, coded) in vectors {
            assert_eq!(base64url_encode(plain.as_bytes()), coded);
            assert_eq!(base64url_decode(coded).unwrap(), plain.as_bytes());
        }
        assert_eq!(base64url_encode(&[0xfb, 0xff]), "-_8");
        assert!(matches!(base64url_decode("Zg=="), Err(ShareError::BadBase64(_))));
        assert!(matches!(base64url_decode("Zh"), Err(ShareError::BadBase64(_))));
        assert!(matches!(base64url_decode("Z"), Err(ShareError::BadBase64(_))));
        assert!(matches!(base64url_decode("Zm+v"), Err(ShareError::BadBase64(_))));
    }

    #[test]
    fn corrupt_links_are_typed_errors() {
        let link = encode_session(&session());
        assert!(matches!(decode_session("x1.abc"), Err(ShareError::BadPrefix { .. })));
        assert!(matches!(decode_session("s1.a!c"), Err(ShareError::BadBase64(_))));
        assert!(matches!(decode_session("s1.AAAA"), Err(ShareError::BadDeflate(_))));
        let half = PREFIX.len() + (link.len() - PREFIX.len()) / 8 * 4;
        assert!(matches!(decode_session(&link[..half]), Err(ShareError::BadDeflate(_))));
        assert!(matches!(decode_session(&encode("{\"format\":1}")), Err(ShareError::Session(_))));
        assert!(matches!(decode_session(&encode("not json")), Err(ShareError::Session(_))));
        let packed = compress_to_vec(&[0xff, 0xfe], 6);
        let bad_utf8 = format!("{PREFIX}{}", base64url_encode(&packed));
        assert!(matches!(decode_text(&bad_utf8), Err(ShareError::NotUtf8 { offset: 0 })));
        let bomb = vec![b' '; MAX_INFLATED + 1];
        let big = format!("{PREFIX}{}", base64url_encode(&compress_to_vec(&bomb, 6)));
        assert!(big.len() < 100_000);
        assert_eq!(decode_text(&big), Err(ShareError::TooLarge { limit: MAX_INFLATED }));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn any_text_round_trips(text in ".{0,300}") {
            prop_assert_eq!(decode_text(&encode(&text)).unwrap(), text);
        }

        #[test]
        fn bytes_round_trip_through_base64(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            prop_assert_eq!(base64url_decode(&base64url_encode(&bytes)).unwrap(), bytes);
        }

        #[test]
        fn mutated_links_never_panic(cut in 0usize..400, at in 0usize..400, byte in any::<u8>()) {
            let link = encode_session(&session());
            let mut bytes = link.into_bytes();
            let at = at % bytes.len();
            bytes[at] = byte;
            bytes.truncate(bytes.len() - cut.min(bytes.len()));
            let text = String::from_utf8_lossy(&bytes);
            // Any outcome but a panic is fine; a success must be a valid session.
            if let Ok(s) = decode_session(&text) {
                prop_assert!(Session::from_json(&s.to_json()).is_ok());
            }
        }
    }
}
