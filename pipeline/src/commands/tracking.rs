//! `freexo tracking RUN.csv... -o DIR`: tracking errors of closed-loop runs and their figure.

use crate::experiment::ik_run::kinematic_model;
use crate::experiment::io::write_bytes;
use crate::experiment::report::render;
use crate::experiment::tracking::{TrackingRun, TrackingSummary, figure, table};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `freexo tracking`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Closed-loop runs: CSV files written by `scripts/closed_loop.py simulate -o RUN.csv`
    /// (time, target_px..target_qz, measured_theta_1..7, phi_ed, phi_pr); each is one line of
    /// the figure, labelled by its file stem.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Output directory: `tracking.json` (max, p99, RMS per run), the same as a Markdown table
    /// `tracking.md`, `<run>.tracking.csv` (the errors per row) and the figure (PNG + SVG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// File stem of the figure.
    #[arg(long, default_value = "closed_loop_tracking")]
    pub figure: String,
    /// Kinematic model TOML (default: the FREE model built in, the FMUs' default).
    #[arg(long)]
    pub kinematic_model: Option<PathBuf>,
}

/// Runs `freexo tracking`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = kinematic_model(args.kinematic_model.as_deref())?;
    let runs = args
        .runs
        .iter()
        .map(|p| TrackingRun::read(p, &model))
        .collect::<crate::Result<Vec<_>>>()?;
    std::fs::create_dir_all(&args.output)
        .map_err(|e| anyhow::anyhow!("creating {}: {e}", args.output.display()))?;
    let summaries: Vec<TrackingSummary> = runs.iter().map(TrackingRun::summary).collect();
    let table = table(&summaries);
    print!("{}", table.to_text());
    for r in &runs {
        let csv = args.output.join(format!("{}.tracking.csv", r.name));
        write_bytes(&csv, r.rows_csv().as_bytes())?;
    }
    let json = args.output.join("tracking.json");
    write_bytes(&json, serde_json::to_string_pretty(&summaries)?.as_bytes())?;
    let md = args.output.join("tracking.md");
    write_bytes(&md, table.to_markdown().as_bytes())?;
    println!("summary: {} and {}", json.display(), md.display());
    render(&figure(&runs, &args.figure), &args.output)?;
    println!(
        "figure: {}",
        args.output
            .join(format!("{}.png|svg", args.figure))
            .display()
    );
    Ok(ExitCode::SUCCESS)
}
