//! `freexo report` on generated evaluate/ik outputs: figures in both formats, index.html with
//! the tables, clear errors on bad inputs.

use freexo_pipeline::experiment::frames::{
    EvaluateSummary, IkFrames, IkSummary, IkSummaryRow, PredictionFrames, SUMMARY_VERSION, Score,
    ScoreRow,
};
use freexo_pipeline::experiment::io::{write_bytes, write_parquet};
use freexo_pipeline::experiment::report::{ReportInputs, build_report};
use std::path::Path;
use std::process::Command;

const MOTIONS: [&str; 3] = ["clean_table", "reach_to_mouth", "touch_head"];

fn predictions(motion: &str, k: f64) -> PredictionFrames {
    let n = 300;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 60.0).collect();
    let ed: Vec<f64> = t.iter().map(|t| 0.1 * (k * t).sin()).collect();
    let pr: Vec<f64> = t.iter().map(|t| -0.1 + 0.05 * (k * t).cos()).collect();
    let mut phi_ed = ed.clone();
    phi_ed[10] = f64::NAN; // a gap: null in Parquet, a break in the line
    PredictionFrames {
        trial: format!("s2_{motion}"),
        motion: motion.into(),
        frame: (0..n as i64).collect(),
        time_s: t.clone(),
        phi_po: t.iter().map(|t| 0.5 + 0.3 * t.sin()).collect(),
        phi_az: vec![0.8; n],
        phi_ed,
        phi_pr: pr.clone(),
        mls_ed: ed.iter().map(|v| v * 0.95 + 0.002).collect(),
        mls_pr: pr.iter().map(|v| v * 0.9).collect(),
        poly_ed: ed.iter().map(|v| v * 0.8).collect(),
        poly_pr: pr.iter().map(|v| v * 0.7 - 0.01).collect(),
        warnings: vec![],
    }
}

fn ik(motion: &str, solver: &str, scale: f64) -> IkFrames {
    let n = 200;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 60.0).collect();
    let target: Vec<[f64; 2]> = t.iter().map(|t| [0.1 * t.sin(), -0.1 * t.cos()]).collect();
    let theta: Vec<[f64; 7]> = target
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let e = scale * (i as f64 / n as f64);
            [g[0] - e, g[1] + 0.5 * e, 0.1, 0.2, 0.3, 1.0, 0.0]
        })
        .collect();
    IkFrames {
        trial: format!("s2_{motion}"),
        motion: motion.into(),
        solver: solver.into(),
        frame: (0..n as i64).collect(),
        time_s: t,
        theta_b: theta.iter().map(|th| th.map(|v| v + 1e-3)).collect(),
        e_theta: target
            .iter()
            .zip(&theta)
            .map(|(g, th)| [(g[0] - th[0]).abs(), (g[1] - th[1]).abs()])
            .collect(),
        theta,
        target,
        e_omega_rad: vec![1e-4; n],
        e_pos_m: vec![2e-3; n],
        iterations: (0..n as u32).map(|i| 2 + i % 3).collect(),
        converged: vec![true; n],
        warnings: vec![],
    }
}

fn score(r2: f64, rmse: f64) -> Score {
    Score {
        n: 300,
        dropped: 0,
        r2,
        rmse_rad: rmse,
        max_abs_rad: 2.0 * rmse,
    }
}

fn write_inputs(dir: &Path) {
    let mut rows = Vec::new();
    for (i, m) in MOTIONS.iter().enumerate() {
        let p = predictions(m, 1.0 + i as f64);
        write_parquet(&dir.join(format!("{m}.predictions.parquet")), &p.to_batch()).unwrap();
        for model in ["mls_svr", "polynomial"] {
            rows.push(ScoreRow {
                trial: None,
                motion: m.to_string(),
                model: model.into(),
                phi_ed: score(0.9 - 0.1 * i as f64, 0.02),
                phi_pr: score(0.6, 0.012 + 0.01 * i as f64),
            });
        }
    }
    let s = EvaluateSummary {
        kind: "evaluate".into(),
        version: SUMMARY_VERSION,
        model: "model.json".into(),
        filter_hz: Some(15.0),
        trials: rows
            .iter()
            .map(|r| ScoreRow {
                trial: Some(format!("s2_{}", r.motion)),
                ..r.clone()
            })
            .collect(),
        motions: rows,
        prediction_files: vec![],
        warnings: vec![],
    };
    write_bytes(
        &dir.join("evaluate.json"),
        serde_json::to_string_pretty(&s).unwrap().as_bytes(),
    )
    .unwrap();
    let runs = vec![
        ik("touch_head", "ctppg", 2e-3),
        ik("touch_head", "jik", 0.3),
    ];
    write_parquet(
        &dir.join("touch_head.ik.parquet"),
        &IkFrames::to_batch(&runs),
    )
    .unwrap();
    let mut summary = IkSummary {
        kind: "ik".into(),
        version: SUMMARY_VERSION,
        model: "model.json".into(),
        stepping: "per frame".into(),
        rows: runs
            .iter()
            .map(|r| IkSummaryRow::from_runs(&r.motion, &r.solver, &[r]))
            .collect(),
        ik_files: vec![],
        warnings: vec![],
    };
    // A figure with no finite sample is NaN: written as null, read back as NaN.
    summary.rows[0].max_e_arm_baseline_rad = f64::NAN;
    write_bytes(
        &dir.join("ik.json"),
        serde_json::to_string(&summary).unwrap().as_bytes(),
    )
    .unwrap();
}

