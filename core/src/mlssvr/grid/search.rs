//! The search itself (training builds only): folds, one low-rank preconditioner (or tridiagonal
//! reduction) per (fold, p), every (γ, λ) refined against it (or solved in its basis), the
//! Cholesky fallback, and the literal route for tests.

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::super::{MlsSvrModel, MlsSvrParams, check_dims, kernel, rows_to_matrix, solver};
use super::{CvRecord, FoldScheme, Grid, GridPoint, GridSearchResult};
use crate::{Error, Result};

/// Grid search builder: `GridSearch::new().grid(..).scheme(..).run(..)`.
#[derive(Debug, Clone, Default)]
pub struct GridSearch {
    grid: Option<Grid>,
    scheme: FoldScheme,
    standardise_inputs: bool,
}

/// One fold: training and validation row indices.
struct Fold {
    train: Vec<usize>,
    val: Vec<usize>,
}

fn select_rows(m: &DMatrix<f64>, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(idx.len(), m.ncols(), |i, j| m[(idx[i], j)])
}

fn contiguous_folds(order: &[usize], folds: usize) -> Vec<Fold> {
    let n = order.len();
    (0..folds)
        .map(|v| {
            let start = ((v * n) as f64 / folds as f64).round() as usize;
            let end = (((v + 1) * n) as f64 / folds as f64).round() as usize;
            let val = order[start..end].to_vec();
            let train = order[..start]
                .iter()
                .chain(&order[end..])
                .copied()
                .collect();
            Fold { train, val }
        })
        .collect()
}

impl FoldScheme {
    fn folds(&self, n: usize, groups: Option<&[u32]>) -> Result<Vec<Fold>> {
        let bad = |reason: String| Error::InvalidFolds {
            scheme: self.to_string(),
            reason,
        };
        let folds = match self {
            Self::Shuffled { folds, seed } => {
                if *folds < 2 || *folds > n {
                    return Err(bad(format!("folds = {folds} must be in 2..={n} (samples)")));
                }
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                let mut order: Vec<usize> = (0..n).collect();
                for i in 0..n {
                    let k = rng.random_range(i..n);
                    order.swap(i, k);
                }
                contiguous_folds(&order, *folds)
            }
            Self::TimeBlocks { folds } => {
                if *folds < 2 || *folds > n {
                    return Err(bad(format!("folds = {folds} must be in 2..={n} (samples)")));
                }
                contiguous_folds(&(0..n).collect::<Vec<_>>(), *folds)
            }
            Self::LeaveOneGroupOut => {
                let groups = groups.ok_or_else(|| {
                    bad(
                        "needs group ids (trial/motion per sample); use TimeBlocks without them"
                            .into(),
                    )
                })?;
                if groups.len() != n {
                    return Err(bad(format!("{} group ids for {n} samples", groups.len())));
                }
                let mut ids: Vec<u32> = Vec::new();
                for g in groups {
                    if !ids.contains(g) {
                        ids.push(*g);
                    }
                }
                if ids.len() < 2 {
                    return Err(bad(format!(
                        "{} distinct group(s); need at least 2",
                        ids.len()
                    )));
                }
                ids.iter()
                    .map(|id| {
                        let (val, train): (Vec<usize>, Vec<usize>) =
                            (0..n).partition(|&i| groups[i] == *id);
                        Fold { train, val }
                    })
                    .collect()
            }
        };
        if let Some(f) = folds.iter().find(|f| f.train.len() < 2 || f.val.is_empty()) {
            return Err(bad(format!(
                "a fold has {} training and {} validation samples",
                f.train.len(),
                f.val.len()
            )));
        }
        Ok(folds)
    }
}

/// The low-rank route is tried first when the training kernel's numerical rank is at most
/// 1/`LOW_RANK_FRACTION` of its rows (beyond that its O(n·r²) pivoted Cholesky and
/// refinement cost about what the tridiagonal reduction does).
const LOW_RANK_FRACTION: usize = 4;

