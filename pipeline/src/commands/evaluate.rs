//! `freexo evaluate --model model.json <angles.parquet>... [-o OUT] [--json FILE]`.

use crate::experiment::evaluation::{predict_trial, summarise};
use crate::experiment::io::{write_bytes, write_parquet};
use crate::experiment::model_file::GirdleModel;
use crate::experiment::report::file_safe;
use crate::experiment::tables::{evaluate_tables, markdown};
use std::path::PathBuf;
use std::process::ExitCode;

/// `--model FILE`, the girdle model of `freexo evaluate` and `freexo ik`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArg {
    /// Model file written by `freexo train`.
    #[arg(long)]
    pub model: PathBuf,
}

impl ModelArg {
    /// Reads the model file (errors name it).
    pub fn read(&self) -> crate::Result<GirdleModel> {
        GirdleModel::read(&self.model)
    }

    /// The model path as recorded in the summaries.
    pub fn name(&self) -> String {
        self.model.display().to_string()
    }
}

/// Arguments of `freexo evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model file.
    #[command(flatten)]
    pub girdle: ModelArg,
    /// Angles Parquet files to evaluate on, or folders of them (searched recursively;
    /// `--subject` / `--session` select by the files' metadata).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory: `<trial>.predictions.parquet` per trial, `evaluate.json` and the tables
    /// as Markdown, `evaluate.md`.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write the summary JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Motions named by the user (`--motion-map`), grouping the per-motion scores.
    #[command(flatten)]
    pub motion_map: crate::motion_map::MotionMapArg,
    /// Which trials of the inputs (files or folders of angles files) to read, by the
    /// recordings' own subject and session.
    #[command(flatten)]
    pub study: crate::motion_map::StudyArg,
    /// Do not low-pass the predictions (default: the model's cutoff).
    #[arg(long)]
    pub no_filter: bool,
}

/// Runs `freexo evaluate`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = args.girdle.read()?;
    let map = args.motion_map.map()?;
    let inputs = args.study.select(&args.inputs)?;
    let trials = crate::experiment::training::read_trials_mapped(&inputs, map.as_ref())?;
    let filter_hz = if args.no_filter {
        None
    } else {
        model.doc.filter_hz
    };
    let frames = trials
        .iter()
        .map(|t| predict_trial(&model, t, filter_hz))
        .collect::<Result<Vec<_>, _>>()?;
    let mut files = Vec::new();
    if let Some(dir) = &args.output {
        for p in &frames {
            let name = format!("{}.predictions.parquet", file_safe(&p.trial));
            write_parquet(&dir.join(&name), &p.to_batch())?;
            files.push(name);
        }
    }
    let summary = summarise(&frames, &args.girdle.name(), filter_hz, files);
    let json = serde_json::to_string_pretty(&summary)?;
    if let Some(dir) = &args.output {
        write_bytes(&dir.join("evaluate.json"), json.as_bytes())?;
        let md = markdown(&evaluate_tables(&summary));
        write_bytes(&dir.join("evaluate.md"), md.as_bytes())?;
    }
    if let Some(path) = &args.json {
        write_bytes(path, json.as_bytes())?;
    }
    for t in evaluate_tables(&summary) {
        println!("{}", t.to_text());
    }
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}
