//! `freexo demo`: the paper's experiment end to end on one subject's angles files —
//! train (session 1: clean table, reach to mouth, arm cycling; polynomial on touching head, as
//! in the paper) → evaluate (session 2, every ADL motion; calibration trials skipped) → ik
//! (both solvers on every session-2 trial with targets) → report → mcap — printing the
//! paper-style tables and where the figures are.
//!
//! Sessions are told from the file path: a component or stem prefix `s1`/`session1`/`train`
//! is session 1, `s2`/`session2`/`test` is session 2. With `--split first-vs-rest` (real data:
//! one trial per session) the first file (sorted) trains and the others test.

use super::angles::{AnglesTrial, trial_name};
use super::evaluation::{predict_trial, summarise};
use super::frames::{EvaluateSummary, IkFrames};
use super::ik_run::{SolverChoice, kinematic_model, run_trial, summarise as ik_summarise};
use super::io::{write_bytes, write_parquet};
use super::mcap_writer::write_mcap;
use super::model_file::GirdleModel;
use super::report::{ReportInputs, build_report, file_safe};
use super::tables::{TextTable, evaluate_tables, ik_table, paper_table};
use super::training::{TrainConfig, train};
use crate::{Error, Result};
use freexo_core::mlssvr::Grid;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How trials are split into training and test sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Split {
    /// Session 1 trains, session 2 tests (the paper's protocol; the synthetic sample).
    Sessions,
    /// The first file (sorted by name) trains, the others test (e.g. two real trials).
    FirstVsRest,
}

/// Demo settings.
#[derive(Debug, Clone)]
pub struct DemoConfig {
    /// Angles files (`*.angles.parquet`).
    pub angles: Vec<PathBuf>,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Train/test split.
    pub split: Split,
    /// Motions the MLS-SVR trains on (empty: all training trials).
    pub train_motions: Vec<String>,
    /// Motion of the polynomial refit and of Fig. 10/11 (the paper: touch_head).
    pub comparison_motion: String,
    /// Training settings (grid, CV, sample cap, filter).
    pub train: TrainConfig,
    /// Extra per-trial Parquet files (markers) to add to the MCAP, matched by trial name.
    pub markers: Vec<PathBuf>,
    /// Kinematic model TOML for the IK (default: the built-in FREE model).
    pub kinematic_model: Option<PathBuf>,
    /// Motions named by the user (over what the files say).
    pub motion_map: Option<crate::motion_map::MotionMap>,
}

/// The paper's training motions.
pub fn paper_train_motions() -> Vec<String> {
    ["clean_table", "reach_to_mouth", "arm_cycling"]
        .map(String::from)
        .to_vec()
}

/// A reduced grid for quick runs (tests, `--quick`): 4 × 3 × 4 points around the usual optimum.
pub fn quick_grid() -> Grid {
    Grid::new(
        vec![2f64.powi(3), 2f64.powi(7), 2f64.powi(11), 2f64.powi(15)],
        vec![2f64.powi(-6), 2f64.powi(-2), 2f64.powi(2)],
        vec![2f64.powi(-3), 2f64.powi(-1), 2f64.powi(1), 2f64.powi(3)],
    )
    .expect("valid grid")
}

/// Session number (1, 2) of a path, if the path tells it.
pub fn session_of(path: &Path) -> Option<u8> {
    for c in path.components().rev() {
        let s = c.as_os_str().to_string_lossy().to_ascii_lowercase();
        let head = s.split(['_', '-', '.']).next().unwrap_or("");
        match head {
            "s1" | "session1" | "train" => return Some(1),
            "s2" | "session2" | "test" => return Some(2),
            _ => {}
        }
        if s.starts_with("session_1") {
            return Some(1);
        }
        if s.starts_with("session_2") {
            return Some(2);
        }
    }
    None
}

/// What the demo produced.
#[derive(Debug, Clone)]
pub struct DemoOutput {
    /// The model file.
    pub model: PathBuf,
    /// The evaluate summary.
    pub evaluate: EvaluateSummary,
    /// The tables printed.
    pub tables: Vec<TextTable>,
    /// The report index.
    pub index: PathBuf,
    /// The MCAP written.
    pub mcap: Option<PathBuf>,
    /// Wall time of each stage, s.
    pub stage_s: Vec<(String, f64)>,
    /// Stages or trials skipped, with the reason, then the stages' warnings (`warning: …`,
    /// as `model.json` and `ik.json` record them).
    pub notes: Vec<String>,
}

fn usage(path: &Path, field: &str, value: String, reason: &str) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        field: field.into(),
        value,
        reason: reason.into(),
    }
}

