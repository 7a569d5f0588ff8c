//! `freexo mcap`: markers, angles, predictions and IK of a generated trial, read back with the
//! Rust `mcap` reader and with the Python `mcap` package (skipped with a message if no venv).

use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use freexo_pipeline::experiment::frames::{IkFrames, PredictionFrames};
use freexo_pipeline::experiment::io::write_parquet;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

const N: usize = 120;
const LABELS: [&str; 3] = ["IJ", "C7", "RS"];

fn time(i: usize) -> f64 {
    i as f64 / 60.0
}

fn write_inputs(dir: &Path) -> Vec<PathBuf> {
    // Markers, long layout; RS missing (null) at frame 5.
    let (mut fr, mut t, mut lab, mut x, mut y, mut z) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for i in 0..N {
        for (m, l) in LABELS.iter().enumerate() {
            fr.push(100 + i as i64);
            t.push(time(i));
            lab.push(*l);
            let missing = *l == "RS" && i == 5;
            x.push((!missing).then_some(0.1 * m as f64 + 0.001 * i as f64));
            y.push((!missing).then_some(1.2));
            z.push((!missing).then_some(-0.05 * m as f64));
        }
    }
    let schema = Arc::new(Schema::new(vec![
        Field::new("frame", DataType::Int64, false),
        Field::new("time_s", DataType::Float64, false),
        Field::new("marker", DataType::Utf8, false),
        Field::new("x_m", DataType::Float64, true),
        Field::new("y_m", DataType::Float64, true),
        Field::new("z_m", DataType::Float64, true),
    ]));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from(fr)),
        Arc::new(Float64Array::from(t)),
        Arc::new(StringArray::from(lab)),
        Arc::new(Float64Array::from(x)),
        Arc::new(Float64Array::from(y)),
        Arc::new(Float64Array::from(z)),
    ];
    let markers = dir.join("s2_touch_head.markers.parquet");
    write_parquet(&markers, &RecordBatch::try_new(schema, cols).unwrap()).unwrap();

    // Angles with θb.
    let mut fields = vec![
        Field::new("frame", DataType::Int64, false),
        Field::new("time_s", DataType::Float64, false),
    ];
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from_iter_values(100..100 + N as i64)),
        Arc::new(Float64Array::from_iter_values((0..N).map(time))),
    ];
    let names: Vec<String> = ["phi_po", "phi_az", "phi_ed", "phi_pr"]
        .iter()
        .map(|s| s.to_string())
        .chain((1..=7).map(|k| format!("theta_b{k}")))
        .collect();
    for (j, n) in names.iter().enumerate() {
        fields.push(Field::new(n, DataType::Float64, true));
        cols.push(Arc::new(Float64Array::from_iter_values(
            (0..N).map(|i| 0.01 * j as f64 + 0.001 * i as f64),
        )));
    }
    let angles = dir.join("s2_touch_head.angles.parquet");
    write_parquet(
        &angles,
        &RecordBatch::try_new(Arc::new(Schema::new(fields)), cols).unwrap(),
    )
    .unwrap();

    let v = |k: f64| -> Vec<f64> { (0..N).map(|i| k * i as f64).collect() };
    let p = PredictionFrames {
        trial: "s2_touch_head".into(),
        motion: "touch_head".into(),
        frame: (100..100 + N as i64).collect(),
        time_s: (0..N).map(time).collect(),
        phi_po: v(0.01),
        phi_az: v(0.02),
        phi_ed: v(0.001),
        phi_pr: v(-0.001),
        mls_ed: v(0.0011),
        mls_pr: v(-0.0011),
        poly_ed: v(0.0012),
        poly_pr: v(-0.0012),
        warnings: vec![],
    };
    let pred = dir.join("s2_touch_head.predictions.parquet");
    write_parquet(&pred, &p.to_batch()).unwrap();

    let run = |solver: &str| IkFrames {
        trial: "s2_touch_head".into(),
        motion: "touch_head".into(),
        solver: solver.into(),
        frame: (100..100 + N as i64).collect(),
        time_s: (0..N).map(time).collect(),
        theta: (0..N).map(|i| [0.001 * i as f64; 7]).collect(),
        theta_b: vec![[0.0; 7]; N],
        target: vec![[0.0; 2]; N],
        e_theta: vec![[1e-3; 2]; N],
        e_omega_rad: vec![1e-4; N],
        e_pos_m: vec![1e-3; N],
        iterations: vec![3; N],
        converged: vec![true; N],
        warnings: vec![],
    };
    let ik = dir.join("s2_touch_head.ik.parquet");
    write_parquet(&ik, &IkFrames::to_batch(&[run("ctppg"), run("jik")])).unwrap();
    vec![markers, angles, pred, ik]
}

