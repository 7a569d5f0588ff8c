//! # freexo-figures
//!
//! The figures of the paper's experiment, drawn from the tables `freexo-study` writes.
//!
//! What belongs here: [`report`] (`freexo report`: the paper's figures as PNG and SVG, with an
//! `index.html`) and [`tracking`] (`freexo tracking`: where the hand went against its target
//! during an IK run). This is the one crate that depends on plotters, so that the Python binding
//! and the engines never compile it.
//!
//! What does not: computing anything that a figure shows (the scores, predictions and IK runs
//! are `freexo-study`'s; this crate reads their outputs), and command-line parsing
//! (`freexo-pipeline`). User guide: `docs/experiment.md`.

pub mod report;
pub mod tracking;

pub use freexo_io::{Error, Result};
