//! `freexo train` and `freexo evaluate` on generated angles files: exit codes, schemas,
//! numbers in range, scores equal to a direct computation, clear errors on bad inputs.

use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use freexo_pipeline::experiment::frames::{EvaluateSummary, PredictionFrames};
use freexo_pipeline::experiment::io::{Table, write_parquet};
use freexo_pipeline::schema::predictions_schema;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

/// A smooth girdle rhythm of the humerus angles plus a small per-motion offset (rad).
fn rhythm(po: f64, az: f64, motion: usize) -> [f64; 2] {
    [
        0.05 + 0.12 * po - 0.03 * po * po + 0.02 * az.sin() + 0.005 * motion as f64,
        -0.12 + 0.04 * po + 0.03 * (az - 0.8).cos() - 0.004 * motion as f64,
    ]
}

/// Writes one angles trial: 20 s at 60 Hz, deterministic pseudo-noise; `drop` omits a column.
fn write_angles(path: &Path, motion: usize, session: usize, drop: Option<&str>, n: usize) {
    let mut theta_b: Vec<Vec<f64>> = vec![Vec::new(); 7];
    let mut cols: Vec<(&str, Vec<f64>)> = ["phi_po", "phi_az", "phi_ed", "phi_pr"]
        .iter()
        .map(|c| (*c, Vec::new()))
        .collect();
    for i in 0..n {
        let t = i as f64 / 60.0;
        let w = 0.5 + 0.15 * motion as f64 + 0.03 * session as f64;
        let po = 0.6 + 0.4 * (w * t).sin() + 0.1 * motion as f64;
        let az = 0.6 + 0.5 * (0.7 * w * t).cos();
        let noise = 0.002 * ((i * 7919 + session * 31) % 97) as f64 / 97.0;
        let g = rhythm(po, az, motion);
        cols[0].1.push(po);
        cols[1].1.push(az);
        cols[2].1.push(g[0] + noise);
        cols[3].1.push(g[1] - noise);
        // Baseline joint angles: θb1 = φed, θb2 = φpr, a smooth arm motion within the limits.
        let arm = [
            0.3 + 0.4 * (w * t).sin(),
            0.5 + 0.3 * (0.7 * w * t).cos(),
            0.2 * (0.5 * w * t).sin(),
            1.0 + 0.4 * (w * t).sin(),
            0.3 * (0.9 * w * t).cos(),
        ];
        for (k, v) in [g[0] + noise, g[1] - noise]
            .into_iter()
            .chain(arm)
            .enumerate()
        {
            theta_b[k].push(v);
        }
    }
    let mut fields = vec![
        Field::new("frame", DataType::Int64, false),
        Field::new("time_s", DataType::Float64, false),
    ];
    let mut arrays: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from_iter_values(0..n as i64)),
        Arc::new(Float64Array::from_iter_values(
            (0..n).map(|i| i as f64 / 60.0),
        )),
    ];
    for (name, v) in cols {
        if Some(name) == drop {
            continue;
        }
        fields.push(Field::new(name, DataType::Float64, true));
        arrays.push(Arc::new(Float64Array::from(v)));
    }
    for (k, v) in theta_b.into_iter().enumerate() {
        fields.push(Field::new(
            format!("theta_b{}", k + 1),
            DataType::Float64,
            true,
        ));
        arrays.push(Arc::new(Float64Array::from(v)));
    }
    let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).unwrap();
    write_parquet(path, &batch).unwrap();
}

const MOTIONS: [&str; 4] = ["clean_table", "reach_to_mouth", "arm_cycling", "touch_head"];

fn dataset(dir: &Path) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let mut s = [Vec::new(), Vec::new()];
    for (session, files) in s.iter_mut().enumerate() {
        for (m, name) in MOTIONS.iter().enumerate() {
            let p = dir.join(format!("s{}_{name}.angles.parquet", session + 1));
            write_angles(&p, m, session, None, 1200);
            files.push(p);
        }
    }
    let [a, b] = s;
    (a, b)
}

fn freexo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_freexo"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `freexo train -o MODEL OPTIONS… INPUTS…`.
fn train(model: &Path, options: &[&str], inputs: &[impl AsRef<Path>]) -> Output {
    let mut args = vec!["train", "-o", s(model)];
    args.extend(options);
    args.extend(inputs.iter().map(|p| s(p.as_ref())));
    freexo(&args)
}

