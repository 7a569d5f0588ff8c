//! One module per `freexo` subcommand; each exposes `Args` (clap) and `run(args) -> ExitCode`.

// --- convert (issue 4) ---
pub mod convert;

// --- angles / synth (issue 5) ---
pub mod angles;
pub mod synth;

// --- train / evaluate / ik / report / mcap / demo (issue 6) ---
pub mod demo;
pub mod evaluate;
pub mod ik;
pub mod mcap;
pub mod report;
pub mod tracking;
pub mod train;
