//! The solver routes on faer: blocked, vectorised Cholesky, triangular solves, tridiagonal and
//! eigen reductions, the grid's low-rank preconditioner and refinement, and matrix products,
//! parallel on rayon's pool (faer's global parallelism; `RAYON_NUM_THREADS` sets the thread
//! count). Inputs and outputs stay nalgebra matrices
//! (column-major, viewed by faer without a copy); only the n×n work runs in faer.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::householder;
use faer::linalg::solvers::Solve;
use faer::{Conj, Mat, MatRef, Side};
use nalgebra::{DMatrix, DVector};

use super::{SolveDiagnostics, SolverRoute};
use crate::{Error, Result};

/// Coefficients of a solved system.
#[derive(Debug, Clone)]
pub(crate) struct Solution {
    /// α, n×m (column t = output t).
    pub alpha: DMatrix<f64>,
    /// b, m.
    pub b: DVector<f64>,
    pub diagnostics: SolveDiagnostics,
}

/// A faer view of a nalgebra matrix (both column-major and contiguous: no copy).
fn view(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// `a·b` through faer's blocked, multi-threaded matrix product (nalgebra's is neither: in the
/// grid search it was 16 % of the demo's training time as 121 small products per fold).
pub(crate) fn matmul(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    to_dmatrix((view(a) * view(b)).as_ref())
}

/// A nalgebra copy of a faer matrix.
fn to_dmatrix(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// `scale·K + shift·I` as a faer matrix.
fn shifted(k: MatRef<'_, f64>, scale: f64, shift: f64) -> Mat<f64> {
    Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
        scale * k[(i, j)] + if i == j { shift } else { 0.0 }
    })
}

fn coefficients(m: usize, gamma: f64, lambda: f64) -> (f64, f64) {
    (m as f64 / lambda, 1.0 / gamma)
}

