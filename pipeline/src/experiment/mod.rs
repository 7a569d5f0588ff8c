//! The paper's experiment: the stages (`freexo_study::experiment`, re-exported here), the
//! figures (`freexo_figures`'s [`report`] and [`tracking`]) and the two runs that chain them,
//! [`demo`] and [`adl`], which live in this crate.

pub use freexo_figures::{report, tracking};
pub use freexo_study::experiment::*;

pub mod adl;
pub mod demo;
