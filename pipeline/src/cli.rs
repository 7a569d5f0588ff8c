//! Command-line interface: clap arguments → validated configs → library stages.
//!
//! Each subcommand lives in its own module under `commands/` and returns a process exit code:
//! 0 when everything succeeded, 1 when the command itself failed, 2 on usage errors; the batch
//! commands (`convert`, `angles`) give 3 when more files failed than `--max-failed` allows
//! (the batch goes on; [`crate::batch::MaxFailed`], docs/convert.md#exit-status).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// freexo — mocap to Parquet, girdle-rhythm training and CTPPG-IK for the FREE exoskeleton.
#[derive(Debug, Parser)]
#[command(name = "freexo", version, about)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the version and the conventions in force.
    Info,
    // --- convert (issue 4) ---
    /// Convert mocap files (C3D, Nexus CSV, TRC, Motive CSV, QTM TSV) to Parquet.
    Convert(crate::commands::convert::Args),
    // --- angles / synth (issue 5) ---
    /// Humerus/girdle angles, baseline joint angles θb and wrist targets from marker files.
    Angles(crate::commands::angles::Args),
    /// Generate the synthetic ADL sessions (C3D, Nexus CSV, ground-truth Parquet).
    Synth(crate::commands::synth::Args),
    // --- train / evaluate / ik / report / mcap / demo (issue 6) ---
    /// Train the MLS-SVR girdle predictor and the polynomial baseline on angles files.
    Train(crate::commands::train::Args),
    /// Score both predictors per trial and per motion; write per-frame predictions.
    Evaluate(crate::commands::evaluate::Args),
    /// Solve CTPPG-IK and J-IK along each trial's baseline wrist trajectory (Table 2).
    Ik(crate::commands::ik::Args),
    /// Write one trial's markers, angles, predictions and IK as an MCAP file (Foxglove).
    Mcap(crate::commands::mcap::Args),
    /// The paper's experiment end to end: train → evaluate → report → mcap, with tables.
    Demo(crate::commands::demo::Args),
    /// Render the paper's figures (PNG + SVG) and index.html from evaluate/ik outputs.
    Report(crate::commands::report::Args),
    // --- closed loop (issue 15) ---
    /// Tracking errors of closed-loop runs (scripts/closed_loop.py simulate) and their figure.
    Tracking(crate::commands::tracking::Args),
}

/// Entry point used by `main.rs`.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::from(1)
        }
    }
}

/// The error and its causes joined by `: `, leaving out a cause whose text the message
/// already holds (our errors name their source in their own text).
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Info => {
            println!(
                "freexo {} — lengths m, angles rad, time s; task vectors [ω; v]; base = ISB thorax frame",
                env!("CARGO_PKG_VERSION")
            );
            Ok(ExitCode::SUCCESS)
        }
        // --- convert (issue 4) ---
        Command::Convert(args) => crate::commands::convert::run(args),
        // --- angles / synth (issue 5) ---
        Command::Angles(args) => crate::commands::angles::run(args),
        Command::Synth(args) => crate::commands::synth::run(args),
        // --- train / evaluate / ik / report / mcap / demo (issue 6) ---
        Command::Train(a) => crate::commands::train::run(a),
        Command::Evaluate(a) => crate::commands::evaluate::run(a),
        Command::Ik(a) => crate::commands::ik::run(a),
        Command::Mcap(a) => crate::commands::mcap::run(a),
        Command::Report(a) => crate::commands::report::run(a),
        Command::Demo(a) => crate::commands::demo::run(a),
        Command::Tracking(a) => crate::commands::tracking::run(a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_chain_names_each_cause_once() {
        let io = || std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let ours = anyhow::Error::from(crate::Error::Io {
            path: "a.parquet".into(),
            source: io(),
        });
        assert_eq!(error_chain(&ours), "a.parquet: no such file");
        let wrapped = anyhow::Error::from(io()).context("reading the model");
        assert_eq!(error_chain(&wrapped), "reading the model: no such file");
    }
}
