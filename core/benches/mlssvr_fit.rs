//! One fit and the grid search, structured vs the literal dense toolbox solve, in one run;
//! prints times and ratios (a plain `main`: these runs take seconds to minutes, one sample each).
//!
//! `cargo bench -p freexo-core --bench mlssvr_fit` (optionally `-- 1000` or `-- 4000` for one size;
//! `-- 4000-full` runs only the full toolbox grid at n = 4000, ≈ 30 min on 2 cores).
//!
//! - fit: `SolverRoute::Cholesky` (two n×n factorisations) vs `SolverRoute::Dense` (the
//!   (2n)×(2n) system of MLSSVRTrain), same (γ, λ, p).
//! - grid at n = 1000: the full toolbox grid (1210 points, shuffled 5-fold, one eigen-
//!   decomposition per (fold, p)); the literal search is timed on a few points and
//!   extrapolated linearly to 1210 points (every literal point costs the same).
//! - grid at n = 4000: one p with all 121 (γ, λ) pairs on a 2-fold leave-one-group-out split
//!   (train 3200 / validate 800, and the reverse); the literal side timed on one point and
//!   extrapolated to 121. The full grid multiplies both sides by the same factor (10 p values,
//!   folds), so the ratio carries over.
//! - `4000-full`: the whole toolbox grid (1210 points) on that 2-fold split; the literal side
//!   timed on one point and extrapolated to 1210.
//! - `script DIR` (run by `scripts/bench_training.py`, which times numpy on the same rows): writes
//!   the data `DIR/data_<n>.csv` (x0, x1, y0, y1, group) for n = 1000, 2000, 4000 and
//!   `DIR/freexo.json` with the times of one fit (γ = 0.5, λ = 2⁻¹⁰, p = 0.5, Cholesky route),
//!   of the decompositions alone (faer's blocked Cholesky, tridiagonal reduction and self-adjoint
//!   eigen solver, and nalgebra's Cholesky and symmetric eigen solver before them, on that fit's
//!   shifted kernel matrix), and of the full toolbox grid at n = 4000 on the 2-fold split.

use std::time::Instant;

use freexo_core::mlssvr::synthetic::{GirdleData, girdle_trials};
use freexo_core::mlssvr::{FoldScheme, Grid, GridSearch, MlsSvr, SolverRoute};
use nalgebra::DMatrix;

fn data(n: usize) -> GirdleData {
    let mut d = girdle_trials(n.div_ceil(500), 500, 60.0, 0.004, 3);
    d.x.truncate(n);
    d.y.truncate(n);
    d.groups.truncate(n);
    d
}

fn matrix(rows: &[[f64; 2]]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), 2, |i, j| rows[i][j])
}

fn secs<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed().as_secs_f64(), r)
}

fn fit(n: usize) {
    let d = data(n);
    let (x, y) = (matrix(&d.x), matrix(&d.y));
    let params = MlsSvr::params().gamma(256.0).lambda(1.0).p(2.0);
    let (ts, _) = secs(|| params.fit_matrix(&x, &y, SolverRoute::Cholesky).unwrap());
    let (tl, _) = secs(|| params.fit_matrix(&x, &y, SolverRoute::Dense).unwrap());
    println!(
        "fit  n={n:5}: structured (2 Cholesky) {ts:8.3} s | literal dense {tl:8.3} s | ratio {:6.1}x",
        tl / ts
    );
}

fn grid_1000() {
    let n = 1000;
    let d = data(n);
    let (x, y) = (matrix(&d.x), matrix(&d.y));
    let gs = GridSearch::new().scheme(FoldScheme::Shuffled { folds: 5, seed: 0 });
    let (ts, res) = secs(|| gs.run_matrix(&x, &y, None, &|_, _| {}).unwrap());
    let pts: Vec<(f64, f64, f64)> = res
        .points
        .iter()
        .step_by(401)
        .map(|p| (p.gamma, p.lambda, p.p))
        .collect();
    let (tl, _) = secs(|| gs.evaluate_literal(&x, &y, None, &pts).unwrap());
    let tl_full = tl / pts.len() as f64 * res.points.len() as f64;
    println!(
        "grid n={n:5}: structured full grid ({} points × 5 folds, {} Cholesky fallbacks) {ts:8.2} s | literal {} points {tl:.2} s → {} points ≈ {tl_full:8.0} s | ratio {:6.0}x",
        res.points.len(),
        res.n_cholesky_fallbacks,
        pts.len(),
        res.points.len(),
        tl_full / ts
    );
}

/// The grid at n = 4000 on a 2-fold split (train 3200 / validate 800, and the reverse): one p
/// value (`full == false`) or the whole toolbox grid.
fn grid_4000(full: bool) {
    let n = 4000;
    let d = data(n);
    let (x, y) = (matrix(&d.x), matrix(&d.y));
    let groups: Vec<u32> = (0..n).map(|i| u32::from(i >= 3200)).collect();
    let toolbox = Grid::toolbox();
    let grid = if full {
        toolbox
    } else {
        Grid::new(toolbox.gamma.clone(), toolbox.lambda.clone(), vec![2.0]).unwrap()
    };
    let gs = GridSearch::new().grid(grid);
    let (ts, res) = secs(|| gs.run_matrix(&x, &y, Some(&groups), &|_, _| {}).unwrap());
    let (tl, _) = secs(|| {
        gs.evaluate_literal(&x, &y, Some(&groups), &[(256.0, 1.0, 2.0)])
            .unwrap()
    });
    let tl_full = tl * res.points.len() as f64;
    println!(
        "grid n={n:5}: structured {}, {} points × 2 folds ({} Cholesky fallbacks) {ts:8.2} s | literal 1 point {tl:.2} s → {} points ≈ {tl_full:8.0} s | ratio {:6.0}x",
        if full { "full toolbox grid" } else { "one p" },
        res.points.len(),
        res.n_cholesky_fallbacks,
        res.points.len(),
        tl_full / ts
    );
}

