//! The demo's synthetic session when no angles files are at hand: `synth` (two sessions of
//! the paper's four motions plus calibration) → the angles stage in memory → angles and marker
//! Parquet files in `DIR`, one per trial (`<trial>.angles.parquet`, `<trial>.markers.parquet`).
//!
//! The angles files are written by `freexo angles`' own writer (`AnglesTable::write_parquet`).

use crate::angles::{AnglesOptions, compute};
use crate::synth::{SynthConfig, generate};
use crate::{Error, Result};
use freexo_io::parquet_io::{WriteOptions, write_markers};
use std::path::{Path, PathBuf};

/// Generates the synthetic sessions (`seed`; `repetitions` per motion, paper: 10) into `dir`
/// and returns the angles files written.
pub fn write_synthetic(dir: &Path, seed: u64, repetitions: u32) -> Result<Vec<PathBuf>> {
    let cfg = SynthConfig {
        seed,
        repetitions,
        ..SynthConfig::default()
    };
    let trials = generate(&cfg);
    let inputs: Vec<(PathBuf, freexo_io::Recording)> = trials
        .iter()
        .map(|t| {
            let name = t
                .recording
                .trial
                .clone()
                .unwrap_or_else(|| format!("{}_{}", t.session, t.motion.as_str()));
            (
                dir.join(format!("{name}.markers.parquet")),
                t.recording.clone(),
            )
        })
        .collect();
    for (p, rec) in &inputs {
        write_markers(rec, p, &WriteOptions::new())?;
    }
    let mut out = Vec::new();
    for ((p, _), r) in inputs
        .iter()
        .zip(compute(&inputs, &AnglesOptions::default()))
    {
        let table = r?;
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".markers.parquet"))
            .ok_or_else(|| Error::Malformed {
                path: p.clone(),
                field: "file name".into(),
                value: p.display().to_string(),
                reason: "expected <trial>.markers.parquet".into(),
            })?;
        let ap = dir.join(format!("{name}.angles.parquet"));
        table.write_parquet(&ap)?;
        out.push(ap);
    }
    Ok(out)
}