/// One grid point's (α, b) — in the tridiagonal basis on that route — or None (to be re-solved
/// on the Cholesky route), with H's condition bound.
type Solved = (Option<(DMatrix<f64>, DVector<f64>)>, f64);

/// Validation SSE of one fold for every (γ, λ) at one p, row-major over (γ, λ).
struct FoldOutcome {
    sse: Vec<f64>,
    fallbacks: usize,
    max_condition: f64,
    /// (fold, p) kernels solved on the low-rank route.
    low_rank: usize,
}

fn weights(alpha: &DMatrix<f64>, c: f64) -> DMatrix<f64> {
    let sum = alpha.column_sum();
    let mut w = alpha * c;
    for mut col in w.column_iter_mut() {
        col += &sum;
    }
    w
}

/// The SSE of the predictions in columns `col..col + m` of `pred` (m = the outputs).
fn sse_at(pred: &DMatrix<f64>, col: usize, b: &nalgebra::DVector<f64>, yv: &DMatrix<f64>) -> f64 {
    let mut s = 0.0;
    for t in 0..yv.ncols() {
        for i in 0..yv.nrows() {
            let e = pred[(i, col + t)] + b[t] - yv[(i, t)];
            s += e * e;
        }
    }
    s
}

fn evaluate_fold(
    grid: &Grid,
    p: f64,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    fold: &Fold,
) -> FoldOutcome {
    let (xt, yt, xv, yv) = (
        select_rows(x, &fold.train),
        select_rows(y, &fold.train),
        select_rows(x, &fold.val),
        select_rows(y, &fold.val),
    );
    let m = y.ncols();
    let k_train = kernel::kernel_matrix(p, &xt, &xt);
    let k_val = kernel::kernel_matrix(p, &xv, &xt);
    let points: Vec<(f64, f64)> = grid
        .gamma
        .iter()
        .flat_map(|&g| grid.lambda.iter().map(move |&l| (g, l)))
        .collect();
    let mut out = FoldOutcome {
        sse: vec![0.0; points.len()],
        fallbacks: 0,
        max_condition: 0.0,
        low_rank: 0,
    };
    // The reliable points' weights side by side (m columns each): their validation
    // predictions are one matrix product K_val·W for all points instead of one small product
    // per point. On the tridiagonal route the weights are in its basis, W = Q·W̃ (weights are
    // linear in α, so Q·weights(α̃) = weights(Q·α̃)): one back-transform for all points. (K_val·Q
    // formed first would cost 2·n_val·n² for the back-transform, against 2·(m·points)·n² here:
    // 3× less at the 1210-point grid's 800 validation rows, 13× less for its reverse fold.)
    let mut w_all = DMatrix::<f64>::zeros(fold.train.len(), m * points.len());
    let mut b_all = Vec::with_capacity(points.len());
    let fallback = |k: usize, gamma: f64, lambda: f64, out: &mut FoldOutcome| {
        out.fallbacks += 1;
        out.sse[k] = match solver::solve_cholesky(&k_train, &yt, gamma, lambda) {
            Ok(s) => sse_at(
                &(&k_val * weights(&s.alpha, m as f64 / lambda)),
                0,
                &s.b,
                &yv,
            ),
            Err(_) => f64::INFINITY,
        };
    };
    let max_rank = fold.train.len() / LOW_RANK_FRACTION;
    let (solved, tridiagonal): (Vec<Solved>, _) =
        if let Some(lr) = solver::LowRankKernel::new(&k_train, max_rank) {
            out.low_rank = 1;
            let sols = lr.solve_points(&k_train, &yt, &points);
            let solved = sols
                .into_iter()
                .map(|s| (s.solution.map(|s| (s.alpha, s.b)), s.condition))
                .collect();
            (solved, None)
        } else {
            let ek = solver::TridiagonalKernel::new(&k_train);
            let y_tilde = ek.project(&yt);
            let solved = points
                .iter()
                .map(|&(gamma, lambda)| {
                    let s = ek.solve(&y_tilde, gamma, lambda);
                    (s.reliable.then_some((s.alpha_tilde, s.b)), s.condition)
                })
                .collect();
            (solved, Some(ek))
        };
    for (k, ((sol, condition), &(gamma, lambda))) in solved.into_iter().zip(&points).enumerate() {
        out.max_condition = out.max_condition.max(condition);
        if let Some((alpha, b)) = sol {
            w_all
                .columns_mut(k * m, m)
                .copy_from(&weights(&alpha, m as f64 / lambda));
            b_all.push(Some(b));
        } else {
            fallback(k, gamma, lambda, &mut out);
            b_all.push(None);
        }
    }
    let w_all = match tridiagonal {
        Some(ek) => ek.q_times(&w_all),
        None => w_all,
    };
    let pred_all = solver::matmul(&k_val, &w_all);
    for (k, b) in b_all.iter().enumerate() {
        if let Some(b) = b {
            out.sse[k] = sse_at(&pred_all, k * m, b, &yv);
        }
    }
    out
}

