//! The long fuzz run of every loader (issue 14), not part of CI: `scripts/fuzz-loaders` runs it with
//! 1,000,000 mutated inputs per loader (`GPMDS_FUZZ_CASES` sets the count). Each input is a seeded
//! mutation of a valid file: byte overwrites, insertions, deletions, truncation, duplicated runs and
//! splices of tokens that loaders find hard (NaN, huge numbers, brackets). A loader may accept or
//! reject an input; it must never panic. A panicking input is written to
//! `test-artifacts/fuzz-<loader>.bin` and fails the run. (`tests/mat_reader.rs` and
//! `tests/lasa_files.rs` run short proptest fuzzes in CI.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::panic::{AssertUnwindSafe, catch_unwind};

use gpmds::demo_csv::parse_csv_bytes;
use gpmds::dynamics::{BaseDynamics, LinearDynamics};
use gpmds::lasa::parse_lasa;
use gpmds::model::ModelSettings;
use gpmds::session::Session;
use gpmds::share;
use support::{COMPRESSED, PLAIN, XorShift, encode_mat, synthetic_lasa};

const TOKENS: [&[u8]; 12] =
    [b"NaN", b"1e309", b"-", b"{", b"}", b"[", b"]", b"\"", b",", b"\n", b"\0\0\0\x0e", b"0,inf,1,2\n"];

struct Mutator(XorShift);

impl Mutator {
    fn next(&mut self) -> u64 {
        self.0.next()
    }
    fn below(&mut self, n: usize) -> usize {
        self.0.below(n as u64) as usize
    }

    /// One to four edits of `base`.
    fn mutate(&mut self, base: &[u8]) -> Vec<u8> {
        let mut b = base.to_vec();
        for _ in 0..=self.below(4) {
            let at = self.below(b.len() + 1);
            match self.below(6) {
                0 if !b.is_empty() => {
                    let i = at.min(b.len() - 1);
                    b[i] = self.next() as u8;
                }
                1 => b.insert(at, self.next() as u8),
                2 if at < b.len() => {
                    let end = (at + 1 + self.below(16)).min(b.len());
                    b.drain(at..end);
                }
                3 => b.truncate(at),
                4 if at < b.len() => {
                    let end = (at + 1 + self.below(64)).min(b.len());
                    let run = b[at..end].to_vec();
                    b.splice(at..at, run);
                }
                _ => {
                    let token = TOKENS[self.below(TOKENS.len())];
                    b.splice(at..at, token.iter().copied());
                }
            }
        }
        b
    }
}

/// Feeds `cases` mutations of each base to `load`; returns (accepted, rejected). Panics are caught,
/// saved and fail the run.
fn run(label: &str, bases: &[Vec<u8>], cases: u64, load: impl Fn(&[u8]) -> bool) -> (u64, u64) {
    let mut m = Mutator(XorShift(0x9E37_79B9_7F4A_7C15 ^ label.len() as u64));
    let (mut ok, mut err) = (0, 0);
    let started = std::time::Instant::now();
    for i in 0..cases {
        let input = m.mutate(&bases[(i as usize) % bases.len()]);
        match catch_unwind(AssertUnwindSafe(|| load(&input))) {
            Ok(true) => ok += 1,
            Ok(false) => err += 1,
            Err(_) => {
                let path = format!("test-artifacts/fuzz-{label}.bin");
                let _ = std::fs::create_dir_all("test-artifacts");
                let _ = std::fs::write(&path, &input);
                panic!("{label}: input {i} panicked (saved to {path})");
            }
        }
    }
    eprintln!(
        "fuzz {label}: {cases} mutated inputs in {:.1} s, {ok} accepted, {err} rejected, 0 panics",
        started.elapsed().as_secs_f64()
    );
    (ok, err)
}

fn cases() -> u64 {
    std::env::var("GPMDS_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1_000_000)
}

fn session_json() -> String {
    let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap());
    let mut s = Session::new(base, ModelSettings::default(), Default::default()).unwrap();
    s.begin_stroke().unwrap();
    for k in 0..40 {
        let t = f64::from(k) / 60.0;
        s.push_sample(t, &[-0.6 + 0.6 * t, 0.4 + 0.2 * (3.0 * t).sin()]).unwrap();
    }
    s.end_stroke();
    s.to_json()
}

#[test]
#[ignore = "long: run by scripts/fuzz-loaders"]
fn fuzz_every_loader() {
    let n = cases();
    // .mat: synthetic LASA-like files (plain and compressed), plus a real LASA file when present.
    let mut mats =
        vec![encode_mat(&synthetic_lasa(2, 20), PLAIN), encode_mat(&synthetic_lasa(2, 20), COMPRESSED)];
    match std::fs::read("../shared/lasa/Angle.mat") {
        Ok(real) => mats.push(real),
        Err(_) => eprintln!("fuzz: ../shared/lasa/Angle.mat absent, .mat seeds are synthetic only"),
    }
    let (ok, err) = run("mat", &mats, n, |b| parse_lasa("fuzz", b).is_ok());
    assert_eq!(ok + err, n);

    let mut csv = String::from("demo,t,x,y\n");
    for i in 0..30 {
        let u = f64::from(i) / 29.0;
        csv.push_str(&format!("0,{},{},{}\n1,{},{},{}\n", u, 1.0 - u, u * u, u, 0.5 - u, u));
    }
    let csv3 = "demo,t,x,y,z\n0,0,1,0,0\n0,0.5,0.5,0.1,0.2\n0,1,0,0,0\n".to_owned();
    run("csv", &[csv.into_bytes(), csv3.into_bytes()], n, |b| parse_csv_bytes(b).is_ok());

    let json = session_json();
    run("session", &[json.clone().into_bytes()], n, |b| {
        std::str::from_utf8(b).is_ok_and(|t| Session::from_json(t).is_ok())
    });

    let link = share::encode(&json);
    run("share", &[link.into_bytes()], n, |b| {
        std::str::from_utf8(b).is_ok_and(|t| share::decode_session(t).is_ok())
    });
}
