//! Library logic of the paper's experiment stages (issue 6): training, evaluation, IK runs,
//! report rendering and MCAP writing. The `freexo` subcommands in `commands/` are thin wrappers.

#[cfg(feature = "cli")]
pub mod adl;
pub mod angles;
#[cfg(feature = "cli")]
pub mod demo;
pub mod evaluation;
pub mod frames;
pub mod ik_run;
pub mod io;
pub mod mcap_writer;
pub mod model_file;
#[cfg(feature = "cli")]
pub mod report;
pub mod synthetic;
pub mod tables;
#[cfg(feature = "cli")]
pub mod tracking;
pub mod training;
