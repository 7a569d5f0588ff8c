//! # freexo-study
//!
//! The computing stages of the pipeline, on the tables `freexo-io` reads and writes: what the
//! `freexo` commands and the Python binding run on a study's recordings.
//!
//! What belongs here: the baseline joint angles ([`angles`]: thorax frame, GH, elbow, wrist,
//! `Oc`, the humerus and girdle angles, their plausibility gates), the synthetic generator
//! ([`synth`]), the paper's experiment stages as a library ([`experiment`]: training the
//! girdle model, evaluation, offline IK runs, their Parquet and MCAP outputs), the motion map
//! of trial names ([`motion_map`]), the inventory of every fallback and degraded method
//! ([`warnings`]) and the Spark / Ray map step over Arrow batches ([`engine`]).
//!
//! What does not: file formats and the batch engine (`freexo-io`, which this crate uses),
//! figures (`freexo-figures`), the commands, the demo and the two-subject ADL runs
//! (`freexo-pipeline`), and the algorithms themselves (MLS-SVR, CTPPG-IK, the filters, the
//! kinematic model: `freexo-core`, pure and without I/O).
//!
//! Units: lengths in metres, angles in radians, time in seconds, frames as in
//! `docs/conventions.md`. User guides: `docs/angles.md`, `docs/experiment.md`, `docs/cluster.md`.
//!
//! Features: `cli` adds the clap derives of option types, for the `freexo` binary.

pub mod angles;
pub mod engine;
pub mod experiment;
pub mod motion_map;
pub mod synth;
pub mod warnings;

pub use freexo_io::{Error, Result};
