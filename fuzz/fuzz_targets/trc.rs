//! Fuzz target: the TRC reader (`text::trc::parse`), called directly (no content sniffing, so mutations
//! of the first line still reach it), must return Ok or Err, never panic, on any bytes
//! (decoded as `sniff` does: BOM stripped, invalid UTF-8 replaced); what it reads must write as Parquet
//! ([`common::writes_as_parquet`]).
#![no_main]

mod common;

use freexo_io::text;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.trc");
    let (txt, _lossy) = text::decode(data);
    if let Ok(rec) = text::trc::parse(&txt, path) {
        common::writes_as_parquet(rec, path);
    }
});
