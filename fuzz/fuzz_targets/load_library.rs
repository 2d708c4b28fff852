//! Any bytes given to the library reader give a library or an error naming the file, never
//! a panic, an abort or an unbounded allocation; with and without the CRC checks (without
//! them, mutations reach the MCAP, bincode and validation layers behind the checksums).
#![no_main]

use std::path::Path;

use exp_store::format::{DecodeOptions, decode_library, decode_library_with};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.mcap");
    let checked = decode_library(path, data);
    let unchecked = decode_library_with(path, data, DecodeOptions { verify_crcs: false });
    for r in [checked, unchecked] {
        if let Err(e) = r {
            assert!(e.to_string().starts_with("fuzz.mcap: "), "{e}");
        }
    }
});