/// ‖K‖∞ (largest row sum); K is symmetric, so read down the contiguous columns.
fn norm_inf(k: &DMatrix<f64>) -> f64 {
    k.column_iter()
        .map(|col| col.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The upper bound `((m + c)·‖K‖∞ + g)/g` on the condition number of H, from ‖K‖∞.
fn condition_from_norm(norm_inf: f64, m: usize, c: f64, g: f64) -> f64 {
    ((m as f64 + c) * norm_inf + g) / g
}

/// [`condition_from_norm`] of K.
fn condition_bound(k: &DMatrix<f64>, m: usize, c: f64, g: f64) -> f64 {
    condition_from_norm(norm_inf(k), m, c, g)
}

/// `b = S⁻¹·q`, `α = ν − η·b` from the solved right-hand sides (all as n×m block matrices;
/// `eta[s]` is the solution for the s-th column of P), as the `Solution` of `route`.
fn assemble(
    eta: &[DMatrix<f64>],
    nu: &DMatrix<f64>,
    y: &DMatrix<f64>,
    route: SolverRoute,
    condition_estimate: f64,
) -> Result<Solution> {
    let m = y.ncols();
    // S[t, s] = Pᵀ η^(s) = 1ᵀ η^(s)_t ; q_s = η^(s)ᵀ y.
    let s_mat = DMatrix::from_fn(m, m, |t, s| eta[s].column(t).sum());
    let q = DVector::from_fn(m, |s, _| eta[s].dot(y));
    let b = s_mat.lu().solve(&q).ok_or(Error::SolveFailed {
        route: route.name(),
        condition_estimate,
    })?;
    let mut alpha = nu.clone();
    for (s, e) in eta.iter().enumerate() {
        alpha -= e * b[s];
    }
    Ok(Solution {
        alpha,
        b,
        diagnostics: SolveDiagnostics {
            route,
            condition_estimate,
        },
    })
}

/// Literal dense solve, as `MLSSVRTrain` does: builds H ((m·n)×(m·n)) and P explicitly.
pub(crate) fn solve_dense(
    k: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
    lambda: f64,
) -> Result<Solution> {
    let (n, m) = (y.nrows(), y.ncols());
    let (c, g) = coefficients(m, gamma, lambda);
    let mn = m * n;
    let kv = view(k);
    let h = Mat::from_fn(mn, mn, |i, j| {
        let scale = if i / n == j / n { 1.0 + c } else { 1.0 };
        scale * kv[(i % n, j % n)] + if i == j { g } else { 0.0 }
    });
    let rhs = Mat::from_fn(mn, m + 1, |i, col| match col {
        col if col == m => y[(i % n, i / n)],
        t => f64::from(u8::from(i / n == t)),
    });
    let condition_estimate = condition_bound(k, m, c, g);
    let sol = match h.llt(Side::Lower) {
        Ok(ch) => ch.solve(&rhs),
        Err(_) => h.partial_piv_lu().solve(&rhs),
    };
    let failed = Error::SolveFailed {
        route: SolverRoute::Dense.name(),
        condition_estimate,
    };
    if (0..=m).any(|col| sol.col(col).iter().any(|v| !v.is_finite())) {
        return Err(failed);
    }
    let unstack = |col: usize| DMatrix::from_fn(n, m, |i, t| sol[(t * n + i, col)]);
    let eta: Vec<DMatrix<f64>> = (0..m).map(unstack).collect();
    let nu = unstack(m);
    assemble(&eta, &nu, y, SolverRoute::Dense, condition_estimate)
}

/// Structured solve with two n×n Cholesky factorisations; falls back to the eigen route when a
/// factorisation fails (numerically indefinite at extreme (γ, λ)).
pub(crate) fn solve_cholesky(
    k: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
    lambda: f64,
) -> Result<Solution> {
    let (n, m) = (y.nrows(), y.ncols());
    let (c, g) = coefficients(m, gamma, lambda);
    let condition_estimate = condition_bound(k, m, c, g);
    let kv = view(k);
    let factor = |scale: f64| shifted(kv, scale, g).llt(Side::Lower).ok();
    let (Some(a1), Some(a2)) = (factor(c), factor(m as f64 + c)) else {
        return solve_eigen(k, y, gamma, lambda);
    };
    // Solves H·z = r for r given as n×m blocks.
    let solve_h = |r: MatRef<'_, f64>| -> DMatrix<f64> {
        let sum_r = Mat::from_fn(n, 1, |i, _| (0..m).map(|t| r[(i, t)]).sum::<f64>());
        let ks = kv * a2.solve(&sum_r);
        let mut z = Mat::from_fn(n, m, |i, t| r[(i, t)] - ks[(i, 0)]);
        a1.solve_in_place(&mut z);
        to_dmatrix(z.as_ref())
    };
    let eta: Vec<DMatrix<f64>> = (0..m)
        .map(|s| solve_h(Mat::from_fn(n, m, |_, t| f64::from(u8::from(t == s))).as_ref()))
        .collect();
    let nu = solve_h(view(y));
    assemble(&eta, &nu, y, SolverRoute::Cholesky, condition_estimate)
}

/// Structured solve through one eigendecomposition of K.
pub(crate) fn solve_eigen(
    k: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
    lambda: f64,
) -> Result<Solution> {
    let ek = EigenKernel::new(k).map_err(|()| Error::SolveFailed {
        route: SolverRoute::Eigen.name(),
        condition_estimate: f64::INFINITY,
    })?;
    let yt = ek.project(y);
    let sol = ek.solve(&yt, gamma, lambda);
    Ok(Solution {
        alpha: ek.unproject(&sol.alpha_tilde),
        b: sol.b,
        diagnostics: SolveDiagnostics {
            route: SolverRoute::Eigen,
            condition_estimate: sol.condition,
        },
    })
}

/// Limit on `condition · ε` (condition ≳ 4.5e13) above which a grid point's solution (low-rank
/// or tridiagonal route) is redone on the Cholesky route.
pub const RELIABLE_LIMIT: f64 = 1e-2;

/// `K = Q·diag(λ)·Qᵀ` with the eigenvalues clipped at 0 (K is positive semi-definite), plus
/// `Qᵀ·1`; solves the MLS-SVR system for any (γ, λ) in O(m·n) in the eigenbasis.
struct EigenKernel {
    /// Orthonormal eigenvectors (columns).
    q: Mat<f64>,
    evals: Vec<f64>,
    u: Vec<f64>,
}

/// A solution in the eigen or tridiagonal basis.
pub(crate) struct EigenSolution {
    /// Qᵀα, n×m.
    pub alpha_tilde: DMatrix<f64>,
    pub b: DVector<f64>,
    /// 2-norm condition number of H: exact from the spectrum (eigen basis) or the Gershgorin
    /// bound (tridiagonal basis).
    pub condition: f64,
    /// Whether `condition · ε < RELIABLE_LIMIT` (and, in the tridiagonal basis, every pivot
    /// was positive); when false, callers re-solve that point on the Cholesky route.
    pub reliable: bool,
}

impl EigenKernel {
    /// Err when faer's self-adjoint eigen solver does not converge.
    fn new(k: &DMatrix<f64>) -> std::result::Result<Self, ()> {
        let eig = view(k).self_adjoint_eigen(Side::Lower).map_err(|_| ())?;
        let q = eig.U().to_owned();
        let s = eig.S().column_vector();
        let n = k.nrows();
        let evals = (0..n).map(|i| s[i].max(0.0)).collect();
        let u = (0..n).map(|j| q.col(j).iter().sum()).collect();
        Ok(Self { q, evals, u })
    }

    /// Qᵀ·Y for Y n×m.
    fn project(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        to_dmatrix((self.q.transpose() * view(y)).as_ref())
    }

    /// Q·Ỹ for Ỹ n×m (back from the eigenbasis).
    fn unproject(&self, yt: &DMatrix<f64>) -> DMatrix<f64> {
        to_dmatrix((&self.q * view(yt)).as_ref())
    }

    /// Solves for (Qᵀα, b) given `yt = Qᵀy`.
    fn solve(&self, yt: &DMatrix<f64>, gamma: f64, lambda: f64) -> EigenSolution {
        let (n, m) = (yt.nrows(), yt.ncols());
        let (c, g) = coefficients(m, gamma, lambda);
        let mf = m as f64;
        let mut d1 = 0.0;
        let mut d2 = 0.0;
        let mut q = DVector::<f64>::zeros(m);
        let mut hmax = 0.0f64;
        let mut hmin = f64::INFINITY;
        // resid[i, t] = ỹ_t,i − β_i·Y_i (reused for α̃).
        let mut resid = DMatrix::<f64>::zeros(n, m);
        for i in 0..n {
            let li = self.evals[i];
            let a = c * li + g;
            let beta = li / (a + mf * li);
            hmax = hmax.max(a + mf * li);
            hmin = hmin.min(a);
            let ui = self.u[i];
            d1 += ui * ui / a;
            d2 += ui * ui * beta / a;
            let ysum: f64 = yt.row(i).sum();
            for t in 0..m {
                let r = yt[(i, t)] - beta * ysum;
                resid[(i, t)] = r;
                q[t] += ui * r / a;
            }
        }
        // S = d1·I − d2·11ᵀ ; S⁻¹ = (I + d2/(d1 − m·d2)·11ᵀ)/d1.
        let qsum = q.sum();
        let b = q.map(|qs| (qs + d2 / (d1 - mf * d2) * qsum) / d1);
        let bsum = b.sum();
        let mut alpha_tilde = resid;
        for i in 0..n {
            let li = self.evals[i];
            let a = c * li + g;
            let beta = li / (a + mf * li);
            for t in 0..m {
                alpha_tilde[(i, t)] = (alpha_tilde[(i, t)] - self.u[i] * (b[t] - beta * bsum)) / a;
            }
        }
        let condition = hmax / hmin;
        let reliable = condition * f64::EPSILON < RELIABLE_LIMIT;
        EigenSolution {
            alpha_tilde,
            b,
            condition,
            reliable,
        }
    }
}

/// `K = Q·T·Qᵀ` with T symmetric tridiagonal (faer's blocked Householder reduction, the first
/// stage of an eigendecomposition): every system matrix of the MLS-SVR solve is
/// `σ₁·K + σ₀·I = Q·(σ₁·T + σ₀·I)·Qᵀ`, so in the Q basis each (γ, λ) costs a few O(n)
/// tridiagonal solves. Q = diag(1, H) is kept as its Householder reflectors (never formed):
/// Qᵀ·Y and Y·Q are applied blockwise. The grid search's per-(fold, p) factorisation.
pub(crate) struct TridiagonalKernel {
    /// The reduced matrix: T on its diagonal and sub-diagonal, the reflectors below.
    reflectors: Mat<f64>,
    /// The reflectors' block factors (faer's blocked Householder sequence).
    factors: Mat<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    u: DVector<f64>,
    /// Gershgorin bound on λ_max(T) = λ_max(K).
    lmax: f64,
}

impl TridiagonalKernel {
    pub fn new(k: &DMatrix<f64>) -> Self {
        let n = k.nrows();
        let par = faer::get_global_parallelism();
        let mut reflectors = view(k).to_owned();
        let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n, n);
        let mut factors = Mat::zeros(bs, n.saturating_sub(1));
        let mut mem = MemBuffer::new(faer::linalg::evd::tridiag::tridiag_in_place_scratch::<f64>(
            n,
            par,
            Default::default(),
        ));
        faer::linalg::evd::tridiag::tridiag_in_place(
            reflectors.as_mut(),
            factors.as_mut(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        let diag: Vec<f64> = (0..n).map(|i| reflectors[(i, i)]).collect();
        let off: Vec<f64> = (1..n).map(|i| reflectors[(i, i - 1)]).collect();
        let lmax = (0..n)
            .map(|i| {
                diag[i]
                    + if i > 0 { off[i - 1].abs() } else { 0.0 }
                    + if i + 1 < n { off[i].abs() } else { 0.0 }
            })
            .fold(0.0, f64::max);
        let mut tk = Self {
            reflectors,
            factors,
            diag,
            off,
            u: DVector::zeros(0),
            lmax,
        };
        tk.u = tk
            .project(&DMatrix::from_element(n, 1, 1.0))
            .column(0)
            .into();
        tk
    }

    /// Qᵀ·Y for Y n×m.
    pub fn project(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        let n = y.nrows();
        let mut out = view(y).to_owned();
        if n > 1 {
            let par = faer::get_global_parallelism();
            let mut mem = MemBuffer::new(
                householder::apply_block_householder_sequence_transpose_on_the_left_in_place_scratch::<
                    f64,
                >(n - 1, self.factors.nrows(), y.ncols()),
            );
            householder::apply_block_householder_sequence_transpose_on_the_left_in_place_with_conj(
                self.reflectors.submatrix(1, 0, n - 1, n - 1),
                self.factors.as_ref(),
                Conj::No,
                out.as_mut().subrows_mut(1, n - 1),
                par,
                MemStack::new(&mut mem),
            );
        }
        to_dmatrix(out.as_ref())
    }

    /// Q·Ỹ for Ỹ n×m (back from the tridiagonal basis: α = Q·α̃).
    pub fn q_times(&self, yt: &DMatrix<f64>) -> DMatrix<f64> {
        let n = yt.nrows();
        let mut out = view(yt).to_owned();
        if n > 1 {
            let par = faer::get_global_parallelism();
            let mut mem = MemBuffer::new(
                householder::apply_block_householder_sequence_on_the_left_in_place_scratch::<f64>(
                    n - 1,
                    self.factors.nrows(),
                    yt.ncols(),
                ),
            );
            householder::apply_block_householder_sequence_on_the_left_in_place_with_conj(
                self.reflectors.submatrix(1, 0, n - 1, n - 1),
                self.factors.as_ref(),
                Conj::No,
                out.as_mut().subrows_mut(1, n - 1),
                par,
                MemStack::new(&mut mem),
            );
        }
        to_dmatrix(out.as_ref())
    }

    /// LDLᵀ of `s1·T + s0·I`: returns (pivots d, multipliers l), or None if a pivot is not
    /// positive and finite.
    fn factor(&self, s1: f64, s0: f64) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = self.diag.len();
        let mut d = vec![0.0; n];
        let mut l = vec![0.0; n.saturating_sub(1)];
        d[0] = s1 * self.diag[0] + s0;
        for i in 1..n {
            let e = s1 * self.off[i - 1];
            l[i - 1] = e / d[i - 1];
            d[i] = s1 * self.diag[i] + s0 - l[i - 1] * e;
        }
        d.iter()
            .all(|v| v.is_finite() && *v > 0.0)
            .then_some((d, l))
    }

    /// Solves (LDLᵀ)·x = r in place.
    fn solve_factored((d, l): &(Vec<f64>, Vec<f64>), r: &mut [f64]) {
        let n = d.len();
        for i in 1..n {
            r[i] -= l[i - 1] * r[i - 1];
        }
        for i in 0..n {
            r[i] /= d[i];
        }
        for i in (0..n.saturating_sub(1)).rev() {
            r[i] -= l[i] * r[i + 1];
        }
    }

    /// T·v.
    fn t_mul(&self, v: &[f64]) -> Vec<f64> {
        let n = v.len();
        (0..n)
            .map(|i| {
                let mut s = self.diag[i] * v[i];
                if i > 0 {
                    s += self.off[i - 1] * v[i - 1];
                }
                if i + 1 < n {
                    s += self.off[i] * v[i + 1];
                }
                s
            })
            .collect()
    }

    /// Solves for (Qᵀα, b) given `yt = Qᵀy` (the Cholesky route's two-step solve, in the Q
    /// basis). `reliable` is false when a tridiagonal pivot fails or `condition·ε ≥
    /// RELIABLE_LIMIT` (condition from the Gershgorin bound).
    pub fn solve(&self, yt: &DMatrix<f64>, gamma: f64, lambda: f64) -> EigenSolution {
        let (n, m) = (yt.nrows(), yt.ncols());
        let (c, g) = coefficients(m, gamma, lambda);
        let condition = ((m as f64 + c) * self.lmax + g) / g;
        let fail = || EigenSolution {
            alpha_tilde: DMatrix::zeros(n, m),
            b: DVector::zeros(m),
            condition,
            reliable: false,
        };
        let (Some(f1), Some(f2)) = (self.factor(c, g), self.factor(m as f64 + c, g)) else {
            return fail();
        };
        // H·z = r in the Q basis, r given as n×m blocks.
        let solve_h = |r: &DMatrix<f64>| -> DMatrix<f64> {
            let mut sum: Vec<f64> = r.column_sum().iter().copied().collect();
            Self::solve_factored(&f2, &mut sum);
            let ts = self.t_mul(&sum);
            let mut z = r.clone();
            for mut col in z.column_iter_mut() {
                for (v, t) in col.iter_mut().zip(&ts) {
                    *v -= t;
                }
                Self::solve_factored(&f1, col.as_mut_slice());
            }
            z
        };
        let eta: Vec<DMatrix<f64>> = (0..m)
            .map(|s| {
                let mut r = DMatrix::<f64>::zeros(n, m);
                r.column_mut(s).copy_from(&self.u);
                solve_h(&r)
            })
            .collect();
        let nu = solve_h(yt);
        // Pᵀη and ηᵀy are inner products with 1 and y, preserved in the Q basis.
        let s_mat = DMatrix::from_fn(m, m, |t, s| eta[s].column(t).dot(&self.u));
        let q = DVector::from_fn(m, |s, _| eta[s].dot(yt));
        let Some(b) = s_mat.lu().solve(&q) else {
            return fail();
        };
        let mut alpha_tilde = nu;
        for (s, e) in eta.iter().enumerate() {
            alpha_tilde -= e * b[s];
        }
        let reliable = condition * f64::EPSILON < RELIABLE_LIMIT;
        EigenSolution {
            alpha_tilde,
            b,
            condition,
            reliable,
        }
    }
}

/// Largest pivot left when the pivoted Cholesky of K stops, relative to K's largest diagonal.
const PIVOT_TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// Most refinement sweeps per system before its last correction decides.
const MAX_SWEEPS: usize = 8;

/// One shifted kernel system `(s1·K + s0·I)·X = B` of a [`LowRankKernel::solve_shifted`]
/// batch: its coefficients and its right-hand sides' columns in the stacked B.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shifted {
    /// Scale of K.
    pub s1: f64,
    /// Shift (> 0).
    pub s0: f64,
    /// First column of this system's right-hand sides in the stacked B.
    pub first_col: usize,
    /// Number of right-hand sides.
    pub cols: usize,
}

