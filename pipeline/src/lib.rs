//! # freexo-pipeline
//!
//! The library behind the `freexo` command: mocap readers (C3D, Vicon Nexus CSV, TRC, Motive
//! CSV, Qualisys TSV) into one in-memory [`Recording`], the Parquet layout every later stage
//! reads, and the batch stages (convert, angles, synth, train, evaluate, ik, report, mcap).
//!
//! User guides, one per stage, in the repository: `docs/convert.md` (`freexo convert`),
//! `docs/angles.md` (`freexo angles`, `freexo synth`) and `docs/experiment.md` (`train`,
//! `evaluate`, `ik`, `report`, `mcap`, `demo`).
//!
//! Units: every [`Recording`] holds metres and seconds whatever the source used; the source's
//! unit is kept in [`Recording::original_units`].
//!
//! Features: `cli` (default) adds the `freexo` command ([`cli`], [`commands`]: clap, progress
//! bars) and the figures (`experiment::report`, `experiment::demo`: plotters). Without it the
//! crate is the library alone, as the Python binding (`python/`) uses it.

pub mod c3d;
#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "cli")]
pub mod commands;
pub mod error;
pub mod recording;
pub mod text;

pub use error::{Error, Result};
pub use recording::Recording;

// --- readers / writers / parquet / convert (issue 4) ---
pub mod batch;
pub mod convert;
pub mod engine;
pub mod parquet_io;
pub mod presets;
pub mod schema;
pub mod sniff;

// --- angles / synth (issue 5) ---
pub mod angles;
pub mod synth;

// --- train / evaluate / ik / report / mcap / demo (issue 6) ---
pub mod experiment;

// --- real ADL experiment: motion map (issue 20) ---
pub mod motion_map;

// --- every fallback and degraded method, with its message (issue 32) ---
pub mod warnings;