/// Fixed hyper-parameters (`--gamma --lambda --p`), no search: the quickest training.
const FIXED: [&str; 6] = ["--gamma", "10", "--lambda", "1", "--p", "1"];

/// A small grid search on at most 400 samples, touch head left to the polynomial.
fn train_small(model: &Path, inputs: &[PathBuf]) -> Output {
    let options = [
        "--max-samples",
        "400",
        "--motions",
        "clean_table,reach_to_mouth,arm_cycling",
        "--poly-motions",
        "touch_head",
        "--grid-gamma",
        "1,64,1024",
        "--grid-lambda",
        "0.25,4",
        "--grid-p",
        "0.5,2,8",
    ];
    train(model, &options, inputs)
}

/// `freexo train` at fixed hyper-parameters (γ 1024, λ 0.25, p 2; no grid search), at most
/// 300 samples.
fn train_fixed(model: &Path, inputs: &[impl AsRef<Path>]) -> Output {
    let options = [
        "--gamma",
        "1024",
        "--lambda",
        "0.25",
        "--p",
        "2",
        "--max-samples",
        "300",
    ];
    train(model, &options, inputs)
}

/// In `dir`: the dataset, a model trained on session 1's clean table and reach to mouth
/// ([`train_fixed`]; φpo up to ≈ 1.1 rad), and a session-2 touch-head trial of `frames`
/// frames that leaves the model's box (φpo up to ≈ 1.3 rad). Returns (model, trial) paths.
fn model_and_touch_head(dir: &Path, frames: usize) -> (PathBuf, PathBuf) {
    let (s1, _) = dataset(dir);
    let model = dir.join("model.json");
    assert_ok(&train_fixed(&model, &[&s1[0], &s1[1]]));
    let trial = dir.join("s2_touch_head.angles.parquet");
    write_angles(&trial, 3, 1, None, frames);
    (model, trial)
}