fn make(dir: &Path) -> PathBuf {
    let inputs = write_inputs(dir);
    let out = dir.join("trial.mcap");
    let mut args = vec!["mcap".to_string(), "-o".into(), out.display().to_string()];
    args.extend(inputs.iter().map(|p| p.display().to_string()));
    let st = Command::new(env!("CARGO_BIN_EXE_freexo"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(String::from_utf8_lossy(&st.stdout).contains("/ik/ctppg: 120 messages"));
    out
}

const TOPICS: [&str; 6] = [
    "/angles",
    "/girdle/predictions",
    "/ik/ctppg",
    "/ik/jik",
    "/markers",
    "/markers/points",
];

#[test]
fn mcap_reads_back_in_rust_with_timestamps_and_nulls() {
    let dir = tempfile::tempdir().unwrap();
    let out = make(dir.path());
    let bytes = std::fs::read(&out).unwrap();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut last = 0u64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last, "messages in time order");
        last = m.log_time;
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let frame = v
            .get("frame")
            .and_then(|f| f.as_i64())
            .unwrap_or_else(|| 100 + (m.log_time as f64 * 60e-9).round() as i64);
        // log time = (frame − first frame) / 60 Hz, in ns.
        let want = ((frame - 100) as f64 / 60.0 * 1e9).round() as u64;
        assert_eq!(m.log_time, want, "{} frame {frame}", m.channel.topic);
        if m.channel.topic == "/markers/points" && frame == 105 {
            assert!(v["positions_m"][2].is_null(), "missing RS is null: {v}");
            assert_eq!(v["labels"][2], "RS");
        }
        if m.channel.topic == "/markers" {
            assert_eq!(schema.name, "foxglove.SceneUpdate");
            let n = v["entities"][0]["spheres"].as_array().unwrap().len();
            assert_eq!(n, if frame == 105 { 2 } else { 3 });
        }
        if m.channel.topic == "/ik/jik" {
            assert_eq!(v["theta_rad"].as_array().unwrap().len(), 7);
        }
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
    }
    let want: BTreeMap<String, usize> = TOPICS.iter().map(|t| (t.to_string(), N)).collect();
    assert_eq!(counts, want);
}

#[test]
fn mcap_reads_back_with_the_python_reader() {
    let python = std::env::var_os("FREEXO_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python"))
        });
    if !python.exists() {
        println!(
            "SKIP: no Python venv at {} (set FREEXO_PYTHON)",
            python.display()
        );
        return;
    }
    let has_mcap = Command::new(&python).args(["-c", "import mcap"]).status();
    if !has_mcap.is_ok_and(|s| s.success()) {
        println!(
            "SKIP: the Python `mcap` package is not installed in {}",
            python.display()
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = make(dir.path());
    let script = r#"
import json, sys
from mcap.reader import make_reader
counts, first = {}, {}
with open(sys.argv[1], "rb") as f:
    r = make_reader(f)
    for schema, channel, message in r.iter_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic not in first:
            first[channel.topic] = {"log_time": message.log_time, "schema": schema.name,
                                    "encoding": schema.encoding,
                                    "data": json.loads(message.data)}
print(json.dumps({"counts": counts, "first": first}))
"#;
    let st = Command::new(&python)
        .args(["-c", script, out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    for t in TOPICS {
        assert_eq!(v["counts"][t], N as u64, "{t}");
        assert_eq!(v["first"][t]["encoding"], "jsonschema");
        assert_eq!(v["first"][t]["log_time"], 0);
    }
    assert_eq!(v["first"]["/markers"]["schema"], "foxglove.SceneUpdate");
    assert_eq!(
        v["first"]["/angles"]["data"]["theta_b_rad"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
    let ed = v["first"]["/girdle/predictions"]["data"]["mlssvr"]["phi_ed_rad"].as_f64();
    assert_eq!(ed, Some(0.0));
}
