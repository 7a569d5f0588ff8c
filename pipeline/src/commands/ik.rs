//! `freexo ik --model model.json <angles.parquet>... -o OUT [--solver ctppg|jik|both]`.

use super::evaluate::ModelArg;
use crate::experiment::frames::IkFrames;
use crate::experiment::ik_run::{
    SolverChoice, fmu_inputs_csv, kinematic_model, run_trial, summarise,
};
use crate::experiment::io::{write_bytes, write_parquet};
use crate::experiment::report::file_safe;
use crate::experiment::tables::ik_table;
use crate::experiment::training::read_trials;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `freexo ik`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model file.
    #[command(flatten)]
    pub girdle: ModelArg,
    /// Angles Parquet files (with θb or wrist targets).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory: `<trial>.ik.parquet` per trial, `ik.json` and the table as Markdown,
    /// `ik.md`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Solvers to run.
    #[arg(long, value_enum, default_value = "both")]
    pub solver: SolverChoice,
    /// Kinematic model TOML (default: the FREE model built in).
    #[arg(long)]
    pub kinematic_model: Option<PathBuf>,
    /// Also write `<trial>.fmu_inputs.csv`: the wrist targets as the FMU's input table (fmpy
    /// `simulate_fmu(input=…)`), to replay the CTPPG path through the FMU.
    #[arg(long)]
    pub fmu_inputs: bool,
}

/// Runs `freexo ik`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = args.girdle.read()?;
    let kin = kinematic_model(args.kinematic_model.as_deref())?;
    let trials = read_trials(&args.inputs)?;
    let mut all: Vec<IkFrames> = Vec::new();
    let mut files = Vec::new();
    for t in &trials {
        let runs = run_trial(&model, &kin, t, args.solver)?;
        let name = format!("{}.ik.parquet", file_safe(&t.trial));
        write_parquet(&args.output.join(&name), &IkFrames::to_batch(&runs))?;
        files.push(name);
        if args.fmu_inputs {
            write_bytes(
                &args
                    .output
                    .join(format!("{}.fmu_inputs.csv", file_safe(&t.trial))),
                fmu_inputs_csv(&kin, t).as_bytes(),
            )?;
        }
        all.extend(runs);
    }
    let summary = summarise(&all, &args.girdle.name(), files);
    write_bytes(
        &args.output.join("ik.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let table = ik_table(&summary);
    write_bytes(&args.output.join("ik.md"), table.to_markdown().as_bytes())?;
    println!("{}", table.to_text());
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}
