//! `freexo synth -o DIR [--seed S] [--noise-mm σ] [--no-gaps] [--noise-free]`: the synthetic
//! ADL sessions ([`crate::synth`]) as C3D (our writer), Vicon Nexus CSV and ground-truth
//! Parquet:
//!
//! ```text
//! DIR/c3d/<session>/<session>_<motion>.c3d
//! DIR/nexus_csv/<session>/<session>_<motion>.csv
//! DIR/truth/<session>/<session>_<motion>.truth.parquet   (schema::synth_truth)
//! DIR/synth.json                                          (the generator config)
//! ```
//! Deterministic: the same seed and options give byte-identical files.

use crate::batch::write_bytes;
use crate::parquet_io::pq_err;
use crate::synth::{SynthConfig, SynthTrial, generate};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Command-line arguments of `freexo synth`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// RNG seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Marker noise σ per coordinate, millimetres.
    #[arg(long, value_name = "MM", default_value_t = 0.5)]
    pub noise_mm: f64,
    /// No marker gaps.
    #[arg(long)]
    pub no_gaps: bool,
    /// No noise and no gaps.
    #[arg(long)]
    pub noise_free: bool,
}

impl Args {
    /// The generator config these arguments select. Errors on a negative or non-finite noise.
    pub fn config(&self) -> Result<SynthConfig> {
        if !self.noise_mm.is_finite() || self.noise_mm < 0.0 {
            return Err(Error::Malformed {
                path: PathBuf::from("--noise-mm"),
                field: "--noise-mm".into(),
                value: self.noise_mm.to_string(),
                reason: "expected a finite value ≥ 0 (millimetres)".into(),
            });
        }
        let mut cfg = SynthConfig {
            seed: self.seed,
            noise_m: self.noise_mm * 1e-3,
            ..SynthConfig::default()
        };
        if self.no_gaps {
            cfg.gaps_per_min = 0.0;
        }
        if self.noise_free {
            cfg = cfg.noise_free();
        }
        Ok(cfg)
    }
}

/// Writes one trial's ground truth (schema [`crate::schema::synth_truth`]) atomically.
pub fn write_truth(t: &SynthTrial, path: &Path, cfg: &SynthConfig) -> Result<()> {
    use arrow_array::{ArrayRef, Float64Array, UInt32Array};
    use std::sync::Arc;
    let tr = &t.truth;
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt32Array::from(tr.frame.clone())),
        Arc::new(Float64Array::from(tr.time_s.clone())),
        Arc::new(UInt32Array::from(tr.repetition.clone())),
    ];
    for v in [
        &tr.phi_po,
        &tr.phi_az,
        &tr.phi_ed,
        &tr.phi_pr,
        &tr.humeral_rotation,
        &tr.elbow_flexion,
        &tr.pronation,
    ] {
        cols.push(Arc::new(Float64Array::from(v.clone())));
    }
    for k in 0..3 {
        cols.push(Arc::new(Float64Array::from(
            tr.w_m.iter().map(|w| w[k]).collect::<Vec<_>>(),
        )));
    }
    let batch = arrow_array::RecordBatch::try_new(crate::schema::synth_truth(), cols)
        .map_err(|e| pq_err(path, e))?;
    let meta = serde_json::json!({
        "session": t.session,
        "motion": t.motion.as_str(),
        "subject": cfg.subject,
        "seed": cfg.seed,
        "rhythm": "de Groot & Brand 2001, Clin Biomech 16:735–743: published clavicle regression (coefficients as transcribed in AbdnBiomechEng/TechForParalysis estimate_shoulder_angles.m), GH rigid with the clavicle about Oc, plus our fade-in, softplus and per-motion terms; see pipeline/src/synth/rhythm.rs",
    });
    crate::angles::write_batch_atomic(
        path,
        &batch,
        crate::schema::ANGLES_METADATA_KEY,
        meta.to_string(),
        &crate::parquet_io::TRUTH_DICTIONARY_COLUMNS,
    )
}

/// Decimals of the millimetre values in the written Nexus CSV files: 3 = 0.001 mm, far below
/// the 0.5 mm marker noise; it halves the files (full f64 precision needs 17 digits) so the
/// committed sample stays within its size budget.
pub const NEXUS_CSV_DECIMALS: usize = 3;

/// Rewrites the numeric data cells of a Nexus CSV text (rows starting with a frame number;
/// cells after `Frame` and `Sub Frame`) with `decimals` fixed decimals; empty cells (gaps),
/// header rows and the frame columns are kept as they are.
pub fn round_csv_values(csv: &str, decimals: usize) -> String {
    let mut out = String::with_capacity(csv.len());
    for line in csv.split_inclusive('\n') {
        let body = line.trim_end_matches(['\r', '\n']);
        let is_data = body.starts_with(|c: char| c.is_ascii_digit()) && body.contains(',');
        if !is_data {
            out.push_str(line);
            continue;
        }
        for (i, cell) in body.split(',').enumerate() {
            if i > 0 {
                out.push(',');
            }
            match cell.parse::<f64>() {
                Ok(v) if i >= 2 && v.is_finite() => {
                    use std::fmt::Write;
                    let _ = write!(out, "{v:.decimals$}");
                }
                _ => out.push_str(cell),
            }
        }
        out.push_str(&line[body.len()..]);
    }
    out
}

/// Generates and writes everything; returns the files written.
pub fn write_all(cfg: &SynthConfig, out: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for t in generate(cfg) {
        let name = t.recording.trial.clone().unwrap_or_else(|| "trial".into());
        let c3d_path = out.join("c3d").join(&t.session).join(format!("{name}.c3d"));
        write_bytes(&c3d_path, &crate::c3d::to_bytes(&t.recording, &c3d_path)?)?;
        written.push(c3d_path);
        let csv_path = out
            .join("nexus_csv")
            .join(&t.session)
            .join(format!("{name}.csv"));
        let csv = round_csv_values(
            &crate::text::nexus_csv::to_string(&t.recording),
            NEXUS_CSV_DECIMALS,
        );
        write_bytes(&csv_path, csv.as_bytes())?;
        written.push(csv_path);
        let truth_path = out
            .join("truth")
            .join(&t.session)
            .join(format!("{name}.truth.parquet"));
        write_truth(&t, &truth_path, cfg)?;
        written.push(truth_path);
    }
    let cfg_path = out.join("synth.json");
    let json = serde_json::to_string_pretty(cfg).unwrap_or_default();
    write_bytes(&cfg_path, json.as_bytes())?;
    written.push(cfg_path);
    Ok(written)
}

/// Runs `freexo synth`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let cfg = args.config()?;
    let files = write_all(&cfg, &args.out)?;
    eprintln!(
        "freexo synth: seed {}, {} sessions, {} files under {}",
        cfg.seed,
        cfg.sessions.len(),
        files.len(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rounding_keeps_headers_frames_and_gaps() {
        let csv = "Trajectories\n60\n,,s:IJ,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n1,0,1499.5758522922324,-797.2283291079118,\n2,0,,,\n";
        let r = round_csv_values(csv, 3);
        assert_eq!(
            r,
            "Trajectories\n60\n,,s:IJ,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n1,0,1499.576,-797.228,\n2,0,,,\n"
        );
    }
}
