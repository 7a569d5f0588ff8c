//! Fuzz target: content sniffing plus whichever reader it picks (C3D or the text formats)
//! must return Ok or Err, never panic, on any bytes; and whatever it reads must write as
//! Parquet ([`common::writes_as_parquet`]).
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.bin");
    if let Ok(rec) = freexo_io::sniff::parse_bytes(data, path) {
        common::writes_as_parquet(rec, path);
    }
});
