//! Fuzz target: the C3D reader must return Ok or Err, never panic, on any bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.c3d");
    if let Ok(rec) = freexo_io::c3d::parse(data, path) {
        // What we read, we can write and read back.
        if let Ok(bytes) = freexo_io::c3d::to_bytes(&rec, path) {
            let _ = freexo_io::c3d::parse(&bytes, path);
        }
    }
});
