//! The golden harness's manifest parser on arbitrary text: a manifest or an error, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = halfway::harness::parse_manifest(text, Path::new("fuzz/manifest.json"));
    }
});
