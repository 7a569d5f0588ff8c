//! MLS-SVR: parameter checks, the three solver routes against each other and the toolbox's
//! KKT conditions, the fast exponential, prediction paths, persistence, grid search
//! (structured vs literal CV, fold schemes), the polynomial baseline and the metrics.

use freexo_core::mlssvr::kernel::{EXP_FAST_MIN, exp_fast};
use freexo_core::mlssvr::persist::MODEL_FORMAT_VERSION;
use freexo_core::mlssvr::synthetic::{girdle_rhythm, girdle_trials};
use freexo_core::mlssvr::{
    FoldScheme, GirdlePredictor, Grid, GridSearch, MlsSvr, MlsSvrModel, SolverRoute,
};
use freexo_core::{Error, PolyBaseline, metrics};
use nalgebra::DMatrix;

fn no_progress(_: usize, _: usize) {}

fn small_data(
    n_trials: usize,
    frames: usize,
    seed: u64,
) -> freexo_core::mlssvr::synthetic::GirdleData {
    girdle_trials(n_trials, frames, 60.0, 0.004, seed)
}

fn to_matrix(rows: &[[f64; 2]]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), 2, |i, j| rows[i][j])
}

/// Agreement required between two exact routes: 1e−8 relative, except at the grid's extreme
/// corner (ε·cond > 1e−7, with the condition bound `((m + m/λ)·n + 1/γ)·γ` of H, ≈ 5e9 at
/// γ = 2¹⁵, λ = 2⁻¹⁰, n = 80) where no double-precision route can promise that; there
/// 100·ε·cond.
fn tolerance(n: usize, m: usize, gamma: f64, lambda: f64) -> f64 {
    let cond = ((m as f64 + m as f64 / lambda) * n as f64 + 1.0 / gamma) * gamma;
    if f64::EPSILON * cond > 1e-7 {
        100.0 * f64::EPSILON * cond
    } else {
        1e-8
    }
}

fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).abs().max() / b.abs().max()
}

#[test]
fn params_check_rejects_nan_nonpositive_and_infinite() {
    for (bad, name) in [
        (MlsSvr::params().gamma(f64::NAN), "gamma"),
        (MlsSvr::params().lambda(0.0), "lambda"),
        (MlsSvr::params().p(-1.0), "p"),
        (MlsSvr::params().gamma(f64::INFINITY), "gamma"),
    ] {
        match bad.check() {
            Err(e @ Error::InvalidHyperParameter { name: n, .. }) => {
                assert_eq!(n, name);
                assert!(e.to_string().contains(name), "{e}");
            }
            other => panic!("expected InvalidHyperParameter for {name}, got {other:?}"),
        }
    }
    assert!(
        MlsSvr::params()
            .gamma(2.0)
            .lambda(0.5)
            .p(3.0)
            .check()
            .is_ok()
    );
    let d = small_data(1, 20, 1);
    assert!(
        MlsSvr::params().p(0.0).fit(&d.x, &d.y).is_err(),
        "fit checks the parameters"
    );
}