/// Runs the demo. `progress` reports the grid search.
pub fn run_demo(cfg: &DemoConfig, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<DemoOutput> {
    let mut stage_s = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &str, stage_s: &mut Vec<(String, f64)>| {
        stage_s.push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let mut files = cfg.angles.clone();
    files.sort();
    if files.is_empty() {
        return Err(usage(
            &cfg.out_dir,
            "angles",
            "none".into(),
            "no angles files given",
        ));
    }
    let (train_files, test_files): (Vec<PathBuf>, Vec<PathBuf>) = match cfg.split {
        Split::Sessions => {
            let (a, b): (Vec<_>, Vec<_>) = files
                .iter()
                .cloned()
                .partition(|p| session_of(p) == Some(1));
            let b: Vec<_> = b.into_iter().filter(|p| session_of(p) == Some(2)).collect();
            (a, b)
        }
        Split::FirstVsRest => (files[..1].to_vec(), files[1..].to_vec()),
    };
    if train_files.is_empty() || test_files.is_empty() {
        return Err(usage(
            &files[0],
            "sessions",
            format!(
                "{} training, {} test files",
                train_files.len(),
                test_files.len()
            ),
            "need session-1 (s1_…) and session-2 (s2_…) angles files, or --split first-vs-rest",
        ));
    }
    let map = cfg.motion_map.as_ref();
    let train_trials = crate::experiment::training::read_trials_mapped(&train_files, map)?;
    let test_trials: Vec<AnglesTrial> =
        crate::experiment::training::read_trials_mapped(&test_files, map)?
            .into_iter()
            .filter(|t| t.motion != "calibration")
            .collect();
    lap("read", &mut stage_s);

    // Train: the paper's motions when the training set has them, else everything.
    let mut tc = cfg.train.clone();
    let have = |m: &String| train_trials.iter().any(|t| &t.motion == m);
    tc.motions = cfg
        .train_motions
        .iter()
        .filter(|m| have(m))
        .cloned()
        .collect();
    tc.poly_motions = if have(&cfg.comparison_motion) {
        vec![cfg.comparison_motion.clone()]
    } else {
        tc.motions.clone()
    };
    let names: Vec<String> = train_files
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let trained = train(&train_trials, &names, &tc, progress)?;
    std::fs::create_dir_all(&cfg.out_dir).map_err(|source| Error::Io {
        path: cfg.out_dir.clone(),
        source,
    })?;
    let model_path = cfg.out_dir.join("model.json");
    write_bytes(&model_path, trained.model.to_json().as_bytes())?;
    lap("train", &mut stage_s);

    // Evaluate.
    let model = GirdleModel::read(&model_path)?;
    let eval_dir = cfg.out_dir.join("evaluate");
    let frames = test_trials
        .iter()
        .map(|t| predict_trial(&model, t, model.doc.filter_hz))
        .collect::<Result<Vec<_>>>()?;
    let mut pred_files = Vec::new();
    for p in &frames {
        let name = format!("{}.predictions.parquet", file_safe(&p.trial));
        write_parquet(&eval_dir.join(&name), &p.to_batch())?;
        pred_files.push(name);
    }
    let summary = summarise(
        &frames,
        &model_path.display().to_string(),
        model.doc.filter_hz,
        pred_files.clone(),
    );
    write_bytes(
        &eval_dir.join("evaluate.json"),
        serde_json::to_string_pretty(&summary)
            .expect("json")
            .as_bytes(),
    )?;
    lap("evaluate", &mut stage_s);

    // IK on every test trial that has targets (θb or wrist poses).
    let kin = kinematic_model(cfg.kinematic_model.as_deref())?;
    let ik_dir = cfg.out_dir.join("ik");
    let mut runs = Vec::new();
    let mut ik_files = Vec::new();
    let mut notes = Vec::new();
    for t in &test_trials {
        match run_trial(&model, &kin, t, SolverChoice::Both) {
            Ok(r) => {
                let name = format!("{}.ik.parquet", file_safe(&t.trial));
                write_parquet(&ik_dir.join(&name), &IkFrames::to_batch(&r))?;
                ik_files.push(name);
                runs.extend(r);
            }
            Err(e) => notes.push(format!("ik skipped: {e}")),
        }
    }
    let ik_summary = (!runs.is_empty())
        .then(|| ik_summarise(&runs, &model_path.display().to_string(), ik_files.clone()));
    if let Some(s) = &ik_summary {
        write_bytes(
            &ik_dir.join("ik.json"),
            serde_json::to_string_pretty(s).expect("json").as_bytes(),
        )?;
    }
    lap("ik", &mut stage_s);

    // Report.
    let mut report_in = vec![eval_dir.clone()];
    if ik_summary.is_some() {
        report_in.push(ik_dir.clone());
    }
    let inputs = ReportInputs::load(&report_in)?;
    let report_dir = cfg.out_dir.join("report");
    let rep = build_report(&inputs, &report_dir, &cfg.comparison_motion)?;
    lap("report", &mut stage_s);

    // MCAP of the comparison trial: its angles, predictions and markers when given.
    let pick = test_trials
        .iter()
        .find(|t| t.motion == cfg.comparison_motion)
        .unwrap_or(&test_trials[0]);
    let mut mcap_inputs = vec![pick.path.clone()];
    mcap_inputs.push(eval_dir.join(format!("{}.predictions.parquet", file_safe(&pick.trial))));
    let ik_file = ik_dir.join(format!("{}.ik.parquet", file_safe(&pick.trial)));
    if ik_file.exists() {
        mcap_inputs.push(ik_file);
    }
    mcap_inputs.extend(
        cfg.markers
            .iter()
            .filter(|m| trial_name(m) == pick.trial)
            .cloned(),
    );
    let mcap_path = cfg.out_dir.join(format!("{}.mcap", file_safe(&pick.trial)));
    write_mcap(&mcap_inputs, &mcap_path)?;
    lap("mcap", &mut stage_s);

    let mut tables = evaluate_tables(&summary);
    if let Some(s) = &ik_summary {
        tables.push(ik_table(s));
    }
    tables.push(paper_table());
    // The stages' warnings (also in model.json, evaluate.json and ik.json): never silent.
    let stage_warnings = model
        .doc
        .warnings
        .iter()
        .chain(&summary.warnings)
        .chain(ik_summary.iter().flat_map(|s| &s.warnings));
    notes.extend(stage_warnings.map(|w| format!("warning: {w}")));
    Ok(DemoOutput {
        model: model_path,
        evaluate: summary,
        tables,
        index: rep.index,
        mcap: Some(mcap_path),
        stage_s,
        notes,
    })
}