impl GridSearch {
    /// The toolbox grid and the default fold scheme ([`FoldScheme::LeaveOneGroupOut`]).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Uses a custom grid.
    #[must_use]
    pub fn grid(mut self, grid: Grid) -> Self {
        self.grid = Some(grid);
        self
    }

    /// Uses another fold scheme.
    #[must_use]
    pub fn scheme(mut self, scheme: FoldScheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// Standardises the inputs (over all samples) before the search and in the final model.
    #[must_use]
    pub fn standardise_inputs(mut self, on: bool) -> Self {
        self.standardise_inputs = on;
        self
    }

    fn the_grid(&self) -> Grid {
        self.grid.clone().unwrap_or_else(Grid::toolbox)
    }

    /// Runs the search on girdle data (`x` rows [φpo, φaz] rad, `y` rows [φed, φpr] rad).
    /// `groups` holds one trial/motion id per sample (needed by leave-one-group-out).
    /// `progress(done, total)` is called after each (p, fold) unit, from worker threads.
    ///
    /// # Errors
    /// Bad shapes or values (as [`MlsSvrParams::fit`]) or a fold scheme that cannot split the
    /// data ([`Error::InvalidFolds`]).
    pub fn run(
        &self,
        x: &[[f64; 2]],
        y: &[[f64; 2]],
        groups: Option<&[u32]>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<GridSearchResult> {
        self.run_matrix(&rows_to_matrix(x), &rows_to_matrix(y), groups, progress)
    }

    fn prepared_inputs(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        if self.standardise_inputs {
            super::super::Normalisation::fit(x).apply(x)
        } else {
            x.clone()
        }
    }

    /// [`run`](Self::run) for general n×d inputs and n×m outputs.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn run_matrix(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        groups: Option<&[u32]>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<GridSearchResult> {
        check_dims("grid search", x, y)?;
        let grid = self.the_grid();
        let folds = self.scheme.folds(x.nrows(), groups)?;
        let x = self.prepared_inputs(x);
        let total = grid.p.len() * folds.len();
        let done = AtomicUsize::new(0);
        // per p: per (γ, λ) total SSE.
        let per_p: Vec<FoldOutcome> = grid
            .p
            .par_iter()
            .map(|&p| {
                let mut acc = FoldOutcome {
                    sse: vec![0.0; grid.gamma.len() * grid.lambda.len()],
                    fallbacks: 0,
                    max_condition: 0.0,
                    low_rank: 0,
                };
                for fold in &folds {
                    let o = evaluate_fold(&grid, p, &x, y, fold);
                    for (a, e) in acc.sse.iter_mut().zip(&o.sse) {
                        *a += e;
                    }
                    acc.fallbacks += o.fallbacks;
                    acc.low_rank += o.low_rank;
                    acc.max_condition = acc.max_condition.max(o.max_condition);
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                }
                acc
            })
            .collect();
        let n_val: usize = folds.iter().map(|f| f.val.len()).sum();
        let denom = (n_val * y.ncols()) as f64;
        let mut points = Vec::with_capacity(grid.len());
        let mut best: Option<GridPoint> = None;
        for (gi, &gamma) in grid.gamma.iter().enumerate() {
            for (li, &lambda) in grid.lambda.iter().enumerate() {
                for (pi, &p) in grid.p.iter().enumerate() {
                    let mse = per_p[pi].sse[gi * grid.lambda.len() + li] / denom;
                    let pt = GridPoint {
                        gamma,
                        lambda,
                        p,
                        mse,
                    };
                    if best.is_none_or(|b| b.mse > mse) {
                        best = Some(pt);
                    }
                    points.push(pt);
                }
            }
        }
        let best = best.ok_or(Error::InvalidInput {
            field: "grid".into(),
            value: "[]".into(),
            reason: "empty grid".into(),
        })?;
        Ok(GridSearchResult {
            best: MlsSvrParams::default()
                .gamma(best.gamma)
                .lambda(best.lambda)
                .p(best.p)
                .standardise_inputs(self.standardise_inputs),
            best_mse: best.mse,
            points,
            scheme: self.scheme.clone(),
            n_folds: folds.len(),
            n_cholesky_fallbacks: per_p.iter().map(|o| o.fallbacks).sum(),
            n_low_rank: per_p.iter().map(|o| o.low_rank).sum(),
            max_condition: per_p.iter().map(|o| o.max_condition).fold(0.0, f64::max),
        })
    }

    /// Runs the search, then fits the winning point on all samples; the model's provenance
    /// records the CV scheme and score.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn fit(
        &self,
        x: &[[f64; 2]],
        y: &[[f64; 2]],
        groups: Option<&[u32]>,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<(MlsSvrModel, GridSearchResult)> {
        let result = self.run(x, y, groups, progress)?;
        let mut model = result.best.fit(x, y)?;
        model.provenance.cv = Some(CvRecord {
            scheme: result.scheme.clone(),
            n_folds: result.n_folds,
            mse: result.best_mse,
            grid_points: result.points.len(),
        });
        Ok((model, result))
    }

    /// Cross-validated MSE of the given (γ, λ, p) points by the LITERAL route: for each point
    /// and fold, the kernel, the dense (m·n)×(m·n) toolbox system and the prediction are built
    /// from scratch. For tests (agreement with [`run_matrix`](Self::run_matrix)) and benches
    /// (the speed-up); far too slow for real searches.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn evaluate_literal(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        groups: Option<&[u32]>,
        points: &[(f64, f64, f64)],
    ) -> Result<Vec<f64>> {
        check_dims("grid search", x, y)?;
        let folds = self.scheme.folds(x.nrows(), groups)?;
        let x = self.prepared_inputs(x);
        let n_val: usize = folds.iter().map(|f| f.val.len()).sum();
        let m = y.ncols();
        points
            .iter()
            .map(|&(gamma, lambda, p)| {
                let mut total = 0.0;
                for fold in &folds {
                    let (xt, yt, xv, yv) = (
                        select_rows(&x, &fold.train),
                        select_rows(y, &fold.train),
                        select_rows(&x, &fold.val),
                        select_rows(y, &fold.val),
                    );
                    let k = kernel::kernel_matrix(p, &xt, &xt);
                    let s = solver::solve_dense(&k, &yt, gamma, lambda)?;
                    let kv = kernel::kernel_matrix(p, &xv, &xt);
                    total += sse_at(&(&kv * weights(&s.alpha, m as f64 / lambda)), 0, &s.b, &yv);
                }
                Ok(total / (n_val * m) as f64)
            })
            .collect()
    }
}
