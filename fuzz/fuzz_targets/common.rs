//! What every reader target checks after a successful parse (shared by the targets with
//! `mod common;`): whatever a reader returns, with its labels made unique as
//! `sniff::parse_bytes` makes them, writes as Parquet (markers, analog and rigid bodies)
//! without error, up to 20 000 samples (to keep executions fast).

use freexo_io::Recording;
use freexo_io::parquet_io::{self, WriteOptions};
use std::path::Path;

/// Samples above which a parsed recording is not written (a write costs time per sample).
const MAX_SAMPLES_WRITTEN: usize = 20_000;

/// Makes the labels of `rec` unique (as `sniff::parse_bytes` does after every reader), then
/// writes it as the three Parquet tables to a sink; panics (a fuzz finding) when a writer
/// refuses what a reader returned.
pub fn writes_as_parquet(mut rec: Recording, path: &Path) {
    rec.make_labels_unique();
    let rec = &rec;
    let samples = rec.positions_m.len()
        + rec.analog.as_ref().map_or(0, |a| a.samples.len())
        + rec.rigid_bodies.as_ref().map_or(0, |b| b.poses.len());
    if samples > MAX_SAMPLES_WRITTEN {
        return;
    }
    let opts = WriteOptions::new();
    parquet_io::write_markers_to(rec, std::io::sink(), &opts, path)
        .expect("a recording the readers return writes as Parquet");
    parquet_io::write_analog_to(rec, std::io::sink(), &opts, path)
        .expect("analog channels the readers return write as Parquet");
    parquet_io::write_rigid_bodies_to(rec, std::io::sink(), &opts, path)
        .expect("rigid bodies the readers return write as Parquet");
}
