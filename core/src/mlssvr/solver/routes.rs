//! The solver routes on faer: blocked, vectorised Cholesky, triangular solves, tridiagonal and
//! eigen reductions and matrix products, parallel on rayon's pool (faer's global parallelism;
//! `RAYON_NUM_THREADS` sets the thread count). Inputs and outputs stay nalgebra matrices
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

/// The upper bound `((m + c)·‖K‖∞ + g)/g` on the condition number of H. K is symmetric, so
/// ‖K‖∞ (largest row sum) is the largest column sum, read down the contiguous columns.
fn condition_bound(k: &DMatrix<f64>, m: usize, c: f64, g: f64) -> f64 {
    let norm_inf = k
        .column_iter()
        .map(|col| col.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    ((m as f64 + c) * norm_inf + g) / g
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

/// Limit on `condition · ε` (condition ≳ 4.5e13) above which a grid point's solution in the
/// tridiagonal basis is redone on the Cholesky route.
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
