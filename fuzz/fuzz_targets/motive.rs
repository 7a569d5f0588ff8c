//! Fuzz target: the OptiTrack Motive CSV reader (`text::motive::parse`: markers, rigid-body
//! poses, both layout generations), called directly (no content sniffing), must return Ok
//! or Err, never panic, on any bytes (decoded as `sniff` does: BOM stripped, invalid UTF-8
//! replaced); what it reads must write as Parquet ([`common::writes_as_parquet`]). The up
//! axis alternates with the input's length, so both axis conventions run.
#![no_main]

mod common;

use freexo_io::text::{self, motive::MotiveUp};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.csv");
    let (txt, _lossy) = text::decode(data);
    let up = if data.len() % 2 == 0 {
        MotiveUp::Y
    } else {
        MotiveUp::Z
    };
    if let Ok(rec) = text::motive::parse(&txt, path, up) {
        common::writes_as_parquet(rec, path);
    }
});
