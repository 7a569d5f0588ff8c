//! `freexo angles <markers.parquet|c3d|csv|trc…>... -o OUT [--markers PRESET|FILE]
//! [--side right|left] [--oc x,y,z] [--model FILE] [--gh METHOD] [--fill-gaps MAX_FRAMES]
//! [--motive-up y|z] [--motion-map MAP|FILE] [--jobs N] [--quiet] [--max-failed N|P%]`: one angles Parquet
//! per trial ([`crate::schema::angles`]) at `OUT/<relative dir>/<stem>.angles.parquet`, and
//! `OUT/angles-report.json`. When inputs of one folder share a stem (the same trial exported
//! as C3D, CSV and TRC) the extension is kept, `<trial>.c3d.angles.parquet`
//! ([`batch::output_names`], the rule of `freexo convert`): every input has its own file.
//!
//! Inputs are marker Parquet files from `freexo convert` or mocap files read directly
//! (format by content). They are read first, grouped by subject and session (the recording's
//! `session` metadata, else its folder), and `Oc` is fitted once per group (calibration trial
//! when present, else pooled); then the per-trial tables are computed and written through the
//! batch engine (rayon, progress, per-file errors, atomic writes).

use crate::angles::inputs::compute_inputs;
use crate::angles::{AnglesOptions, GhMethod};
use crate::batch::{self, BatchConfig, Input, Outcome};
use crate::presets::Preset;
use crate::sniff::ReadOptions;
use crate::text::motive::MotiveUp;
use crate::{Error, Recording, Result};
use freexo_core::human::Side;
use freexo_core::model::KinematicModel;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Command-line arguments of `freexo angles`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Marker Parquet files (or C3D / CSV / TRC files), or directories searched recursively.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Marker preset (built-in `isb`, `plug_in_gait_upper`, or a TOML file). Default: `isb`,
    /// or `plug_in_gait_upper` for a recording with CLAV/STRN and no IJ.
    #[arg(long, value_name = "PRESET|FILE")]
    pub markers: Option<String>,
    /// Which arm.
    #[arg(long, default_value = "right")]
    pub side: String,
    /// Explicit Oc in the thorax frame (mirrored for a left arm), metres: `x,y,z`.
    #[arg(long, value_name = "X,Y,Z")]
    pub oc: Option<String>,
    /// Kinematic model file (TOML) instead of the default FREE model.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// GH centre: `auto` = the virtual GH marker, else the scapula pivot fit (AA, TS, AI),
    /// else the acromion-offset regression (AC), else the thorax pivot fit.
    #[arg(long, value_enum, default_value = "auto")]
    pub gh: GhMethod,
    /// Fill interior marker gaps of at most MAX_FRAMES frames (cubic interpolation through two
    /// valid frames each side; the frames are flagged `gap_filled`). Default: no filling.
    #[arg(long, value_name = "MAX_FRAMES")]
    pub fill_gaps: Option<usize>,
    /// Up axis of OptiTrack Motive CSV inputs read directly (see `freexo convert
    /// --motive-up`): `y` (Motive's default) or `z`.
    #[arg(long, value_enum, value_name = "AXIS", default_value = "y")]
    pub motive_up: MotiveUp,
    /// Motions named by the user (`--motion-map`), recorded per trial in the metadata.
    #[command(flatten)]
    pub motions: crate::motion_map::MotionMapArg,
    /// Worker threads (default: all cores).
    #[arg(short = 'j', long)]
    pub jobs: Option<usize>,
    /// No progress output.
    #[arg(short, long)]
    pub quiet: bool,
    /// `--max-failed N|P%`: how many files may fail before the exit code says so.
    #[command(flatten)]
    pub failures: batch::MaxFailedArg,
}

/// Parses `x,y,z` (metres).
pub fn parse_oc(s: &str) -> Result<[f64; 3]> {
    let bad = |reason: &str| Error::Malformed {
        path: PathBuf::from("--oc"),
        field: "--oc".into(),
        value: s.into(),
        reason: reason.into(),
    };
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad("expected three numbers x,y,z in metres"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(bad("expected three finite numbers x,y,z in metres")),
    }
}

pub use crate::angles::inputs::{accept, read_input, roles_for};

