//! # freexo-core
//!
//! Pure algorithms of the FREE upper-limb exoskeleton control method (see the paper in
//! `../shared/reference/` and the project's `CONVENTIONS.md`): the kinematic model, forward
//! kinematics and the geometric Jacobian, damped least squares, J-IK and CTPPG-IK, the MLS-SVR
//! shoulder-girdle predictor and its polynomial baseline, filters, metrics and the human
//! kinematics that turn landmarks into angles, and the plant (the exoskeleton with the wearer's
//! arm as position-servoed rigid bodies, [`plant`]) that closes the loop in simulation.
//!
//! User guide: `docs/library.md` in the repository (walk-through, measured accuracy); the
//! reasons behind the numerics are in `docs/design.md`.
//!
//! Conventions used everywhere in this crate: lengths in metres, angles in radians, time in
//! seconds; task vectors are ordered `[ω; v]` (angular rows first); the base frame of the
//! exoskeleton is the ISB thorax frame (X forward, Y up, Z right).
//!
//! This crate does no file or network I/O and contains no unsafe code.
#![forbid(unsafe_code)]

pub mod error;
pub use error::{Error, Result};

// --- model / kinematics / IK (issue 2) ---
pub mod controller;
pub mod dls;
pub mod ik;
pub mod kinematics;
pub mod model;
pub use ik::{CtppgParams, CtppgSolver, IkSolution, Termination};
pub use kinematics::{Data, compute_jacobian, forward_kinematics};
pub use model::{Joints, KinematicModel, ModelSpec};

// --- MLS-SVR / polynomial / filters / metrics (issue 3) ---
pub mod filter;
pub mod metrics;
pub mod mlssvr;
pub mod poly;
pub use filter::{Butterworth, StreamingFilter, StreamingFilterState, filtfilt};
pub use metrics::{OutputScore, score, score_outputs};
#[cfg(feature = "training")]
pub use mlssvr::GridSearch;
pub use mlssvr::{FoldScheme, GirdlePredictor, Grid, MlsSvr, MlsSvrModel, MlsSvrParams};
pub use poly::PolyBaseline;

// --- human kinematics (issue 5) ---
pub mod human;

// --- the plant: exoskeleton + arm dynamics (issue 15) ---
pub mod plant;
pub use plant::{Plant, PlantConfig, PlantOutput, PlantState};
