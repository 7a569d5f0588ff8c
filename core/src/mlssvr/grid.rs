//! Hyper-parameter grid search with cross-validation (toolbox `GridMLSSVR` semantics, plus
//! time-respecting folds as the default; CONVENTIONS "Tables, frames and scores").
//!
//! Cost per (fold, p): the training kernel is numerically low-rank on the toolbox grid (rank
//! 14–571 at 3200 rows), so it gets one O(n·r²) pivoted Cholesky, the preconditioner of an
//! iterative refinement against the exact kernel that solves the two shifted systems of every
//! (γ, λ) in one batch, one faer matrix product per sweep (`solver::LowRankKernel`). A kernel
//! of rank above a quarter of its rows is reduced once instead, `K = Q·T·Qᵀ` with T tridiagonal
//! (the first stage of an eigendecomposition; it turns every system `σ₁K + σ₀I` into a
//! tridiagonal one solved in O(n)), on faer. The p values run in parallel (rayon), and so do
//! faer's blocked kernels inside each. The search is in the `training` feature (see
//! [`GridSearch`]); the result types are always there. Points whose system is too
//! ill-conditioned (`condition·ε ≥ RELIABLE_LIMIT`), whose refinement does not reach a direct
//! solve's accuracy or whose tridiagonal factorisation fails are re-solved on the dense-basis
//! Cholesky route and counted in [`GridSearchResult::n_cholesky_fallbacks`].

use serde::{Deserialize, Serialize};

use super::MlsSvrParams;
use crate::{Error, Result};

#[cfg(feature = "training")]
mod search;
#[cfg(feature = "training")]
pub use search::GridSearch;

/// How the samples are split into cross-validation folds.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FoldScheme {
    /// The toolbox's scheme (for fidelity): rows shuffled once with a seeded RNG (ChaCha8,
    /// swap row i with a uniform row in [i, n)), then `folds` contiguous folds with the
    /// toolbox's rounding. Leaks at 60 Hz: neighbouring frames land in train and test.
    Shuffled {
        /// Number of folds (≥ 2).
        folds: usize,
        /// RNG seed.
        seed: u64,
    },
    /// Leave one group out: each distinct group id (trial/motion, given by the caller) is one
    /// validation fold. The default.
    #[default]
    LeaveOneGroupOut,
    /// `folds` contiguous blocks in the given (time) order, no shuffling.
    TimeBlocks {
        /// Number of folds (≥ 2).
        folds: usize,
    },
}

impl std::fmt::Display for FoldScheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Shuffled { folds, seed } => write!(f, "shuffled({folds} folds, seed {seed})"),
            Self::LeaveOneGroupOut => write!(f, "leave_one_group_out"),
            Self::TimeBlocks { folds } => write!(f, "time_blocks({folds} folds)"),
        }
    }
}

/// The hyper-parameter grid (every value > 0 and finite).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// γ values, in search order.
    pub gamma: Vec<f64>,
    /// λ values, in search order.
    pub lambda: Vec<f64>,
    /// p values (rad⁻² for the girdle predictor), in search order.
    pub p: Vec<f64>,
}

fn powers_of_two(from: i32, to: i32) -> Vec<f64> {
    (from..=to).step_by(2).map(|e| 2f64.powi(e)).collect()
}

impl Grid {
    /// GridMLSSVR's grid: γ ∈ 2^(−5:2:15), λ ∈ 2^(−10:2:10), p ∈ 2^(−15:2:3) (11×11×10).
    #[must_use]
    pub fn toolbox() -> Self {
        Self {
            gamma: powers_of_two(-5, 15),
            lambda: powers_of_two(-10, 10),
            p: powers_of_two(-15, 3),
        }
    }

    /// A custom grid.
    ///
    /// # Errors
    /// [`Error::InvalidHyperParameter`] for a non-positive or non-finite value, or
    /// [`Error::InvalidInput`] for an empty axis.
    pub fn new(gamma: Vec<f64>, lambda: Vec<f64>, p: Vec<f64>) -> Result<Self> {
        for (name, axis) in [("gamma", &gamma), ("lambda", &lambda), ("p", &p)] {
            if axis.is_empty() {
                return Err(Error::InvalidInput {
                    field: format!("grid.{name}"),
                    value: "[]".into(),
                    reason: "needs at least one value".into(),
                });
            }
            for &v in axis {
                MlsSvrParams::default().gamma(v).check().map_err(|_| {
                    Error::InvalidHyperParameter {
                        name,
                        value: v,
                        reason: "grid values must be finite and > 0",
                    }
                })?;
            }
        }
        Ok(Self { gamma, lambda, p })
    }

    /// Number of (γ, λ, p) points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.gamma.len() * self.lambda.len() * self.p.len()
    }

    /// Whether the grid has no point.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One evaluated grid point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// γ.
    pub gamma: f64,
    /// λ.
    pub lambda: f64,
    /// p.
    pub p: f64,
    /// Cross-validated MSE: total squared validation error over all folds and outputs divided
    /// by (validated samples × outputs), as GridMLSSVR (output unit², rad² for angles).
    pub mse: f64,
}

/// Outcome of a grid search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSearchResult {
    /// The winning hyper-parameters: the first strict minimum in the toolbox's loop order
    /// (γ outer, λ, p inner).
    pub best: MlsSvrParams,
    /// CV MSE of `best`.
    pub best_mse: f64,
    /// Every point, in the toolbox's loop order.
    pub points: Vec<GridPoint>,
    /// The fold scheme used.
    pub scheme: FoldScheme,
    /// Number of folds actually used.
    pub n_folds: usize,
    /// Points × folds re-solved on the Cholesky route because the grid's route (low-rank or
    /// tridiagonal) was ill-conditioned or did not converge.
    pub n_cholesky_fallbacks: usize,
    /// (fold, p) kernels solved on the low-rank route (the rest on the tridiagonal route).
    #[serde(default)]
    pub n_low_rank: usize,
    /// Largest condition estimate of H met in the search.
    pub max_condition: f64,
}

/// The cross-validation record stored in a model's provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvRecord {
    /// Fold scheme.
    pub scheme: FoldScheme,
    /// Number of folds.
    pub n_folds: usize,
    /// CV MSE of the chosen point (output unit²).
    pub mse: f64,
    /// Number of grid points searched.
    pub grid_points: usize,
}