/// Asserts that the command succeeded, showing its stderr when not.
fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn train_then_evaluate_scores_match_a_direct_computation() {
    let dir = tempfile::tempdir().unwrap();
    let (s1, s2) = dataset(dir.path());
    let model = dir.path().join("model.json");
    let out = train_small(&model, &s1);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_ok(&out);
    assert!(
        stdout.contains("γ = ") && stdout.contains("CV (leave_one_group_out"),
        "{stdout}"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(doc["format"], "freexo-girdle-model");
    assert_eq!(doc["mlssvr"]["format"], "freexo-mlssvr");
    assert_eq!(doc["training"]["selection"], "grid");
    assert_eq!(doc["training"]["grid_points"], 18);
    assert_eq!(doc["training"]["poly_motions"][0], "touch_head");
    let n_used = doc["training"]["n_used"].as_u64().unwrap();
    assert!(
        (300..=400).contains(&n_used),
        "subsampled to the cap: {n_used}"
    );
    let r2 = doc["training"]["training_r2_mlssvr"][0].as_f64().unwrap();
    assert!(r2 > 0.9 && r2 <= 1.0, "training R² φed {r2}");

    let out_dir = dir.path().join("eval");
    let mut args = vec!["evaluate", "--model", s(&model), "-o", s(&out_dir)];
    args.extend(s2.iter().map(|p| s(p)));
    let out = freexo(&args);
    assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Girdle prediction per motion") && text.contains("touch_head"));

    let summary: EvaluateSummary =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("evaluate.json")).unwrap())
            .unwrap();
    assert_eq!(summary.filter_hz, Some(15.0));
    assert_eq!(summary.trials.len(), 8, "4 trials × 2 models");
    assert_eq!(summary.motions.len(), 8);
    for f in &summary.prediction_files {
        let t = Table::read(&out_dir.join(f)).unwrap();
        assert_eq!(t.schema.fields(), predictions_schema().fields(), "{f}");
        let p = PredictionFrames::from_table(&t).unwrap();
        // Direct computation of R² = 1 − SSE/SST and RMSE from the written predictions.
        let direct = |truth: &[f64], pred: &[f64]| {
            let n = truth.len() as f64;
            let mean = truth.iter().sum::<f64>() / n;
            let sse: f64 = truth.iter().zip(pred).map(|(t, p)| (t - p).powi(2)).sum();
            let sst: f64 = truth.iter().map(|t| (t - mean).powi(2)).sum();
            (1.0 - sse / sst, (sse / n).sqrt())
        };
        for model in ["mls_svr", "polynomial"] {
            let row = summary
                .trials
                .iter()
                .find(|r| r.trial.as_deref() == Some(&p.trial) && r.model == model)
                .unwrap();
            let (ped, ppr) = if model == "mls_svr" {
                (&p.mls_ed, &p.mls_pr)
            } else {
                (&p.poly_ed, &p.poly_pr)
            };
            let (r2, rmse) = direct(&p.phi_ed, ped);
            assert!(
                (row.phi_ed.r2 - r2).abs() < 1e-12,
                "{model} R² {} vs {r2}",
                row.phi_ed.r2
            );
            assert!((row.phi_ed.rmse_rad - rmse).abs() < 1e-12);
            let (r2, rmse) = direct(&p.phi_pr, ppr);
            assert!((row.phi_pr.r2 - r2).abs() < 1e-12);
            assert!((row.phi_pr.rmse_rad - rmse).abs() < 1e-12);
            assert_eq!(row.phi_ed.n, 1200);
        }
    }
    // The rhythm is learnable: the MLS-SVR predicts the trained motions well.
    let clean = summary
        .motions
        .iter()
        .find(|r| r.motion == "clean_table" && r.model == "mls_svr")
        .unwrap();
    assert!(
        clean.phi_ed.r2 > 0.8,
        "R² φed clean table {}",
        clean.phi_ed.r2
    );
    assert!(
        clean.phi_ed.rmse_rad < 0.02,
        "RMSE {}",
        clean.phi_ed.rmse_rad
    );

    // --no-filter scores the raw predictions: different numbers, recorded as off.
    let json = dir.path().join("raw.json");
    let mut args = vec![
        "evaluate",
        "--model",
        s(&model),
        "--no-filter",
        "--json",
        s(&json),
    ];
    args.push(s(&s2[0]));
    let out = freexo(&args);
    assert!(out.status.success());
    let raw: EvaluateSummary =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(raw.filter_hz, None);
    assert_ne!(
        raw.trials[0].phi_ed.rmse_rad,
        summary.trials[0].phi_ed.rmse_rad
    );
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("s1_clean_table.angles.parquet");
    write_angles(&missing, 0, 0, Some("phi_az"), 200);
    let model = dir.path().join("m.json");
    let out = train(&model, &FIXED, &[&missing]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("s1_clean_table.angles.parquet") && err.contains("phi_az"),
        "{err}"
    );
    assert!(!model.exists(), "no partial model file");

    let empty = dir.path().join("s1_touch_head.angles.parquet");
    write_angles(&empty, 3, 0, None, 0);
    let out = train(&model, &FIXED, &[&empty]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no frames") && err.contains("s1_touch_head"),
        "{err}"
    );

    // A good model, then the same file with another version.
    let good = dir.path().join("s1_reach_to_mouth.angles.parquet");
    write_angles(&good, 1, 0, None, 300);
    let out = train(&model, &FIXED, &[&good]);
    assert_ok(&out);
    let text = std::fs::read_to_string(&model).unwrap();
    let v2 = dir.path().join("v2.json");
    std::fs::write(&v2, text.replacen("\"version\": 1", "\"version\": 2", 1)).unwrap();
    let out = freexo(&["evaluate", "--model", s(&v2), s(&good)]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("v2.json") && err.contains("version") && err.contains('2'),
        "{err}"
    );

    // Invalid hyper-parameter: a usage error naming the value.
    let out = train(
        &model,
        &["--gamma", "-1", "--lambda", "1", "--p", "1"],
        &[&good],
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("-1"));
}