/// The GH method a preset prefers ([`Preset::gh`]) and the reason to record; an unknown
/// method name is an error naming the preset and the value.
pub fn preset_gh(p: &Preset) -> Result<Option<(GhMethod, String)>> {
    use clap::ValueEnum;
    let Some(name) = &p.gh else {
        return Ok(None);
    };
    let m = GhMethod::from_str(name, true).map_err(|_| Error::Malformed {
        path: p.name.clone().into(),
        field: "gh".into(),
        value: name.clone(),
        reason: "expected a --gh method: marker, pivot-scapula, pivot-thorax, acromion".into(),
    })?;
    let why = p
        .gh_reason
        .clone()
        .unwrap_or_else(|| "the preset's choice".into());
    Ok(Some((m, format!("preset {}: {why}", p.name))))
}

/// Runs `freexo angles`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let side: Side = args
        .side
        .parse()
        .map_err(|e| anyhow::anyhow!("--side: {e}"))?;
    let oc = args.oc.as_deref().map(parse_oc).transpose()?;
    let preset = args.markers.as_deref().map(Preset::from_spec).transpose()?;
    let model = match &args.model {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            KinematicModel::from_toml_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
        }
        None => KinematicModel::free_default(),
    };
    let inputs = batch::discover(&args.inputs, accept)?;
    let mut cfg = BatchConfig::new("angles", args.out.clone());
    if let Some(j) = args.jobs {
        cfg = cfg.jobs(j);
    }
    if args.quiet {
        cfg = cfg.progress(batch::Progress::Quiet);
    }
    let motion_map = args.motions.map()?;
    let base = AnglesOptions {
        side,
        oc_m: oc,
        model,
        gh_method: args.gh,
        fill_gaps_max_frames: args.fill_gaps,
        motion_map,
        gh_preferred: preset.as_ref().map(preset_gh).transpose()?.flatten(),
        ..AnglesOptions::default()
    };
    let read = ReadOptions::new().motive_up(args.motive_up);
    let report = run_inputs(&cfg, &inputs, &read, preset.as_ref(), &base);
    eprint!("{}", report.summary_table());
    report.write_json(&cfg)?;
    Ok(ExitCode::from(args.failures.finish(&report)))
}

/// The stage on discovered inputs: read all (in parallel), compute per session, write per
/// file through the batch engine. Inputs sharing a preset/role map are computed together;
/// a recording that needs another preset forms its own batch of sessions. `base` holds the
/// settings (its `roles` are replaced per recording by [`roles_for`]); `read` applies to
/// mocap files read directly.
pub fn run_inputs(
    cfg: &BatchConfig,
    inputs: &[Input],
    read: &ReadOptions,
    preset: Option<&Preset>,
    base: &AnglesOptions,
) -> batch::BatchReport {
    let recs: Vec<(PathBuf, Result<Recording>)> = inputs
        .par_iter()
        .map(|i| (i.path.clone(), read_input(&i.path, read)))
        .collect();
    let results = compute_inputs(recs, preset, base);
    let groups = crate::angles::session_groups(results.iter().filter_map(|r| r.as_ref().ok()));
    let names = batch::output_names(inputs, crate::angles::inputs::output_stem);
    let results: Vec<std::sync::Mutex<Option<Result<crate::angles::AnglesTable>>>> = results
        .into_iter()
        .map(|r| std::sync::Mutex::new(Some(r)))
        .collect();
    let mut report = batch::run(cfg, inputs, |input| {
        let i = inputs
            .iter()
            .position(|x| x.path == input.path)
            .unwrap_or_default();
        let res = results[i]
            .lock()
            .map(|mut g| g.take())
            .unwrap_or(None)
            .unwrap_or_else(|| {
                Err(Error::NoUsableFrames {
                    path: input.path.clone(),
                    frames: 0,
                    reason: "not processed".into(),
                })
            })?;
        let stem = &names[i];
        let rel_dir = input
            .rel
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let out = cfg
            .out_dir
            .join(rel_dir)
            .join(format!("{stem}.angles.parquet"));
        res.write_parquet(&out)?;
        Ok(Outcome::Done {
            outputs: vec![out],
            frames: res.frame.len(),
            warnings: res.meta.warnings.clone(),
        })
    });
    report.groups = groups;
    report
}
