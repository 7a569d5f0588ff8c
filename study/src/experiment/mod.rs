//! Library logic of the paper's experiment stages (issue 6): training the girdle model,
//! evaluation, offline IK runs, their tables, and MCAP writing. The figures are
//! `freexo-figures`'s, the demo and the ADL runs `freexo-pipeline`'s; the `freexo` subcommands
//! are thin wrappers over these modules.

pub mod angles;
pub mod evaluation;
pub mod frames;
pub mod ik_run;
pub mod io;
pub mod mcap_writer;
pub mod model_file;
pub mod synthetic;
pub mod tables;
pub mod training;