/// `K ≈ U·diag(λ)·Uᵀ` (U n×r orthonormal) from a pivoted Cholesky of K stopped at pivots
/// ≤ [`PIVOT_TOLERANCE`]·max diag (LAPACK `pstrf`'s criterion): the grid's kernels are
/// numerically low-rank (at 3200 rows, ranks 14–571 over the toolbox's p ∈ 2^(−15:2:3)), so this
/// costs O(n·r²) against the O(n³) tridiagonal reduction. It is only a preconditioner: every
/// system `(s1·K + s0·I)·X = B` is solved by iterative refinement against the exact K (one
/// matrix product with K per sweep), so the solutions are those of the exact K to the accuracy
/// of a backward-stable direct solve (stopping rule in [`solve_shifted`](Self::solve_shifted)).
pub(crate) struct LowRankKernel {
    u: Mat<f64>,
    evals: Vec<f64>,
    /// Bound on ‖K − L·Lᵀ‖₂: the trace of the PSD remainder (its diagonal left by the
    /// factorisation) plus n·ε·max diag for that diagonal's rounding.
    residual: f64,
}

impl LowRankKernel {
    /// None when the rank would exceed `max_rank` (then the tridiagonal route is cheaper).
    pub fn new(k: &DMatrix<f64>, max_rank: usize) -> Option<Self> {
        let n = k.nrows();
        let mut d: Vec<f64> = (0..n).map(|i| k[(i, i)]).collect();
        let max_diag = d.iter().copied().fold(0.0, f64::max);
        let tol = PIVOT_TOLERANCE * max_diag;
        let mut l = Mat::<f64>::zeros(n, max_rank.min(n));
        let mut rank = 0;
        loop {
            let (piv, &dmax) = d.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
            if dmax <= tol {
                break;
            }
            if rank == l.ncols() {
                return None;
            }
            let mut col: Vec<f64> = k.column(piv).iter().copied().collect();
            for j in 0..rank {
                let f = l[(piv, j)];
                for (c, v) in col.iter_mut().zip(l.col(j).iter()) {
                    *c -= f * v;
                }
            }
            let s = dmax.sqrt();
            for (i, c) in col.iter().enumerate() {
                let v = c / s;
                l[(i, rank)] = v;
                d[i] -= v * v;
            }
            d[piv] = 0.0;
            rank += 1;
        }
        let residual =
            d.iter().map(|v| v.max(0.0)).sum::<f64>() + n as f64 * f64::EPSILON * max_diag;
        if rank == 0 {
            return Some(Self {
                u: Mat::zeros(n, 0),
                evals: Vec::new(),
                residual,
            });
        }
        // L = Q·R, L·Lᵀ = Q·(R·Rᵀ)·Qᵀ, R·Rᵀ = W·diag(λ)·Wᵀ: U = Q·W, orthonormal to round-off.
        let qr = l.subcols(0, rank).qr();
        let r = qr.thin_R();
        let eig = (r * r.transpose()).self_adjoint_eigen(Side::Lower).ok()?;
        let s = eig.S().column_vector();
        Some(Self {
            u: qr.compute_thin_Q() * eig.U(),
            evals: (0..rank).map(|i| s[i].max(0.0)).collect(),
            residual,
        })
    }