#[test]
fn fit_rejects_bad_training_data() {
    let d = small_data(1, 20, 2);
    assert!(matches!(
        MlsSvr::params().fit(&d.x, &d.y[..10]),
        Err(Error::ShapeMismatch { .. })
    ));
    let mut x = d.x.clone();
    x[7][1] = f64::NAN;
    match MlsSvr::params().fit(&x, &d.y) {
        Err(Error::InvalidInput { field, .. }) => assert_eq!(field, "x[7][1]"),
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn exp_fast_matches_std_exp_to_1e15_relative() {
    let mut worst = 0.0f64;
    let n = 200_000;
    for i in 0..=n {
        let x = EXP_FAST_MIN * (i as f64 / n as f64).powi(2);
        let (a, b) = (exp_fast(x), x.exp());
        worst = worst.max(((a - b) / b).abs());
    }
    for i in 0..=1000 {
        let x = i as f64 * 0.7;
        worst = worst.max(((exp_fast(x) - x.exp()) / x.exp()).abs());
    }
    println!("exp_fast worst relative error {worst:e}");
    assert!(worst <= 1e-15, "{worst:e}");
    assert_eq!(exp_fast(0.0), 1.0);
    assert!(exp_fast(-1e6) > 0.0 && exp_fast(-1e6) < 1e-300);
}

/// The kernel matrix (filled column by column) holds exactly `rbf`'s numbers, bit for bit.
#[test]
fn kernel_matrix_is_rbf_bit_for_bit() {
    let a = DMatrix::from_fn(7, 3, |i, j| ((i * 3 + j) as f64 * 0.37).sin());
    let b = DMatrix::from_fn(5, 3, |i, j| ((i * 5 + j) as f64 * 0.91).cos());
    let k = freexo_core::mlssvr::kernel::kernel_matrix(0.8, &a, &b);
    for i in 0..7 {
        for j in 0..5 {
            let (ai, bj): (Vec<f64>, Vec<f64>) = (
                a.row(i).iter().copied().collect(),
                b.row(j).iter().copied().collect(),
            );
            let r = freexo_core::mlssvr::kernel::rbf(0.8, &ai, &bj);
            assert_eq!(k[(i, j)].to_bits(), r.to_bits(), "({i}, {j})");
        }
    }
}

/// The structured routes (Cholesky, eigen) reproduce the literal dense toolbox solve.
#[test]
fn structured_routes_match_literal_dense_solve() {
    let d = small_data(2, 40, 3);
    let (x, y) = (to_matrix(&d.x), to_matrix(&d.y));
    // m = 3 outputs as well: a third output, nonlinear in the inputs.
    let y3 = DMatrix::from_fn(x.nrows(), 3, |i, t| {
        if t < 2 {
            y[(i, t)]
        } else {
            (x[(i, 0)] * x[(i, 1)]).cos() * 0.1
        }
    });
    let xq = to_matrix(&small_data(1, 30, 99).x);
    let points = [
        (1.0, 1.0, 1.0),
        (2f64.powi(10), 2f64.powi(-6), 2.0),
        (2f64.powi(-5), 2f64.powi(8), 2f64.powi(-9)),
        (64.0, 0.25, 8.0),
        (2f64.powi(15), 2f64.powi(-10), 8.0),
    ];
    // Every point but the extreme corner is held to 1e−8.
    assert!(
        points[..4]
            .iter()
            .all(|&(g, l, _)| tolerance(x.nrows(), 3, g, l) == 1e-8)
    );
    for (gamma, lambda, p) in points {
        for yy in [&y, &y3] {
            let params = MlsSvr::params().gamma(gamma).lambda(lambda).p(p);
            let dense = params.fit_matrix(&x, yy, SolverRoute::Dense).unwrap();
            let pd = dense.predict(&xq).unwrap();
            for route in [SolverRoute::Cholesky, SolverRoute::Eigen] {
                let m = params.fit_matrix(&x, yy, route).unwrap();
                let e = rel_diff(&m.predict(&xq).unwrap(), &pd);
                let tol = tolerance(x.nrows(), yy.ncols(), gamma, lambda);
                println!(
                    "{route:?} γ={gamma} λ={lambda} p={p} m={}: rel diff {e:.2e} (tolerance {tol:.1e})",
                    yy.ncols()
                );
                assert!(
                    e <= tol,
                    "{route:?} γ={gamma} λ={lambda} p={p} m={}: {e:e}",
                    yy.ncols()
                );
            }
            // Toolbox KKT: Pᵀα = 0, i.e. every output's α sums to zero.
            for t in 0..yy.ncols() {
                let s: f64 = dense.alpha().column(t).sum();
                assert!(
                    s.abs() <= 1e-8 * dense.alpha().column(t).abs().sum(),
                    "Σα_{t} = {s:e}"
                );
            }
            assert!(dense.diagnostics().condition_estimate >= 1.0);
        }
    }
}

/// `predict`, `predict_into`, `predict_girdle` are one path, and equal the toolbox's
/// `MLSSVRPredict` formula evaluated naively with `f64::exp`.
#[test]
fn prediction_paths_agree_with_toolbox_formula() {
    let d = small_data(3, 50, 4);
    let (gamma, lambda, p) = (64.0, 0.25, 2.0);
    let model = MlsSvr::params()
        .gamma(gamma)
        .lambda(lambda)
        .p(p)
        .fit(&d.x, &d.y)
        .unwrap();
    let q = small_data(1, 40, 5).x;
    let batch = model.predict(&to_matrix(&q)).unwrap();
    let (alpha, b, sv) = (model.alpha(), model.bias(), model.support_vectors());
    let m = 2.0;
    for (i, xq) in q.iter().enumerate() {
        let mut out = [0.0; 2];
        model.predict_into(xq, &mut out).unwrap();
        let g = model.predict_girdle(*xq).unwrap();
        let mut naive = [b[0], b[1]];
        for j in 0..sv.nrows() {
            let k = (-p * ((xq[0] - sv[(j, 0)]).powi(2) + (xq[1] - sv[(j, 1)]).powi(2))).exp();
            let sum = alpha[(j, 0)] + alpha[(j, 1)];
            for t in 0..2 {
                naive[t] += k * (sum + m / lambda * alpha[(j, t)]);
            }
        }
        for t in 0..2 {
            assert_eq!(out[t].to_bits(), batch[(i, t)].to_bits());
            assert_eq!(out[t].to_bits(), g[t].to_bits());
            assert!(
                (out[t] - naive[t]).abs() <= 1e-12 * naive[t].abs().max(1e-3),
                "{} vs {}",
                out[t],
                naive[t]
            );
        }
    }
    let mut out = [0.0; 2];
    model.predict_into(&[f64::NAN, 0.3], &mut out).unwrap();
    assert!(
        out.iter().all(|v| v.is_nan()),
        "missing input stays missing"
    );
    assert!(matches!(
        model.predict_into(&[0.1], &mut out),
        Err(Error::ShapeMismatch { .. })
    ));
}

#[test]
fn model_fits_the_rhythm_and_standardisation_round_trips() {
    let d = small_data(4, 120, 6);
    let test = small_data(2, 120, 7);
    for standardise in [false, true] {
        let model = MlsSvr::params()
            .gamma(256.0)
            .lambda(1.0)
            .p(if standardise { 0.5 } else { 2.0 })
            .standardise_inputs(standardise)
            .fit(&d.x, &d.y)
            .unwrap();
        let truth: Vec<[f64; 2]> = test.x.iter().map(|x| girdle_rhythm(*x)).collect();
        let pred = model.predict_girdle_batch(&test.x).unwrap();
        let s = metrics::score_outputs(&truth, &pred).unwrap();
        println!(
            "standardise={standardise}: RMSE {:.4} {:.4} rad",
            s[0].rmse, s[1].rmse
        );
        assert!(s[0].rmse < 0.03 && s[1].rmse < 0.03, "{s:?}");
        assert!(
            model.provenance.training_r2.iter().all(|r| *r > 0.9),
            "{:?}",
            model.provenance.training_r2
        );
        assert_eq!(model.normalisation().is_some(), standardise);
        let back = MlsSvrModel::from_json_str(&model.to_json_string().unwrap()).unwrap();
        let p2 = back.predict_girdle_batch(&test.x).unwrap();
        for (a, b) in pred.iter().zip(&p2) {
            for t in 0..2 {
                assert!((a[t] - b[t]).abs() <= 1e-13 * a[t].abs().max(1e-3));
            }
        }
    }
}

#[test]
fn persistence_keeps_metadata_and_rejects_bad_documents() {
    let d = small_data(2, 30, 8);
    let mut model = MlsSvr::params()
        .gamma(32.0)
        .lambda(2.0)
        .p(1.0)
        .fit(&d.x, &d.y)
        .unwrap();
    model.provenance.training_files = vec!["s01/drinking.c3d".into()];
    model.provenance.date = "2026-12-13".into();
    model.provenance.subsample_cap = Some(7200);
    let json = model.to_json_string().unwrap();
    let back = MlsSvrModel::from_json_str(&json).unwrap();
    assert_eq!(back.provenance, model.provenance);
    assert_eq!(back.params(), model.params());
    assert_eq!(back.inputs()[0].name, "phi_po");
    assert_eq!(back.outputs()[1].unit, "rad");
    assert_eq!(back.n_support_vectors(), 60);

    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["version"] = serde_json::json!(MODEL_FORMAT_VERSION + 1);
    assert!(matches!(
        MlsSvrModel::from_json_str(&v.to_string()),
        Err(Error::UnsupportedModelVersion {
            found: 2,
            supported: 1
        })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["alpha"].as_array_mut().unwrap().pop();
    assert!(matches!(
        MlsSvrModel::from_json_str(&v.to_string()),
        Err(Error::ShapeMismatch { .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["support_vectors"][3] = serde_json::json!([0.1, 0.2, 0.3]);
    match MlsSvrModel::from_json_str(&v.to_string()) {
        Err(Error::ShapeMismatch { field, .. }) => assert_eq!(field, "support_vectors[3]"),
        other => panic!("{other:?}"),
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["b"] = serde_json::json!([0.1]);
    assert!(matches!(
        MlsSvrModel::from_json_str(&v.to_string()),
        Err(Error::ShapeMismatch { .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["hyper_parameters"]["p"] = serde_json::json!(-1.0);
    assert!(matches!(
        MlsSvrModel::from_json_str(&v.to_string()),
        Err(Error::InvalidHyperParameter { name: "p", .. })
    ));
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["format"] = serde_json::json!("something-else");
    assert!(matches!(
        MlsSvrModel::from_json_str(&v.to_string()),
        Err(Error::ModelFormat { .. })
    ));
    assert!(matches!(
        MlsSvrModel::from_json_str("{not json"),
        Err(Error::ModelFormat { .. })
    ));
}

/// The structured grid search (one low-rank preconditioner or tridiagonal reduction per
/// (fold, p)) gives the same CV MSE as the literal per-point dense solves, for every fold
/// scheme, and picks the first strict minimum.
#[test]
fn grid_cv_matches_literal_and_picks_first_strict_minimum() {
    let d = small_data(3, 25, 9);
    let (x, y) = (to_matrix(&d.x), to_matrix(&d.y));
    let grid = Grid::new(
        vec![2f64.powi(-5), 1.0, 2f64.powi(9), 2f64.powi(15)],
        vec![2f64.powi(-10), 1.0, 2f64.powi(10)],
        vec![2f64.powi(-7), 0.5, 8.0],
    )
    .unwrap();
    for scheme in [
        FoldScheme::Shuffled { folds: 5, seed: 7 },
        FoldScheme::LeaveOneGroupOut,
        FoldScheme::TimeBlocks { folds: 4 },
    ] {
        let gs = GridSearch::new().grid(grid.clone()).scheme(scheme.clone());
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let res = gs
            .run_matrix(&x, &y, Some(&d.groups), &|done, total| {
                assert!(done <= total);
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            })
            .unwrap();
        assert_eq!(calls.into_inner(), grid.p.len() * res.n_folds);
        // Both grid routes run here (the smooth kernel's rank is below a quarter of the rows,
        // the sharp ones' is not), and both must match the literal solves.
        assert!(
            res.n_low_rank > 0 && res.n_low_rank < grid.p.len() * res.n_folds,
            "{scheme}: {} low-rank kernels",
            res.n_low_rank
        );
        assert_eq!(res.points.len(), grid.len());
        let pts: Vec<(f64, f64, f64)> = res
            .points
            .iter()
            .map(|p| (p.gamma, p.lambda, p.p))
            .collect();
        let literal = gs.evaluate_literal(&x, &y, Some(&d.groups), &pts).unwrap();
        for (pt, lit) in res.points.iter().zip(&literal) {
            let tol = tolerance(x.nrows(), 2, pt.gamma, pt.lambda);
            assert!(
                (pt.mse - lit).abs() <= tol * lit,
                "{scheme}: {pt:?} literal {lit:e}"
            );
        }
        let first_min = res
            .points
            .iter()
            .fold(None::<&freexo_core::mlssvr::GridPoint>, |b, p| match b {
                Some(b) if b.mse <= p.mse => Some(b),
                _ => Some(p),
            })
            .unwrap();
        assert_eq!(
            (res.best.gamma, res.best.lambda, res.best.p),
            (first_min.gamma, first_min.lambda, first_min.p)
        );
        assert_eq!(res.scheme, scheme);
    }
    assert!(matches!(
        GridSearch::new()
            .grid(grid.clone())
            .run_matrix(&x, &y, None, &no_progress),
        Err(Error::InvalidFolds { .. })
    ));
    assert!(matches!(
        GridSearch::new()
            .grid(grid)
            .run_matrix(&x, &y, Some(&vec![0; x.nrows()]), &no_progress),
        Err(Error::InvalidFolds { .. })
    ));
    assert!(Grid::new(vec![1.0], vec![f64::NAN], vec![1.0]).is_err());
    // A corner far beyond the toolbox grid (γ = 1e14: condition ≈ 1e17) takes the Cholesky
    // fallback and still yields a finite score; the ordinary points do not.
    let extreme = Grid::new(vec![1.0, 1e14], vec![1.0], vec![0.5]).unwrap();
    let res = GridSearch::new()
        .grid(extreme)
        .scheme(FoldScheme::TimeBlocks { folds: 3 })
        .run_matrix(&x, &y, None, &no_progress)
        .unwrap();
    assert_eq!(
        res.n_cholesky_fallbacks, 3,
        "one per fold, for the γ = 1e14 point only"
    );
    assert!(
        res.max_condition > 1e16 && res.points.iter().all(|p| p.mse.is_finite()),
        "{res:?}"
    );
}

/// On time-correlated 60 Hz trials, the toolbox's shuffled folds leak (neighbouring frames in
/// train and validation) and choose a sharper kernel than leave-one-trial-out.
#[test]
fn shuffled_folds_pick_sharper_kernel_than_grouped_folds() {
    let d = girdle_trials(6, 90, 60.0, 0.004, 11);
    let grid = Grid::new(
        vec![2f64.powi(5), 2f64.powi(11)],
        vec![2f64.powi(-2), 2f64.powi(4)],
        Grid::toolbox().p,
    )
    .unwrap();
    let (shuffled_model, shuffled) = GridSearch::new()
        .grid(grid.clone())
        .scheme(FoldScheme::Shuffled { folds: 5, seed: 0 })
        .fit(&d.x, &d.y, Some(&d.groups), &no_progress)
        .unwrap();
    let (grouped_model, grouped) = GridSearch::new()
        .grid(grid)
        .fit(&d.x, &d.y, Some(&d.groups), &no_progress)
        .unwrap();
    println!(
        "shuffled: p = {} (CV MSE {:.3e}); leave-one-trial-out: p = {} (CV MSE {:.3e})",
        shuffled.best.p, shuffled.best_mse, grouped.best.p, grouped.best_mse
    );
    assert!(
        shuffled.best.p > grouped.best.p,
        "shuffled p {} vs grouped p {}",
        shuffled.best.p,
        grouped.best.p
    );
    assert!(
        shuffled.best_mse < grouped.best_mse,
        "the leak shows as an optimistic score"
    );
    // The scheme is recorded in the model and survives persistence.
    let back = MlsSvrModel::from_json_str(&grouped_model.to_json_string().unwrap()).unwrap();
    let cv = back.provenance.cv.unwrap();
    assert_eq!(cv.scheme, FoldScheme::LeaveOneGroupOut);
    assert_eq!(cv.n_folds, 6);
    assert_eq!(
        shuffled_model.provenance.cv.unwrap().scheme,
        FoldScheme::Shuffled { folds: 5, seed: 0 }
    );
}

#[test]
fn toolbox_grid_has_the_gridmlssvr_values() {
    let g = Grid::toolbox();
    assert_eq!((g.gamma.len(), g.lambda.len(), g.p.len()), (11, 11, 10));
    assert_eq!((g.gamma[0], g.gamma[10]), (2f64.powi(-5), 2f64.powi(15)));
    assert_eq!((g.lambda[0], g.lambda[10]), (2f64.powi(-10), 2f64.powi(10)));
    assert_eq!((g.p[0], g.p[9]), (2f64.powi(-15), 8.0));
}

#[test]
fn poly_baseline_refit_recovers_coefficients_and_round_trips() {
    let paper = PolyBaseline::paper();
    // Eq. 19 at ε = 1 rad: 4.33e-3 − 6.86e-2 + 0.062 + 0.05.
    let at1 = paper.predict_girdle([1.0, 0.0]).unwrap();
    assert!((at1[0] - (4.33e-3 - 6.86e-2 + 0.062 + 0.05)).abs() < 1e-15);
    let x: Vec<[f64; 2]> = (0..200)
        .map(|i| [0.1 + 2.5 * i as f64 / 199.0, (i as f64).sin()])
        .collect();
    let y = paper.predict_girdle_batch(&x).unwrap();
    let fit = PolyBaseline::fit(&x, &y).unwrap();
    for (a, b) in fit
        .ed
        .iter()
        .zip(&paper.ed)
        .chain(fit.pr.iter().zip(&paper.pr))
    {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    let back = PolyBaseline::from_json_str(&fit.to_json_string().unwrap()).unwrap();
    assert_eq!(back, fit);
    let mut v: serde_json::Value = serde_json::from_str(&fit.to_json_string().unwrap()).unwrap();
    v["version"] = serde_json::json!(9);
    assert!(matches!(
        PolyBaseline::from_json_str(&v.to_string()),
        Err(Error::UnsupportedModelVersion { found: 9, .. })
    ));
    assert!(PolyBaseline::fit(&x[..4], &y[..4]).is_err());
    // Both models behind the shared trait.
    let d = small_data(3, 60, 12);
    let models: Vec<Box<dyn GirdlePredictor>> = vec![
        Box::new(PolyBaseline::fit(&d.x, &d.y).unwrap()),
        Box::new(
            MlsSvr::params()
                .gamma(128.0)
                .p(2.0)
                .fit(&d.x, &d.y)
                .unwrap(),
        ),
    ];
    for m in &models {
        let s = metrics::score_outputs(&d.y, &m.predict_girdle_batch(&d.x).unwrap()).unwrap();
        assert!(s[0].r2 > 0.5, "{s:?}");
    }
}

#[test]
fn metrics_r2_is_coefficient_of_determination_and_nan_aware() {
    let truth: Vec<f64> = (0..100).map(|i| (i as f64 * 0.1).sin()).collect();
    let biased: Vec<f64> = truth.iter().map(|v| v + 0.1).collect();
    let s = metrics::score(&truth, &biased).unwrap();
    // corrcoef² would be exactly 1 here; 1 − SSE/SST is not.
    let mean = truth.iter().sum::<f64>() / 100.0;
    let sst: f64 = truth.iter().map(|v| (v - mean).powi(2)).sum();
    assert!((s.r2 - (1.0 - 100.0 * 0.01 / sst)).abs() < 1e-12);
    assert!(s.r2 < 0.99);
    assert!((s.rmse - 0.1).abs() < 1e-12 && (s.max_abs_error - 0.1).abs() < 1e-12);
    let mut with_gaps = biased.clone();
    with_gaps[3] = f64::NAN;
    with_gaps[50] = f64::INFINITY;
    let mut truth_gaps = truth.clone();
    truth_gaps[10] = f64::NAN;
    let g = metrics::score(&truth_gaps, &with_gaps).unwrap();
    assert_eq!((g.n_used, g.n_dropped), (97, 3));
    assert!(g.r2.is_finite());
    assert!(metrics::score(&truth, &truth[..5]).is_err());
    assert!(
        metrics::score(&[1.0, 1.0], &[1.0, 1.0])
            .unwrap()
            .r2
            .is_nan(),
        "SST = 0"
    );
}
