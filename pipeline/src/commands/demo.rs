//! `freexo demo`: the paper's experiment end to end (see `experiment::demo`).

use crate::experiment::adl::{AdlConfig, OffsetRemedy, is_mocap_dir, run_adl};
use crate::experiment::demo::{DemoConfig, Split, paper_train_motions, quick_grid, run_demo};
use crate::experiment::synthetic::write_synthetic;
use crate::experiment::training::TrainConfig;

/// Where `freexo demo` looks for data by default.
pub const DEFAULT_DATA: &str = "datasets/synthetic";
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `freexo demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory searched (recursively) for `*.angles.parquet` files (and `*.markers.parquet`
    /// for the MCAP). When it is the default and holds none, the synthetic sessions are
    /// generated into `<output>/synthetic/`.
    #[arg(long, default_value = DEFAULT_DATA)]
    pub data: PathBuf,
    /// Seed of the synthetic sessions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Repetitions per motion in the synthetic sessions (paper: 10).
    #[arg(long, default_value_t = 10)]
    pub repetitions: u32,
    /// Output directory (model, evaluate/, report/, MCAP).
    #[arg(short, long, default_value = "target/demo")]
    pub output: PathBuf,
    /// Train/test split: sessions (s1_* trains, s2_* tests) or first-vs-rest (real data).
    #[arg(long, value_enum, default_value = "sessions")]
    pub split: Split,
    /// A reduced grid and sample cap (for tests and quick looks).
    #[arg(long)]
    pub quick: bool,
    /// Cap on training samples (support vectors).
    #[arg(long, default_value_t = 2000)]
    pub max_samples: usize,
    /// Kinematic model TOML for the IK (default: the built-in FREE model).
    #[arg(long)]
    pub kinematic_model: Option<PathBuf>,
    /// Real recordings (`--data` holds mocap files, one folder per session): the marker preset
    /// (built-in name or TOML file).
    #[arg(long, value_name = "PRESET|FILE", default_value = crate::presets::S2M_SHOULDER)]
    pub markers: String,
    /// Motions named by the user (`--motion-map`), e.g.
    /// `boire=reach_to_mouth,tete=touch_head`.
    #[command(flatten)]
    pub motion_map: crate::motion_map::MotionMapArg,
    /// Real recordings: how the sessions' girdle angles are made comparable in the
    /// cross-session and leave-one-subject-out tables. Default: every remedy side by side
    /// (no remedy holds on both subjects of datasets/adl; docs/experiment.md); the pooled
    /// per-remedy table is always shown.
    #[arg(long, value_enum)]
    pub offsets: Option<OffsetRemedy>,
    /// Real recordings: the within-session test motion.
    #[arg(long, default_value = "touch_head")]
    pub test_motion: String,
    /// Real recordings: skip the CTPPG-IK / J-IK comparison.
    #[arg(long)]
    pub no_ik: bool,
    /// Real recordings: the quantile of φpo below which a frame counts as rest (the `rest`
    /// remedy's posture), in (0, 1).
    #[arg(long, default_value_t = crate::experiment::adl::REST_QUANTILE)]
    pub rest_quantile: f64,
    /// Real recordings: how GH is obtained (default: the preset's choice; s2m_shoulder: the
    /// scapula pivot fit).
    #[arg(long, value_enum)]
    pub gh: Option<crate::angles::GhMethod>,
    /// Real recordings: a GH method also run side by side (the angles again, the pooled
    /// cross-session table per remedy); no GH method holds on both subjects of datasets/adl
    /// (docs/experiment.md). Repeatable.
    #[arg(long, value_enum, default_values_t = [crate::angles::GhMethod::Acromion])]
    pub gh_alternative: Vec<crate::angles::GhMethod>,
    /// Real recordings: no GH alternative.
    #[arg(long, conflicts_with = "gh_alternative")]
    pub no_gh_alternative: bool,
    /// No zero-phase low-pass of the predictions before scoring (default: 15 Hz, as in the
    /// paper).
    #[arg(long)]
    pub no_filter: bool,
}

fn find(dir: &Path, suffix: &str, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            find(&p, suffix, out);
        } else if p.to_string_lossy().ends_with(suffix) {
            out.push(p);
        }
    }
}

fn train_config(args: &Args) -> TrainConfig {
    let mut train = TrainConfig {
        max_samples: Some(args.max_samples),
        ..TrainConfig::default()
    };
    if args.quick {
        train.grid = quick_grid();
        train.max_samples = Some(args.max_samples.min(600));
    }
    if args.no_filter {
        train.filter_hz = None;
    }
    train
}

/// The real-data path: mocap files → angles → within-session, cross-session, offsets, IK.
fn run_real(args: &Args, start: Instant) -> anyhow::Result<ExitCode> {
    let cfg = AdlConfig {
        data: args.data.clone(),
        out_dir: args.output.clone(),
        preset: crate::presets::Preset::from_spec(&args.markers)?,
        motion_map: args.motion_map.map()?,
        remedy: args.offsets,
        test_motion: crate::motion_map::canonical_motion(&args.test_motion),
        train: train_config(args),
        kinematic_model: args.kinematic_model.clone(),
        ik: !args.no_ik,
        rest_quantile: args.rest_quantile,
        gh_method: args.gh,
        gh_alternatives: if args.no_gh_alternative {
            vec![]
        } else {
            args.gh_alternative
                .iter()
                .copied()
                .filter(|m| Some(*m) != args.gh)
                .collect()
        },
    };
    println!(
        "real recordings under {}: preset {}, motion map {}, offsets {}",
        args.data.display(),
        cfg.preset.name,
        cfg.motion_map.as_ref().map_or_else(
            || "none (motions from file names)".into(),
            |m| m.to_inline()
        ),
        cfg.remedy.map_or("all, side by side", |r| r.name())
    );
    let bar = indicatif::ProgressBar::new(0);
    let progress = |d: usize, t: usize| {
        bar.set_length(t as u64);
        bar.set_position(d as u64);
    };
    let out = run_adl(&cfg, &progress)?;
    bar.finish_and_clear();
    for s in &out.sessions {
        let m: Vec<String> = s
            .trials
            .iter()
            .map(|t| format!("{} = {}", t.trial, t.motion))
            .collect();
        println!("session {}: {}", s.label(), m.join(", "));
    }
    for t in &out.tables {
        println!("{}", t.to_text());
    }
    for n in &out.notes {
        println!("note: {n}");
    }
    let json = cfg.out_dir.join("adl.json");
    crate::experiment::io::write_bytes(&json, out.to_json(&cfg).as_bytes())?;
    println!("note: every score row: {}", json.display());
    print_took(start, &out.stage_s);
    Ok(ExitCode::SUCCESS)
}

/// Runs `freexo demo`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let mut angles = Vec::new();
    find(&args.data, ".angles.parquet", &mut angles);
    let mut markers = Vec::new();
    find(&args.data, ".markers.parquet", &mut markers);
    if angles.is_empty() && args.data != Path::new(DEFAULT_DATA) && is_mocap_dir(&args.data) {
        return run_real(&args, start);
    }
    if angles.is_empty() {
        if args.data != Path::new(DEFAULT_DATA) {
            anyhow::bail!(
                "{}: no *.angles.parquet files (run `freexo angles` on the recordings first, or \
                 point --data at a directory holding them)",
                args.data.display()
            );
        }
        // The bundled synthetic sample is missing: regenerate it deterministically.
        let dir = args.output.join("synthetic");
        println!(
            "no angles files under {}: generating the synthetic sessions (seed {}) into {}",
            args.data.display(),
            args.seed,
            dir.display()
        );
        angles = write_synthetic(&dir, args.seed, args.repetitions)?;
        find(&dir, ".markers.parquet", &mut markers);
    }
    let train = train_config(&args);
    let cfg = DemoConfig {
        angles,
        out_dir: args.output.clone(),
        split: args.split,
        train_motions: paper_train_motions(),
        comparison_motion: "touch_head".into(),
        train,
        markers,
        kinematic_model: args.kinematic_model.clone(),
        motion_map: args.motion_map.map()?,
    };
    let bar = indicatif::ProgressBar::new(0);
    let progress = |d: usize, t: usize| {
        bar.set_length(t as u64);
        bar.set_position(d as u64);
    };
    let out = run_demo(&cfg, &progress)?;
    bar.finish_and_clear();
    for n in &out.notes {
        eprintln!("note: {n}");
    }
    for t in &out.tables {
        println!("{}", t.to_text());
    }
    println!("model:   {}", out.model.display());
    println!("figures: {} (PNG + SVG beside it)", out.index.display());
    if let Some(m) = &out.mcap {
        println!("mcap:    {} (open in Foxglove)", m.display());
    }
    print_took(start, &out.stage_s);
    Ok(ExitCode::SUCCESS)
}

/// Prints the demo's wall time and the time of each stage (s).
fn print_took(start: std::time::Instant, stage_s: &[(String, f64)]) {
    let stages: Vec<String> = stage_s
        .iter()
        .map(|(n, s)| format!("{n} {s:.1} s"))
        .collect();
    println!(
        "demo took {:.1} s ({})",
        start.elapsed().as_secs_f64(),
        stages.join(", ")
    );
}