    /// The preconditioner's inverse on the systems' columns of `b` (stacked as in
    /// `systems`): `U·diag(1/(s1·λ + s0))·Uᵀ·B + (I − U·Uᵀ)·B/s0`.
    fn apply_inverse(&self, b: MatRef<'_, f64>, systems: &[Shifted]) -> Mat<f64> {
        let mut dt = self.u.transpose() * b;
        for s in systems {
            for j in s.first_col..s.first_col + s.cols {
                for (i, v) in dt.col_mut(j).iter_mut().enumerate() {
                    *v *= 1.0 / (s.s1 * self.evals[i] + s.s0) - 1.0 / s.s0;
                }
            }
        }
        let mut x = &self.u * dt;
        for s in systems {
            for j in s.first_col..s.first_col + s.cols {
                for (xv, bv) in x.col_mut(j).iter_mut().zip(b.col(j).iter()) {
                    *xv += bv / s.s0;
                }
            }
        }
        x
    }

    /// Solves every system of `systems` (right-hand sides stacked in `b`, n × Σ cols) against
    /// the exact `k`: preconditioned iterative refinement, one product K·X per sweep over the
    /// systems still refining. The iteration contracts by at most ρ = s1·‖K − LLᵀ‖₂/s0 per
    /// sweep; a system stops when its error estimate (its last correction times the smaller of
    /// ρ and the last observed contraction) is below 4ε of its solution (max norms), or when
    /// its correction no longer halves (the limiting accuracy). It is reliable when that last
    /// correction is within 64·ε·κ, κ = (s1·‖K‖∞ + s0)/s0 its condition bound: the forward
    /// error a backward-stable direct solve promises. Returns X and one flag per system.
    /// `norm_inf` is ‖K‖∞.
    pub fn solve_shifted(
        &self,
        k: &DMatrix<f64>,
        norm_inf: f64,
        b: &Mat<f64>,
        systems: &[Shifted],
    ) -> (Mat<f64>, Vec<bool>) {
        let kv = view(k);
        let mut x = self.apply_inverse(b.as_ref(), systems);
        let rho: Vec<f64> = systems
            .iter()
            .map(|s| s.s1 * self.residual / s.s0)
            .collect();
        let mut prev = vec![f64::INFINITY; systems.len()];
        // Before any sweep the preconditioned solution's relative error is at most ρ/(1 − ρ).
        let mut reliable: Vec<bool> = rho.iter().map(|&r| r <= 4.0 * f64::EPSILON).collect();
        let mut active: Vec<usize> = (0..systems.len()).filter(|&j| !reliable[j]).collect();
        for _ in 0..MAX_SWEEPS {
            if active.is_empty() {
                break;
            }
            // The active systems' columns side by side, re-indexed.
            let mut sub = Vec::with_capacity(active.len());
            let mut width = 0;
            for &j in &active {
                sub.push(Shifted {
                    first_col: width,
                    ..systems[j]
                });
                width += systems[j].cols;
            }
            let gather = |m: &Mat<f64>| {
                let mut g = Mat::<f64>::zeros(m.nrows(), width);
                for (s, &j) in sub.iter().zip(&active) {
                    for c in 0..s.cols {
                        g.col_mut(s.first_col + c)
                            .copy_from(m.col(systems[j].first_col + c));
                    }
                }
                g
            };
            let xa = gather(&x);
            let mut ra = gather(b);
            let kx = kv * &xa;
            for s in &sub {
                for c in s.first_col..s.first_col + s.cols {
                    for ((r, k), x) in ra
                        .col_mut(c)
                        .iter_mut()
                        .zip(kx.col(c).iter())
                        .zip(xa.col(c).iter())
                    {
                        *r -= s.s1 * k + s.s0 * x;
                    }
                }
            }
            let dx = self.apply_inverse(ra.as_ref(), &sub);
            let mut still = Vec::with_capacity(active.len());
            for (s, &j) in sub.iter().zip(&active) {
                let (mut dmax, mut xmax) = (0.0f64, 0.0f64);
                for c in 0..s.cols {
                    let dst = systems[j].first_col + c;
                    for (xv, dv) in x
                        .col_mut(dst)
                        .iter_mut()
                        .zip(dx.col(s.first_col + c).iter())
                    {
                        *xv += dv;
                        dmax = dmax.max(dv.abs());
                        xmax = xmax.max(xv.abs());
                    }
                }
                let rel = if xmax > 0.0 { dmax / xmax } else { 0.0 };
                let kappa = (s.s1 * norm_inf + s.s0) / s.s0;
                reliable[j] = rel.is_finite() && rel <= 64.0 * f64::EPSILON * kappa.max(1.0);
                let contraction = if prev[j].is_finite() {
                    rho[j].min(rel / prev[j])
                } else {
                    rho[j]
                };
                let estimate = rel * contraction;
                if rel.is_finite() && estimate > 4.0 * f64::EPSILON && rel < 0.5 * prev[j] {
                    still.push(j);
                }
                prev[j] = rel;
            }
            active = still;
        }
        (x, reliable)
    }
}