#[test]
fn demo_completes_on_a_reduced_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    dataset(&data);
    // A calibration trial is neither trained on nor evaluated.
    write_angles(&data.join("s2_calibration.angles.parquet"), 2, 1, None, 600);
    let out = dir.path().join("demo");
    let st = freexo(&["demo", "--data", s(&data), "-o", s(&out), "--quick"]);
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        st.status.success(),
        "{}\n{text}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(
        text.contains("Girdle prediction per motion") && text.contains("0.952 / 0.592 / 0.621")
    );
    assert!(text.contains("demo took"), "{text}");
    for f in [
        "model.json",
        "evaluate/evaluate.json",
        "report/index.html",
        "report/fig9_scores.png",
        "report/fig10_touch_head.svg",
        "s2_touch_head.mcap",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let summary: EvaluateSummary =
        serde_json::from_str(&std::fs::read_to_string(out.join("evaluate/evaluate.json")).unwrap())
            .unwrap();
    assert_eq!(summary.trials.len(), 8, "session 2: 4 trials × 2 models");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("model.json")).unwrap()).unwrap();
    assert_eq!(doc["training"]["poly_motions"][0], "touch_head");
    assert_eq!(doc["training"]["motions"].as_array().unwrap().len(), 3);
    for f in doc["training"]["files"].as_array().unwrap() {
        assert!(
            f.as_str().unwrap().contains("s1_"),
            "trained on session 1 only: {f}"
        );
    }
}

#[test]
fn ik_ctppg_tracks_the_girdle_targets_and_jik_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let (model, trial) = model_and_touch_head(dir.path(), 240);
    let ik_dir = dir.path().join("ik");
    let out = freexo(&["ik", "--model", s(&model), "-o", s(&ik_dir), s(&trial)]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_ok(&out);
    assert!(
        text.contains("Table 2") && text.contains("ctppg") && text.contains("jik"),
        "{text}"
    );
    let t = Table::read(&ik_dir.join("s2_touch_head.ik.parquet")).unwrap();
    assert_eq!(
        t.schema.fields(),
        freexo_pipeline::schema::ik_schema().fields()
    );
    assert_eq!(t.n_rows(), 480, "240 frames × 2 solvers");
    let summary: freexo_pipeline::experiment::frames::IkSummary =
        serde_json::from_str(&std::fs::read_to_string(ik_dir.join("ik.json")).unwrap()).unwrap();
    let row = |solver: &str| {
        summary
            .rows
            .iter()
            .find(|r| r.solver == solver)
            .unwrap()
            .clone()
    };
    let (c, j) = (row("ctppg"), row("jik"));
    assert_eq!(c.n_frames, 240);
    // CTPPG-IK meets the paper's 3.5e-3 rad girdle tolerance on (almost) every frame; J-IK,
    // which ignores the girdle targets, misses them by far more.
    let runs = freexo_pipeline::experiment::frames::IkFrames::from_table(&t).unwrap();
    let ct = runs.iter().find(|r| r.solver == "ctppg").unwrap();
    let within = ct
        .e_theta
        .iter()
        .filter(|e| e[0] <= 3.6e-3 && e[1] <= 3.6e-3)
        .count();
    assert!(
        within as f64 >= 0.95 * 240.0,
        "CTPPG within tolerance on {within}/240 frames"
    );
    assert!(
        j.max_e_theta1_rad.max(j.max_e_theta2_rad)
            > 10.0 * c.max_e_theta1_rad.max(c.max_e_theta2_rad).min(3.5e-3),
        "J-IK {:?} vs CTPPG {:?}",
        (j.max_e_theta1_rad, j.max_e_theta2_rad),
        (c.max_e_theta1_rad, c.max_e_theta2_rad)
    );
    assert!(
        c.max_e_omega_rad < 1e-3,
        "orientation first: {}",
        c.max_e_omega_rad
    );
    assert!(c.iterations_median >= 1.0 && c.iterations_p99 <= 50.0);
}