/// The single fit the script compares with numpy (the issue's `freexo train --gamma 0.5
/// --lambda 2^-10 --p 0.5`).
const SCRIPT_FIT: (f64, f64, f64) = (0.5, 1.0 / 1024.0, 0.5);

/// `script DIR`: data files and freexo's times as JSON (see the module docs).
fn script(dir: &std::path::Path) {
    std::fs::create_dir_all(dir).expect("create the script's folder");
    let mut fits = Vec::new();
    let mut decompositions = Vec::new();
    for n in [1000, 2000, 4000] {
        let d = data(n);
        let mut csv = String::from("x0,x1,y0,y1,group\n");
        for i in 0..n {
            csv += &format!(
                "{:e},{:e},{:e},{:e},{}\n",
                d.x[i][0], d.x[i][1], d.y[i][0], d.y[i][1], d.groups[i]
            );
        }
        std::fs::write(dir.join(format!("data_{n}.csv")), csv).expect("write the data");
        let (x, y) = (matrix(&d.x), matrix(&d.y));
        let (gamma, lambda, p) = SCRIPT_FIT;
        let params = MlsSvr::params().gamma(gamma).lambda(lambda).p(p);
        let (t_fit, model) = secs(|| params.fit_matrix(&x, &y, SolverRoute::Cholesky).unwrap());
        assert_eq!(model.diagnostics().route, SolverRoute::Cholesky);
        fits.push(format!("\"{n}\": {t_fit}"));
        // The decompositions alone, on the fit's first system matrix c·K + g·I.
        let k = freexo_core::mlssvr::kernel::kernel_matrix(p, &x, &x);
        let a = &k * (2.0 / lambda) + DMatrix::identity(n, n) * (1.0 / gamma);
        let fa = faer::Mat::from_fn(n, n, |i, j| a[(i, j)]);
        let (t_llt, _) = secs(|| fa.llt(faer::Side::Lower).unwrap());
        let (t_evd, _) = secs(|| fa.self_adjoint_eigen(faer::Side::Lower).unwrap());
        let (t_na_llt, _) = secs(|| a.clone().cholesky().unwrap());
        let t_na_evd = if n <= 2000 {
            secs(|| nalgebra::SymmetricEigen::new(a.clone())).0
        } else {
            f64::NAN
        };
        let (t_trid, _) = secs(|| nalgebra::linalg::SymmetricTridiagonal::new(a.clone()));
        decompositions.push(format!(
            "\"{n}\": {{\"faer_llt\": {t_llt}, \"faer_eigen\": {t_evd}, \"nalgebra_llt\": {t_na_llt}, \"nalgebra_eigen\": {}, \"nalgebra_tridiagonal\": {t_trid}}}",
            if t_na_evd.is_nan() { "null".to_string() } else { t_na_evd.to_string() }
        ));
    }
    // The full toolbox grid at n = 4000, 2 folds (train 3200 / validate 800 and the reverse).
    let n = 4000;
    let d = data(n);
    let (x, y) = (matrix(&d.x), matrix(&d.y));
    let groups: Vec<u32> = (0..n).map(|i| u32::from(i >= 3200)).collect();
    let gs = GridSearch::new().grid(Grid::toolbox());
    let (t_grid, res) = secs(|| gs.run_matrix(&x, &y, Some(&groups), &|_, _| {}).unwrap());
    let json = format!(
        "{{\"threads\": {}, \"fit\": {{{}}}, \"decompositions\": {{{}}}, \"grid_4000\": {{\"seconds\": {t_grid}, \"points\": {}, \"fallbacks\": {}, \"low_rank\": {}, \"best_mse\": {:e}, \"mse\": [{}]}}}}\n",
        rayon::current_num_threads(),
        fits.join(", "),
        decompositions.join(", "),
        res.points.len(),
        res.n_cholesky_fallbacks,
        res.n_low_rank,
        res.best_mse,
        res.points
            .iter()
            .map(|pt| format!("{:e}", pt.mse))
            .collect::<Vec<_>>()
            .join(", ")
    );
    std::fs::write(dir.join("freexo.json"), json).expect("write freexo.json");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "script") {
        script(std::path::Path::new(args.get(i + 1).expect("script DIR")));
        return;
    }
    if std::env::args().any(|a| a == "4000-full") {
        grid_4000(true);
        return;
    }
    let only: Option<usize> = std::env::args().skip(1).find_map(|a| a.parse().ok());
    println!(
        "MLS-SVR fit / grid benchmark (threads: {})",
        rayon::current_num_threads()
    );
    if only.is_none_or(|n| n == 1000) {
        fit(1000);
        grid_1000();
    }
    if only.is_none_or(|n| n == 4000) {
        fit(4000);
        grid_4000(false);
    }
}
