//! # freexo-io
//!
//! Mocap recordings in and out, and the batch engine that runs any stage over many files.
//!
//! What belongs here: the readers of five formats (C3D, Vicon Nexus CSV, TRC, Motive CSV,
//! Qualisys TSV) into one in-memory [`Recording`], format sniffing, the C3D writer, the Arrow
//! schemas of every table the pipeline writes ([`schema`], all of them, once), the Parquet
//! layout and its metadata ([`parquet_io`]), atomic file writing ([`atomic`]), marker presets
//! ([`presets`]), the conversion of one source to its tables ([`convert`]) and the batch
//! engine (discovery, parallel runs, skip-when-current, reports: [`batch`]). The one error
//! type of the pipeline's crates ([`Error`]) lives here, so that a reader's error passes
//! through every stage unchanged.
//!
//! What does not: anything that computes on the markers (joint angles, the model, IK — that is
//! `freexo-study`), figures (`freexo-figures`), and command-line parsing beyond the clap derives
//! of option types (`freexo-pipeline`). This crate depends on `freexo-core` only for a median
//! and to wrap its errors.
//!
//! Units: every [`Recording`] holds metres and seconds whatever the source used; the source's
//! unit is kept in [`Recording::original_units`].
//!
//! Features: `cli` adds the clap derives and indicatif's progress bar, for the `freexo` binary.
//! User guide: `docs/convert.md` (`freexo convert`).

pub mod atomic;
pub mod batch;
pub mod c3d;
pub mod convert;
pub mod error;
pub mod parquet_io;
pub mod presets;
pub mod recording;
pub mod schema;
pub mod sniff;
pub mod text;

pub use error::{Error, Result};
pub use recording::Recording;