#[test]
fn report_renders_every_figure_in_png_and_svg_with_tables() {
    let dir = tempfile::tempdir().unwrap();
    // FREEXO_KEEP_REPORT=DIR keeps the rendered report for a look.
    let keep = std::env::var_os("FREEXO_KEEP_REPORT").map(std::path::PathBuf::from);
    let root = keep.clone().unwrap_or_else(|| dir.path().to_path_buf());
    let input = root.join("in");
    std::fs::create_dir_all(&input).unwrap();
    write_inputs(&input);
    let inputs = ReportInputs::load(std::slice::from_ref(&input)).unwrap();
    assert!(
        inputs.ik_summaries[0].rows[0]
            .max_e_arm_baseline_rad
            .is_nan()
    );
    assert_eq!(inputs.predictions.len(), 3);
    assert_eq!(inputs.ik.len(), 2, "one IkFrames per solver");
    // The Parquet round trip keeps values and the gap.
    let back = &inputs.predictions[0];
    let orig = predictions("clean_table", 1.0);
    assert!(back.phi_ed[10].is_nan());
    assert_eq!(back.mls_pr, orig.mls_pr);
    assert_eq!(inputs.ik[0], ik("touch_head", "ctppg", 2e-3));

    let out = root.join("report");
    let rep = build_report(&inputs, &out, "touch_head").unwrap();
    let want = [
        "fig8_clean_table",
        "fig8_reach_to_mouth",
        "fig8_touch_head",
        "fig9_scores",
        "fig10_touch_head",
        "fig11_touch_head",
    ];
    assert_eq!(rep.figures, want);
    for f in want {
        let png = std::fs::read(out.join(format!("{f}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}.png is a PNG");
        assert!(
            png.len() > 10_000,
            "{f}.png has content ({} bytes)",
            png.len()
        );
        let svg = std::fs::read_to_string(out.join(format!("{f}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{f}.svg");
        assert!(svg.contains("Fig. "), "{f}.svg has its title");
        assert!(svg.contains("rad"), "{f}.svg has units");
    }
    let svg8 = std::fs::read_to_string(out.join("fig8_clean_table.svg")).unwrap();
    assert!(
        svg8.contains("MLS-SVR θ1") && svg8.contains("measured θ2"),
        "legend"
    );
    let svg11 = std::fs::read_to_string(out.join("fig11_touch_head.svg")).unwrap();
    assert!(svg11.contains("J-IK: θ2 error"), "J-IK panel");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for f in want {
        assert!(
            html.contains(&format!("src=\"{f}.svg\"")),
            "index shows {f}"
        );
    }
    assert!(html.contains("<caption>Girdle prediction per motion"));
    assert!(html.contains("Table 2"));
    assert!(
        html.contains("0.952 / 0.592 / 0.621"),
        "paper's numbers beside ours"
    );
    // The IK table carries the max Eθ1 of the generated CTPPG run.
    let e1 = inputs.ik[0]
        .e_theta
        .iter()
        .map(|e| e[0])
        .fold(0.0, f64::max);
    assert!(
        html.contains(&format!("{e1:.3e}")),
        "max Eθ1 {e1:.3e} in the table"
    );
}

#[test]
fn report_cli_exit_codes_and_bad_inputs() {
    let dir = tempfile::tempdir().unwrap();
    write_inputs(dir.path());
    let exe = env!("CARGO_BIN_EXE_freexo");
    let out = dir.path().join("r");
    let st = Command::new(exe)
        .args([
            "report",
            dir.path().to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(out.join("index.html").exists());

    // A Parquet file that is not a freexo evaluate/ik table: error naming file and field.
    let bad = dir.path().join("bad.parquet");
    let schema = std::sync::Arc::new(arrow_schema::Schema::new(vec![arrow_schema::Field::new(
        "x",
        arrow_schema::DataType::Float64,
        false,
    )]));
    let batch = arrow_array::RecordBatch::try_new(
        schema,
        vec![std::sync::Arc::new(arrow_array::Float64Array::from(vec![
            1.0,
        ]))],
    )
    .unwrap();
    write_parquet(&bad, &batch).unwrap();
    let st = Command::new(exe)
        .args(["report", bad.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("bad.parquet") && err.contains("freexo.kind"),
        "{err}"
    );

    // Nothing to report on.
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let st = Command::new(exe)
        .args([
            "report",
            empty.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("no evaluate/ik outputs"));
}
