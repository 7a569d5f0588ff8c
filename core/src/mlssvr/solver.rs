//! Solvers of the MLS-SVR linear system (Xu et al. 2013; toolbox `MLSSVRTrain`).
//!
//! With n samples, m outputs, kernel matrix K (n×n), `c = m/λ` and `g = 1/γ`, the toolbox
//! solves `H·η = P`, `H·ν = y` with
//! `H = (11ᵀ)⊗K + I_m⊗(c·K + g·I)` ((m·n)×(m·n), output-major blocks), `P = I_m⊗1_n`,
//! `S = Pᵀη`, `b = S⁻¹ηᵀy`, `α = ν − η·b`. Three routes give the same (α, b):
//!
//! - [`SolverRoute::Dense`]: the literal dense (m·n)×(m·n) factorisation, for tests and benches;
//! - [`SolverRoute::Cholesky`]: summing the m block rows gives `((m+c)K + gI)·Σ_t z_t = Σ_t r_t`,
//!   then `(cK + gI)·z_t = r_t − K·Σ_s z_s`: two n×n Cholesky factorisations;
//! - [`SolverRoute::Eigen`]: with `K = QΛQᵀ`, H is block diagonal in the eigenbasis, one m×m
//!   block `λ_i·11ᵀ + a_i·I` (`a_i = c·λ_i + g`) per eigenvalue, inverted in closed form; one
//!   eigendecomposition serves every (γ, λ).
//!
//! The route types live here for every build (a model file records its route); the solvers
//! themselves, on faer, only with the `training` feature (the FMU's tick never solves).

use serde::{Deserialize, Serialize};

#[cfg(feature = "training")]
mod routes;
#[cfg(feature = "training")]
pub use routes::RELIABLE_LIMIT;
#[cfg(feature = "training")]
pub(crate) use routes::{
    LowRankKernel, TridiagonalKernel, matmul, solve_cholesky, solve_dense, solve_eigen,
};

/// Which route solved the MLS-SVR system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverRoute {
    /// Literal dense (m·n)×(m·n) Cholesky (LU if that fails), as the MATLAB toolbox does.
    Dense,
    /// Two n×n Cholesky factorisations (the default for a single fit).
    Cholesky,
    /// One eigendecomposition of K, closed-form inverse per (γ, λ) (the grid search's route).
    Eigen,
}

impl SolverRoute {
    /// Lower-case name of the route, as error messages and the model file spell it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Dense => "dense",
            Self::Cholesky => "cholesky",
            Self::Eigen => "eigen",
        }
    }
}

/// Diagnostics of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveDiagnostics {
    /// The route that produced the solution (after any fallback).
    pub route: SolverRoute,
    /// 2-norm condition number of H: exact from the spectrum on the eigen route, otherwise the
    /// upper bound `((m + m/λ)·‖K‖∞ + 1/γ)·γ`.
    pub condition_estimate: f64,
}