/// A grid point's solution from [`LowRankKernel::solve_points`] (original basis), with H's
/// condition bound.
pub(crate) struct PointSolution {
    pub solution: Option<Solution>,
    pub condition: f64,
}

impl LowRankKernel {
    /// The MLS-SVR solutions (α, b) of every (γ, λ) in `points` for training outputs `y`
    /// (n×m), as the Cholesky route splits H: `A₁ = cK + gI` for the differences between
    /// outputs and `A₂ = (m + c)K + gI` for their sum, so per point A₁ is solved for
    /// [1, y_t − ȳ (t < m − 1)] and A₂ for [1, Σ_t y_t], all refined in one batch. `solution` is None
    /// when a system is not reliable (see [`solve_shifted`](Self::solve_shifted)) or
    /// `condition·ε ≥ RELIABLE_LIMIT`: the caller re-solves that point on the Cholesky route.
    pub fn solve_points(
        &self,
        k: &DMatrix<f64>,
        y: &DMatrix<f64>,
        points: &[(f64, f64)],
    ) -> Vec<PointSolution> {
        let (n, m) = (y.nrows(), y.ncols());
        let mf = m as f64;
        // Columns per point: [A₂: 1, Σy | A₁: 1, y_t − ȳ for t < m − 1] (the last difference
        // is minus the sum of the others).
        let per = m + 2;
        let mean: Vec<f64> = (0..n).map(|i| y.row(i).sum() / mf).collect();
        let b = Mat::from_fn(n, per * points.len(), |i, j| match j % per {
            0 | 2 => 1.0,
            1 => mf * mean[i],
            t => y[(i, t - 3)] - mean[i],
        });
        let mut systems = Vec::with_capacity(2 * points.len());
        for (p, &(gamma, lambda)) in points.iter().enumerate() {
            let (c, g) = coefficients(m, gamma, lambda);
            systems.push(Shifted {
                s1: mf + c,
                s0: g,
                first_col: p * per,
                cols: 2,
            });
            systems.push(Shifted {
                s1: c,
                s0: g,
                first_col: p * per + 2,
                cols: m,
            });
        }
        let norm = norm_inf(k);
        let (x, ok) = self.solve_shifted(k, norm, &b, &systems);
        points
            .iter()
            .enumerate()
            .map(|(p, &(gamma, lambda))| {
                let (c, g) = coefficients(m, gamma, lambda);
                let condition = condition_from_norm(norm, m, c, g);
                let col = |j: usize| x.col(p * per + j);
                let solution =
                    (ok[2 * p] && ok[2 * p + 1] && condition * f64::EPSILON < RELIABLE_LIMIT)
                        .then(|| {
                            // η_s,t = A₂⁻¹1/m + (δ_ts − 1/m)·A₁⁻¹1 ; ν_t = A₂⁻¹Σy/m + A₁⁻¹(y_t − ȳ).
                            let eta: Vec<DMatrix<f64>> = (0..m)
                                .map(|s| {
                                    DMatrix::from_fn(n, m, |i, t| {
                                        col(0)[i] / mf
                                            + (f64::from(u8::from(t == s)) - 1.0 / mf) * col(2)[i]
                                    })
                                })
                                .collect();
                            let diff = |i: usize, t: usize| {
                                if t + 1 < m {
                                    col(3 + t)[i]
                                } else {
                                    -(0..m - 1).map(|s| col(3 + s)[i]).sum::<f64>()
                                }
                            };
                            let nu = DMatrix::from_fn(n, m, |i, t| col(1)[i] / mf + diff(i, t));
                            assemble(&eta, &nu, y, SolverRoute::Eigen, condition).ok()
                        })
                        .flatten();
                PointSolution {
                    solution,
                    condition,
                }
            })
            .collect()
    }
}
