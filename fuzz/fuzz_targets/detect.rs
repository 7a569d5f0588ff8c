//! Fuzz target: format detection (`sniff::detect`, `sniff::foreign_format`,
//! `sniff::expect_format`) never panics, and agrees with the reader entry point: bytes
//! `detect` recognises as no format are refused by `sniff::parse_bytes`, with a message that
//! carries no raw control character (file bytes are shown escaped). `expect_format` accepts
//! exactly the detected format's name.
#![no_main]

use freexo_io::sniff;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// The format names `expect_format` takes.
const FORMATS: [&str; 5] = ["c3d", "nexus_csv", "trc", "motive_csv", "qualisys_tsv"];

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.c3d");
    let detected = sniff::detect(data);
    if sniff::foreign_format(data).is_some() {
        assert_eq!(
            detected, None,
            "a foreign signature is detected as a format"
        );
    }
    let accepted = FORMATS
        .iter()
        .filter(|f| sniff::expect_format(data, path, f).is_ok())
        .count();
    assert_eq!(
        accepted,
        usize::from(detected.is_some()),
        "expect_format disagrees with detect ({detected:?})"
    );
    if detected.is_none() {
        let err = sniff::parse_bytes(data, path).expect_err("an undetected format parses");
        let msg = err.to_string();
        assert!(
            !msg.chars().any(char::is_control),
            "raw control character in {msg:?}"
        );
    }
});
