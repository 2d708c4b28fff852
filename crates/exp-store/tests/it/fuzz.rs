//! Fuzzing the library reader with proptest: real library files, mutated (bytes flipped,
//! overwritten, cut, duplicated), must give `Ok` or an error, never a panic. With the CRC
//! checks off (data, summary and chunk CRCs) and seeds with uncompressed chunks, the
//! mutations reach the MCAP, bincode and validation layers behind them; a sanity test
//! checks that they do (some mutants decode, some fail in the record decoder).
//!
//! CI runs a short smoke run. For a long run:
//! `EXP_FUZZ_CASES=200000 cargo test -p exp-store --release --test it fuzz -- --nocapture`.

use std::path::Path;
use std::sync::OnceLock;

use exp_store::format::{self, DecodeOptions};
use proptest::prelude::*;

use crate::common;

fn seeds() -> &'static [Vec<u8>] {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let p = Path::new("seed.mcap");
        let zstd: Vec<Vec<u8>> = [(0, 1), (3, 5), (40, 30)]
            .iter()
            .enumerate()
            .map(|(i, &(n, k))| {
                format::encode_library(p, &common::library(n, k, i as u64)).unwrap()
            })
            .collect();
        // Uncompressed copies: with the CRC checks off, mutations reach the records, the
        // bincode decoder and exp-core's validation directly.
        let raw: Vec<Vec<u8>> = zstd
            .iter()
            .map(|b| common::rewrite_with(b, None, |_| {}, |r| r))
            .collect();
        zstd.into_iter().chain(raw).collect()
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Set(usize, u8),
    Truncate(usize),
    /// Copy `len` bytes from one offset over another (moves records, indexes, lengths).
    Splice(usize, usize, usize),
    /// Write a little-endian u64 (a length or offset field) at an offset.
    Word(usize, u64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    prop_oneof![
        4 => (at, 1..=255u8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        2 => (at, any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        1 => at.prop_map(Mutation::Truncate),
        1 => (at, at, 1..64usize).prop_map(|(a, b, n)| Mutation::Splice(a, b, n)),
        2 => (at, prop_oneof![Just(0u64), Just(u64::MAX), Just(1 << 40), 0..100_000u64])
            .prop_map(|(i, w)| Mutation::Word(i, w)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len();
    if n == 0 {
        return;
    }
    match *m {
        Mutation::Flip(i, b) => bytes[i % n] ^= b,
        Mutation::Set(i, b) => bytes[i % n] = b,
        Mutation::Truncate(i) => bytes.truncate(i % n),
        Mutation::Splice(a, b, len) => {
            let (a, b) = (a % n, b % n);
            let len = len.min(n - a).min(n - b);
            let src = bytes[a..a + len].to_vec();
            bytes[b..b + len].copy_from_slice(&src);
        }
        Mutation::Word(i, w) => {
            let i = i % n;
            let end = (i + 8).min(n);
            bytes[i..end].copy_from_slice(&w.to_le_bytes()[..end - i]);
        }
    }
}

fn cases() -> u32 {
    std::env::var("EXP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_libraries_never_panic(seed in 0..6usize, muts in proptest::collection::vec(mutation(), 1..6)) {
        let mut bytes = seeds()[seed].clone();
        for m in &muts {
            apply(&mut bytes, m);
        }
        let path = Path::new("fuzz.mcap");
        for verify_crcs in [false, true] {
            match format::decode_library_with(path, &bytes, DecodeOptions { verify_crcs }) {
                Ok(_) => {}
                Err(e) => prop_assert!(e.to_string().starts_with("fuzz.mcap: "), "{e}"),
            }
        }
    }
}

/// The fuzzer is not stuck at the checksums: without them, mutants of uncompressed files
/// reach the record decoder and validation (and some still decode).
#[test]
fn mutations_reach_the_record_decoder() {
    let bytes = &seeds()[5];
    let (mut decoded, mut record_errors, mut experience_errors) = (0, 0, 0);
    for i in (0..bytes.len()).step_by(3) {
        let mut b = bytes.clone();
        b[i] ^= 0x01;
        match format::decode_library_with(
            Path::new("x.mcap"),
            &b,
            DecodeOptions { verify_crcs: false },
        ) {
            Ok(_) => decoded += 1,
            Err(exp_store::Error::BadRecord { .. }) => record_errors += 1,
            Err(
                exp_store::Error::BadExperience { .. }
                | exp_store::Error::CovarianceMismatch { .. },
            ) => {
                experience_errors += 1;
            }
            Err(_) => {}
        }
    }
    assert!(
        decoded > 100 && record_errors > 0 && experience_errors > 0,
        "{decoded} {record_errors} {experience_errors}"
    );
}

/// Regression (found by `cargo fuzz run load_library`): a malformed attachment record made
/// the `mcap` crate's record parser slice out of bounds and panic. The readers no longer
/// hand attachments to it.
#[test]
fn a_malformed_attachment_record_is_an_error() {
    let mut b = mcap::MAGIC.to_vec();
    // Attachment: 34-byte body whose header says more than the body holds.
    b.push(0x09);
    b.extend_from_slice(&34u64.to_le_bytes());
    b.extend_from_slice(&[0; 34]);
    let footer_at = b.len() as u64;
    // Footer: summary starts at the footer (empty summary), no CRC.
    b.push(0x02);
    b.extend_from_slice(&20u64.to_le_bytes());
    b.extend_from_slice(&footer_at.to_le_bytes());
    b.extend_from_slice(&0u64.to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    b.extend_from_slice(mcap::MAGIC);
    for verify_crcs in [false, true] {
        let err =
            format::decode_library_with(Path::new("att.mcap"), &b, DecodeOptions { verify_crcs })
                .unwrap_err();
        assert!(err.to_string().starts_with("att.mcap: "), "{err}");
    }
    // The same record inside a log is skipped by the importer's linear reader.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("att.mcap");
    std::fs::write(&path, &b).unwrap();
    let err = exp_store::import_log(&path, &exp_store::ImportOptions::new()).unwrap_err();
    assert!(err.to_string().contains("att.mcap"), "{err}");
}
