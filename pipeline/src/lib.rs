//! # freexo-pipeline
//!
//! The `freexo` command: its subcommands ([`cli`], [`commands`]: clap arguments, progress,
//! exit codes), and the runs that chain every stage — the demo ([`experiment::demo`]) and the
//! two-subject ADL study ([`experiment::adl`]).
//!
//! What belongs here: what only the command line needs, and the end-to-end runs that use the
//! stages and the figures together. What does not: a reader, a writer or a schema
//! (`freexo-io`), a computing stage (`freexo-study`), a figure (`freexo-figures`). A new stage
//! goes into `freexo-study` and gets a thin subcommand here.
//!
//! The crate also keeps the paths of the single crate it was before issue 33 (`docs/design.md`,
//! "Crates"): `freexo_pipeline::c3d`, `::angles`, `::experiment::training`, … are the same
//! items as `freexo_io::c3d`, `freexo_study::angles`, `freexo_study::experiment::training`,
//! re-exported, not copies.
//!
//! User guides, one per stage, in the repository: `docs/convert.md` (`freexo convert`),
//! `docs/angles.md` (`freexo angles`, `freexo synth`) and `docs/experiment.md` (`train`,
//! `evaluate`, `ik`, `report`, `mcap`, `demo`).

pub mod cli;
pub mod commands;
pub mod experiment;

pub use freexo_io::{
    Error, Recording, Result, atomic, batch, c3d, convert, error, parquet_io, presets, recording,
    schema, sniff, text,
};
pub use freexo_study::{angles, engine, motion_map, synth, warnings};