#[test]
fn ik_tick_interpolation_follows_fmpy_and_holds_gaps() {
    use freexo_pipeline::experiment::ik_run::{interpolate_at, tick_times};
    let time_s = [0.0, 1.0 / 60.0, 2.0 / 60.0];
    let row = |v: f64| Some([v, 2.0 * v, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let rows = [row(0.0), row(0.6), None];
    let ticks = tick_times(&time_s);
    assert_eq!(ticks.len(), 34, "0 … 33 ms within 2/60 s");
    // At a sample time: that row exactly; between: w0·v0 + w1·v1 with w0 = (t1 − t)/(t1 − t0).
    assert_eq!(interpolate_at(&time_s, &rows, time_s[1]), rows[1]);
    let t = 0.01;
    let w0 = (time_s[1] - t) / (time_s[1] - time_s[0]);
    let v = interpolate_at(&time_s, &rows, t).unwrap();
    assert_eq!(v[0], w0 * 0.0 + (1.0 - w0) * 0.6);
    // A tick next to a frame without a target has none (the FMU would hold its outputs).
    assert_eq!(interpolate_at(&time_s, &rows, 0.02), None);
    // Outside the table: the first / last row held.
    assert_eq!(interpolate_at(&time_s, &rows, -1.0), rows[0]);
}

/// The training fallbacks made to happen: a reduced grid, the sample cap, grouped CV on one
/// trial (time blocks), the toolbox's shuffled k-fold, an optimum on the grid's edge. Each is
/// in the model file's `warnings` (and `GirdleModel::doc`) and printed by the command.
#[test]
fn training_warnings_reach_the_model_file_and_the_cli() {
    use freexo_core::mlssvr::{Grid, MlsSvrParams};
    use freexo_pipeline::experiment::training::grid_edges;
    let dir = tempfile::tempdir().unwrap();
    let (s1, _) = dataset(dir.path());
    let model = dir.path().join("model.json");
    // One trial (grouped CV → time blocks), 1200 samples capped at 300, a 2 × 2 × 2 grid whose
    // γ axis stops far below the optimum of this smooth rhythm.
    let options = [
        "--max-samples",
        "300",
        "--grid-gamma",
        "0.001,0.002",
        "--grid-lambda",
        "0.25,4",
        "--grid-p",
        "0.5,2",
    ];
    let out = train(&model, &options, &s1[..1]);
    assert_ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let warnings: Vec<String> = serde_json::from_value(doc["warnings"].clone()).unwrap();
    println!("{warnings:#?}");
    let stride = doc["training"]["stride"].as_u64().unwrap();
    let n_used = doc["training"]["n_used"].as_u64().unwrap();
    let expected = [
        format!(
            "training: subsampled to {n_used} of 1200 samples (stride {stride}, --max-samples 300)"
        ),
        format!(
            "training: reduced grid of 8 points (the toolbox grid has {})",
            Grid::toolbox().len()
        ),
        "training: grouped cross-validation with one trial: 5 contiguous time blocks are the folds"
            .to_string(),
    ];
    for w in &expected {
        assert!(warnings.contains(w), "{w} not in {warnings:?}");
        assert!(
            stderr.contains(&format!("warning: {w}")),
            "{w} not printed:\n{stderr}"
        );
    }
    let edge = warnings
        .iter()
        .find(|w| w.starts_with("training: grid optimum on the grid's edge ("))
        .unwrap_or_else(|| panic!("{warnings:?}"));
    assert!(edge.contains("γ = 0.002 (largest)"), "{edge}");
    // The loaded model holds the same list.
    let loaded = freexo_pipeline::experiment::model_file::GirdleModel::read(&model).unwrap();
    assert_eq!(loaded.doc.warnings, warnings);
    // The toolbox's shuffled k-fold.
    let out = train(
        &model,
        &[
            "--cv",
            "kfold",
            "--max-samples",
            "0",
            "--grid-gamma",
            "1,64",
            "--grid-lambda",
            "1",
            "--grid-p",
            "1",
        ],
        &s1[..2],
    );
    assert_ok(&out);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let w = doc["warnings"].to_string();
    assert!(
        w.contains("training: shuffled 5-fold cross-validation (--cv kfold)"),
        "{w}"
    );
    assert!(!w.contains("subsampled"), "no cap, no subsampling: {w}");
    // Fixed hyper-parameters on all samples: nothing to warn about.
    let out = train(
        &model,
        &[&FIXED[..], &["--max-samples", "0"]].concat(),
        &s1[..2],
    );
    assert_ok(&out);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    assert_eq!(doc["warnings"], serde_json::json!([]));
    // The edge rule itself: an end of an axis of ≥ 2 values, powers of two as such.
    let grid = Grid::new(vec![2.0, 4.0, 8.0], vec![0.5], vec![1.0, 3.0]).unwrap();
    let at = |g: f64, p: f64| grid_edges(&grid, &MlsSvrParams::default().gamma(g).lambda(0.5).p(p));
    assert_eq!(at(8.0, 1.0), ["γ = 2^3 (largest)", "p = 2^0 (smallest)"]);
    assert!(at(4.0, 2.0).is_empty());
}

/// The IK fallbacks made to happen on one trial: a model trained on a narrower humerus range
/// (CTPPG: rhythm extension; J-IK: extrapolation), a tight θ4 limit (clamped solutions), θb
/// missing on some frames (targets from the measured wrist) and both missing on others (no
/// target). In the `.ik.parquet`'s `freexo.warnings`, in `ik.json` and on stderr (and each
/// run's own list reads back from the file).
#[test]
fn ik_warnings_reach_the_file_the_summary_and_the_cli() {
    use freexo_pipeline::experiment::angles::AnglesTrial;
    use freexo_pipeline::experiment::frames::IkFrames;
    use freexo_pipeline::experiment::ik_run::{SolverChoice, run_trial};
    use freexo_pipeline::experiment::model_file::GirdleModel;
    let dir = tempfile::tempdir().unwrap();
    let (model, trial_path) = model_and_touch_head(dir.path(), 240);
    let gm = GirdleModel::read(&model).unwrap();
    // A θ4 upper limit inside the trial's θb4 range (0.2 … 0.8 rad).
    let mut spec = freexo_core::KinematicModel::free_default().spec().clone();
    spec.joints[3].upper_rad = 0.4;
    let kin = freexo_core::KinematicModel::new(spec).unwrap();
    let mut trial = AnglesTrial::read(&trial_path).unwrap();
    // Wrist poses = FK(θb) of the default model; θb3…θb7 gone on frames 10..20 (targets from
    // the wrist there), θb and the wrist both gone on frames 30..35 (no target).
    let free = freexo_core::KinematicModel::free_default();
    let mut data = freexo_core::Data::new(&free);
    let tb = trial.theta_b.clone().unwrap();
    trial.wrist = Some(
        tb.iter()
            .map(|q| {
                freexo_core::forward_kinematics(
                    &free,
                    &mut data,
                    &freexo_core::model::Joints::from_row_slice(q),
                );
                let p = data.wrist_pose();
                let t = p.translation.vector;
                let r = p.rotation.quaternion();
                ([t.x, t.y, t.z], [r.w, r.i, r.j, r.k])
            })
            .collect(),
    );
    let theta_b = trial.theta_b.as_mut().unwrap();
    for q in &mut theta_b[10..20] {
        q[2..].fill(f64::NAN);
    }
    for q in &mut theta_b[30..35] {
        q[2..].fill(f64::NAN);
    }
    for w in &mut trial.wrist.as_mut().unwrap()[30..35] {
        *w = ([f64::NAN; 3], [f64::NAN; 4]);
    }
    let runs = run_trial(&gm, &kin, &trial, SolverChoice::Both).unwrap();
    for r in &runs {
        println!("{}: {:#?}", r.solver, r.warnings);
    }
    let (ct, jk) = (&runs[0], &runs[1]);
    assert_eq!((ct.solver.as_str(), jk.solver.as_str()), ("ctppg", "jik"));
    for r in [ct, jk] {
        assert!(
            r.warnings.contains(
                &"IK: 5 of 240 frames have no wrist target (gaps): no solution there".to_string()
            ),
            "{:?}",
            r.warnings
        );
        assert!(r.warnings.contains(&"IK: wrist target from the measured wrist on 10 of 240 frames (θb3…θb7 missing there)".to_string()), "{:?}", r.warnings);
        let limits = r
            .warnings
            .iter()
            .find(|w| w.starts_with(&format!("IK {}: a joint ended on its limit in ", r.solver)))
            .unwrap_or_else(|| panic!("{:?}", r.warnings));
        assert!(limits.contains("θ4 "), "{limits}");
        // Checked against the table: θ4 sits on 0.4 rad where the warning counts it.
        let on_limit = r.theta.iter().filter(|t| (t[3] - 0.4).abs() < 1e-9).count();
        assert!(on_limit > 0, "{}: θ4 never on its limit", r.solver);
    }
    let box_ = freexo_core::mlssvr::surrogate::support_box(&gm.mlssvr).unwrap();
    let outside = trial
        .humerus
        .iter()
        .filter(|x| (0..2).any(|a| x[a] < box_.0[a] || x[a] > box_.1[a]))
        .count();
    assert!(outside > 0, "the test trial must leave the training box");
    let extrap =
        format!("in {outside} of 240 frames: girdle targets extrapolated by the MLS-SVR there");
    assert!(
        jk.warnings.iter().any(|w| w
            .starts_with("IK jik: humerus outside the model's training box")
            && w.ends_with(&extrap)),
        "{:?} ({extrap})",
        jk.warnings
    );
    assert!(
        ct.warnings.iter().any(|w| w
            .starts_with("IK ctppg: humerus outside the model's training box")
            && w.ends_with("girdle target from the rhythm extension there")),
        "{:?}",
        ct.warnings
    );
    // The file: every run's warnings once, in `freexo.warnings`; each run reads its own back.
    let batch = IkFrames::to_batch(&runs);
    let file_path = dir.path().join("t.ik.parquet");
    write_parquet(&file_path, &batch).unwrap();
    let t = Table::read(&file_path).unwrap();
    let file: Vec<String> = serde_json::from_str(t.metadata("freexo.warnings").unwrap()).unwrap();
    for w in ct.warnings.iter().chain(&jk.warnings) {
        assert!(file.contains(w), "{w} not in the file");
    }
    let back = IkFrames::from_table(&t).unwrap();
    assert_eq!(back[0].warnings, ct.warnings);
    assert_eq!(back[1].warnings, jk.warnings);
    // The command: `ik.json` and stderr, prefixed with the trial.
    let ik_dir = dir.path().join("ik");
    let out = freexo(&["ik", "--model", s(&model), "-o", s(&ik_dir), s(&trial_path)]);
    assert_ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let summary: freexo_pipeline::experiment::frames::IkSummary =
        serde_json::from_str(&std::fs::read_to_string(ik_dir.join("ik.json")).unwrap()).unwrap();
    let ext = summary
        .warnings
        .iter()
        .find(|w| w.starts_with("s2_touch_head: IK jik: humerus outside the model's training box"))
        .unwrap_or_else(|| panic!("{:?}", summary.warnings));
    assert!(stderr.contains(&format!("warning: {ext}")), "{stderr}");
    let t = Table::read(&ik_dir.join("s2_touch_head.ik.parquet")).unwrap();
    assert!(
        t.metadata("freexo.warnings")
            .unwrap()
            .contains("IK jik: humerus outside")
    );
}

/// The IK's failure paths are warned: J-IK frames with a wrist target but no girdle target
/// (humerus angles missing; a prediction that is not finite) and CTPPG-IK ticks that fail
/// (a model whose prediction overflows: every tick errs and holds the last solution), in the
/// run's warnings and on the command line.
#[test]
fn ik_failures_are_warned() {
    use freexo_pipeline::experiment::angles::AnglesTrial;
    use freexo_pipeline::experiment::ik_run::{SolverChoice, run_trial};
    use freexo_pipeline::experiment::model_file::GirdleModel;
    let dir = tempfile::tempdir().unwrap();
    let (model, trial_path) = model_and_touch_head(dir.path(), 120);
    let kin = freexo_core::KinematicModel::free_default();
    // Humerus angles gone on frames 40..45 (θb kept: the wrist target stays).
    let mut trial = AnglesTrial::read(&trial_path).unwrap();
    for h in &mut trial.humerus[40..45] {
        *h = [f64::NAN; 2];
    }
    let gm = GirdleModel::read(&model).unwrap();
    let runs = run_trial(&gm, &kin, &trial, SolverChoice::Jik).unwrap();
    let want = "IK jik: no girdle target on 5 of 120 frames with a wrist target (humerus angles missing on 5, prediction not finite on 0): no solution there";
    assert!(
        runs[0].warnings.contains(&want.to_string()),
        "{:?}",
        runs[0].warnings
    );
    assert_eq!(runs[0].theta.iter().filter(|t| t[0].is_nan()).count(), 5);
    // A model whose prediction overflows to ±inf for every input.
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    let m = &mut doc["mlssvr"];
    m["b"] = serde_json::json!([1.7e308, 1.7e308]);
    for row in m["alpha"].as_array_mut().unwrap() {
        for v in row.as_array_mut().unwrap() {
            *v = serde_json::json!(1e308);
        }
    }
    let bad = dir.path().join("overflow.json");
    std::fs::write(&bad, serde_json::to_string(&doc).unwrap()).unwrap();
    let ik_dir = dir.path().join("ik");
    let out = freexo(&["ik", "--model", s(&bad), "-o", s(&ik_dir), s(&trial_path)]);
    assert_ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning: s2_touch_head: IK ctppg: ")
            && stderr.contains(" ticks failed and held the last solution (first: ")
            && stderr.contains("the girdle prediction is not finite"),
        "{stderr}"
    );
    assert!(
        stderr.contains("warning: s2_touch_head: IK jik: no girdle target on 120 of 120 frames with a wrist target (humerus angles missing on 0, prediction not finite on 120)"),
        "{stderr}"
    );
}

/// `freexo evaluate` warns when a test trial's humerus leaves the model's training box (the
/// MLS-SVR's support vectors' box): on stderr, in `evaluate.json` and in the trial's
/// predictions file, with the frame count checked against the box here.
#[test]
fn evaluate_warns_about_extrapolation() {
    use freexo_pipeline::experiment::angles::AnglesTrial;
    use freexo_pipeline::experiment::frames::{EvaluateSummary, PredictionFrames};
    use freexo_pipeline::experiment::model_file::GirdleModel;
    let dir = tempfile::tempdir().unwrap();
    let (model, trial_path) = model_and_touch_head(dir.path(), 240);
    let gm = GirdleModel::read(&model).unwrap();
    let (lo, hi) = freexo_core::mlssvr::surrogate::support_box(&gm.mlssvr).unwrap();
    let trial = AnglesTrial::read(&trial_path).unwrap();
    let outside = trial
        .humerus
        .iter()
        .filter(|x| (0..2).any(|a| x[a] < lo[a] || x[a] > hi[a]))
        .count();
    assert!(outside > 0, "the test trial must leave the training box");
    let out_dir = dir.path().join("eval");
    let out = freexo(&[
        "evaluate",
        "--model",
        s(&model),
        "-o",
        s(&out_dir),
        s(&trial_path),
    ]);
    assert_ok(&out);
    let tail = format!("in {outside} of 240 frames: both models' predictions extrapolated there");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr
        .lines()
        .find(|l| {
            l.starts_with(
                "warning: s2_touch_head: evaluate: humerus outside the model's training box",
            )
        })
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(line.ends_with(&tail), "{line} ({tail})");
    let summary: EvaluateSummary =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("evaluate.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary.warnings,
        vec![line["warning: ".len()..].to_string()]
    );
    let pred = PredictionFrames::read(&out_dir.join("s2_touch_head.predictions.parquet")).unwrap();
    assert_eq!(pred.warnings.len(), 1);
    assert!(pred.warnings[0].ends_with(&tail), "{:?}", pred.warnings);
    // A training trial: its frames outside the box (the 300 support vectors of 1200 samples
    // need not reach its extremes) counted the same way, or no warning at all.
    let s1_first = dir.path().join(format!("s1_{}.angles.parquet", MOTIONS[0]));
    let train_trial = AnglesTrial::read(&s1_first).unwrap();
    let n_out = train_trial
        .humerus
        .iter()
        .filter(|x| (0..2).any(|a| x[a] < lo[a] || x[a] > hi[a]))
        .count();
    let again = freexo(&["evaluate", "--model", s(&model), s(&s1_first)]);
    assert_ok(&again);
    let stderr = String::from_utf8_lossy(&again.stderr);
    let want = format!("in {n_out} of {} frames: both", train_trial.humerus.len());
    assert_eq!(
        stderr.contains("evaluate: humerus outside"),
        n_out > 0,
        "{stderr}"
    );
    assert!(n_out == 0 || stderr.contains(&want), "{stderr} ({want})");
}
