//! C3D reader/writer tests against ezc3d-extracted fixtures (committed files always; the
//! whole `../shared/datasets/real` set when present), plus writer round trips.

use freexo_pipeline::c3d;
use freexo_pipeline::recording::{Analog, Event, Recording, SourceFormat};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn ws() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shared_real() -> PathBuf {
    ws().join("../shared/datasets/real")
}

/// `rel` under `../shared/datasets/real`, or `None` (with a printed SKIP) when it is absent.
fn shared_file(rel: &str) -> Option<PathBuf> {
    let p = shared_real().join(rel);
    if !p.exists() {
        println!("SKIP: {} absent", p.display());
        return None;
    }
    Some(p)
}

fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c3d")
}

fn all_fixtures() -> Vec<Value> {
    let mut names: Vec<_> = std::fs::read_dir(fixture_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    names.sort();
    names
        .iter()
        .map(|p| serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap())
        .collect()
}

fn unit_m(u: &str) -> f64 {
    match u {
        "mm" => 1e-3,
        "m" => 1.0,
        other => panic!("unexpected unit {other}"),
    }
}

/// Largest deviations met in one comparison (file units).
#[derive(Debug, Default)]
struct Dev {
    point_m: f64,
    analog_rel: f64,
    event_s: f64,
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// Compares a parsed recording with an ezc3d fixture; panics with the file name on mismatch.
fn compare(rec: &Recording, fx: &Value, what: &str) -> Dev {
    let mut dev = Dev::default();
    assert_eq!(rec.format, SourceFormat::C3d);
    assert!(
        (rec.rate_hz - f(&fx["rate_hz"])).abs() < 1e-9,
        "{what}: rate"
    );
    assert_eq!(
        rec.n_frames as u64,
        fx["n_frames"].as_u64().unwrap(),
        "{what}: frames"
    );
    assert_eq!(
        rec.first_frame as u64,
        fx["first_frame"].as_u64().unwrap(),
        "{what}: first frame"
    );
    let n_m = fx["n_markers"].as_u64().unwrap() as usize;
    assert_eq!(rec.n_markers(), n_m, "{what}: markers");
    for (i, raw) in fx["labels"].as_array().unwrap().iter().enumerate() {
        let raw = raw.as_str().unwrap();
        let ours = &rec.labels[i];
        let ok = raw == ours
            || raw.ends_with(&format!(":{ours}"))
            || (raw.is_empty() && *ours == format!("*{i}"));
        assert!(ok, "{what}: label {i}: ezc3d {raw:?}, ours {ours:?}");
    }
    let units = fx["units"].as_str().unwrap_or("mm");
    if fx["units"].is_null() {
        assert!(
            rec.warnings
                .iter()
                .any(|w| w.contains("POINT:UNITS missing")),
            "{what}: missing-units warning"
        );
    }
    assert_eq!(rec.original_units, units, "{what}: units");
    let to_m = unit_m(units);
    let scale = f(&fx["point_scale"]);
    // Float storage: 1e-6 m; int storage: one integer step (scale in file units).
    let tol_m = if scale < 0.0 {
        1e-6
    } else {
        scale.abs() * to_m
    };
    let frames: Vec<usize> = fx["sample_frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    for (m, mk) in fx["markers"].as_array().unwrap().iter().enumerate() {
        // NaN mask: exact, by runs.
        let mut runs = Vec::new();
        let mut start = None;
        for fr in 0..rec.n_frames {
            let nan = rec.position(fr, m).is_none();
            match (nan, start) {
                (true, None) => start = Some(fr),
                (false, Some(s)) => {
                    runs.push(vec![s as u64, fr as u64]);
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            runs.push(vec![s as u64, rec.n_frames as u64]);
        }
        let fx_runs: Vec<Vec<u64>> = mk["nan_runs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_u64().unwrap())
                    .collect()
            })
            .collect();
        assert_eq!(
            runs, fx_runs,
            "{what}: NaN runs of marker {m} ({})",
            rec.labels[m]
        );
        // Sums of valid coordinates.
        let n_valid = (rec.n_frames - mk["n_nan"].as_u64().unwrap() as usize) as f64;
        for k in 0..3 {
            let ours: f64 = (0..rec.n_frames)
                .filter_map(|fr| rec.position(fr, m))
                .map(|p| p[k])
                .sum();
            let theirs = f(&mk["sum"][k]) * to_m;
            let d = (ours - theirs).abs();
            assert!(
                d <= tol_m * n_valid.max(1.0) + 1e-9 * theirs.abs(),
                "{what}: sum marker {m} axis {k}: ours {ours} ezc3d {theirs}"
            );
        }
        // Sampled values.
        for (j, &fr) in frames.iter().enumerate() {
            let s = &mk["samples"][j];
            match rec.position(fr, m) {
                None => assert!(s[0].is_null(), "{what}: marker {m} frame {fr}: ours NaN"),
                Some(p) => {
                    for k in 0..3 {
                        let theirs = f(&s[k]) * to_m;
                        let d = (p[k] - theirs).abs();
                        dev.point_m = dev.point_m.max(d);
                        assert!(
                            d <= tol_m,
                            "{what}: marker {m} frame {fr} axis {k}: {} vs {theirs}",
                            p[k]
                        );
                    }
                }
            }
        }
    }
    // Analog.
    match (&rec.analog, fx.get("analog")) {
        (None, None) => {}
        (Some(a), Some(fa)) => {
            assert!(
                (a.rate_hz - f(&fa["rate_hz"])).abs() < 1e-6,
                "{what}: analog rate"
            );
            assert_eq!(
                a.n_samples() as u64,
                fa["n_samples"].as_u64().unwrap(),
                "{what}: analog samples"
            );
            for (c, l) in fa["labels"].as_array().unwrap().iter().enumerate() {
                assert_eq!(a.labels[c], l.as_str().unwrap(), "{what}: analog label {c}");
            }
            let idx: Vec<usize> = fa["sample_indices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as usize)
                .collect();
            let nc = a.labels.len();
            for (c, ch) in fa["channels"].as_array().unwrap().iter().enumerate() {
                let max_abs = f(&ch["min"]).abs().max(f(&ch["max"]).abs()).max(1e-12);
                for (j, &s) in idx.iter().enumerate() {
                    let d = (a.samples[s * nc + c] - f(&ch["samples"][j])).abs() / max_abs;
                    dev.analog_rel = dev.analog_rel.max(d);
                    assert!(d < 1e-6, "{what}: analog ch {c} sample {s}");
                }
                let sum: f64 = (0..a.n_samples()).map(|s| a.samples[s * nc + c]).sum();
                let d = (sum - f(&ch["sum"])).abs() / (max_abs * a.n_samples() as f64);
                assert!(d < 1e-6, "{what}: analog ch {c} sum {sum} vs {}", ch["sum"]);
            }
        }
        (a, fa) => panic!(
            "{what}: analog presence differs: ours {} ezc3d {}",
            a.is_some(),
            fa.is_some()
        ),
    }
    // Events: every ezc3d event (group and header) is in ours.
    let mut expected: Vec<(String, String, f64)> = Vec::new();
    if let Some(g) = fx.get("group_events") {
        for e in g.as_array().unwrap() {
            expected.push((
                e["label"].as_str().unwrap().into(),
                e["context"].as_str().unwrap().into(),
                f(&e["time_s"]),
            ));
        }
    }
    let n_group = expected.len();
    for e in fx["header_events"].as_array().unwrap() {
        let t = f(&e["time_s"]);
        if expected[..n_group].iter().any(|g| (g.2 - t).abs() < 1e-4) {
            continue;
        }
        expected.push((e["label"].as_str().unwrap().into(), String::new(), t));
    }
    for (label, ctx, t) in &expected {
        let hit = rec
            .events
            .iter()
            .filter(|e| &e.label == label && &e.context == ctx)
            .map(|e| (e.time_s - t).abs())
            .fold(f64::INFINITY, f64::min);
        dev.event_s = dev.event_s.max(hit);
        assert!(
            hit < 1e-6,
            "{what}: event {label}/{ctx} at {t} s missing (ours {:?})",
            rec.events
        );
    }
    assert!(rec.events.len() >= expected.len(), "{what}: events");
    dev
}

/// Runs the comparison for every fixture whose file exists under `root`. Returns the number
/// of files compared.
fn compare_all(root: &Path) -> usize {
    let mut n = 0;
    let fixtures: BTreeMap<String, Value> = all_fixtures()
        .into_iter()
        .map(|fx| (fx["file"].as_str().unwrap().to_string(), fx))
        .collect();
    for (rel, fx) in &fixtures {
        let path = root.join(rel);
        if !path.exists() {
            continue;
        }
        let res = c3d::read(&path);
        if let Some(err) = fx.get("ezc3d_error").and_then(Value::as_str) {
            if err.contains("MIPS") {
                // SGI: ezc3d cannot read it; the content equals the pc_* twin.
                let twin = rel.replace("sgi_", "pc_");
                let rec = res.unwrap_or_else(|e| panic!("{rel}: {e}"));
                let dev = compare(&rec, &fixtures[&twin], rel);
                println!("{rel} (vs {twin}): ok, {dev:?}");
                n += 1;
            } else {
                let e = res.expect_err(rel);
                println!("{rel}: rejected like ezc3d ({err}): {e}");
            }
            continue;
        }
        let rec = res.unwrap_or_else(|e| panic!("{rel}: {e}"));
        let dev = compare(&rec, fx, rel);
        println!("{rel}: ok, {dev:?}, warnings {:?}", rec.warnings);
        n += 1;
    }
    n
}

#[test]
fn committed_files_match_ezc3d() {
    let n = compare_all(&ws().join("datasets/real"));
    assert_eq!(n, 3, "the three committed Apache-2.0 files");
}

#[test]
fn shared_files_match_ezc3d() {
    let Some(root) = shared_file("") else {
        return;
    };
    let n = compare_all(&root);
    println!("read {n} C3D files from {}", root.display());
    assert!(n >= 17, "only {n} shared files compared");
}

#[test]
fn golfswing_is_rejected_with_a_clear_error() {
    let Some(path) = shared_file("c3d.org/sample13/golfswing.c3d") else {
        return;
    };
    let msg = c3d::read(&path).unwrap_err().to_string();
    assert!(
        msg.contains("golfswing.c3d") && msg.contains("ANALOG:OFFSET"),
        "{msg}"
    );
}

#[test]
fn subject_prefixes_are_stripped() {
    let rec = c3d::read(&ws().join("datasets/real/pyomeca/markers_analogs.c3d")).unwrap();
    assert_eq!(rec.subject.as_deref(), Some("Daphnee"));
    assert!(rec.labels.iter().all(|l| !l.contains(':')));
    assert!(rec.marker_index("ACRO_tip").is_some());
    assert!(rec.extra["c3d.marker_subjects"].contains("boite"));
    let ktk =
        c3d::read(&ws().join("datasets/real/kineticstoolkit/kinematics_tennis_serve.c3d")).unwrap();
    assert_eq!(ktk.subject.as_deref(), Some("Derrick"));
    assert_eq!(ktk.original_units, "m");
}

/// Vicon declares every subject but may write one subject's labels bare: bioptim_exo's F3 files
/// declare `SLT_RD` and `Table` (SUBJECTS:NAMES, LABEL_PREFIXES) and prefix only the table's
/// five markers. The bare labels are the unused declared subject's, so the trial's subject is
/// SLT_RD, as in its session's other trials (F3_dessiner_02 declares SLT_RD alone), and the
/// disagreement is warned. Files whose prefixes are all used (Martin and Kinova) or that
/// declare one subject (F0) are read as before, without the warning.
#[test]
fn bare_labels_belong_to_the_declared_subject_without_a_prefix() {
    let adl = ws().join("datasets/adl");
    let f3 = c3d::read(&adl.join("bioptim_exo/F3/F3_boire_01.c3d")).unwrap();
    assert_eq!(f3.subject.as_deref(), Some("SLT_RD"));
    let w: Vec<&String> = f3
        .warnings
        .iter()
        .filter(|w| w.starts_with("SUBJECTS:"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", f3.warnings);
    assert!(
        w[0].contains("22 labels carry no subject prefix; taken as SLT_RD's")
            && w[0].contains(
                "subject SLT_RD (22 markers, not Table (5); the prefixes alone gave Table)"
            ),
        "{}",
        w[0]
    );
    let per_marker: Vec<String> = serde_json::from_str(&f3.extra["c3d.marker_subjects"]).unwrap();
    assert_eq!(per_marker.iter().filter(|s| *s == "SLT_RD").count(), 22);
    assert_eq!(per_marker.iter().filter(|s| *s == "Table").count(), 5);
    let alone = c3d::read(&adl.join("bioptim_exo/F3/F3_dessiner_02.c3d")).unwrap();
    assert_eq!(alone.subject.as_deref(), Some("SLT_RD"));
    for (file, subject) in [
        ("bioptim_exo/F0/F0_boire_05.c3d", "SLT_RD"),
        (
            "bioptim_exo_martin/f3/kinova_martin_boire_f3_1.c3d",
            "Martin",
        ),
    ] {
        let rec = c3d::read(&adl.join(file)).unwrap();
        assert_eq!(rec.subject.as_deref(), Some(subject), "{file}");
        assert!(
            !rec.warnings.iter().any(|w| w.starts_with("SUBJECTS:")),
            "{file}: {:?}",
            rec.warnings
        );
    }
}

// ---------------------------------------------------------------- writer ----------------

/// A deterministic synthetic recording with gaps, analog data, events and a subject.
fn synthetic(n_frames: usize) -> Recording {
    let labels: Vec<String> = ["C7", "IJ", "PX", "T8", "AC"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let n_m = labels.len();
    let mut positions = Vec::with_capacity(n_frames * n_m);
    for fr in 0..n_frames {
        for m in 0..n_m {
            if (fr + 3 * m) % 17 == 0 {
                positions.push([f64::NAN; 3]);
            } else {
                let t = fr as f64 * 0.01;
                positions.push([
                    0.1 * m as f64 + 0.05 * t.sin(),
                    -0.2 + 0.01 * t,
                    1.3 + 0.001 * m as f64 * t.cos(),
                ]);
            }
        }
    }
    let nc = 3;
    let per = 10;
    let samples = (0..n_frames * per * nc)
        .map(|i| (i as f64 * 0.37).sin() * 100.0)
        .collect();
    Recording {
        format: SourceFormat::Synthetic,
        rate_hz: 100.0,
        first_frame: 7,
        original_units: "m".into(),
        subject: Some("Subj01".into()),
        trial: Some("synthetic".into()),
        labels,
        n_frames,
        positions_m: positions,
        residuals: None,
        analog: Some(Analog {
            rate_hz: 1000.0,
            labels: vec!["Fx".into(), "Fy".into(), "EMG1".into()],
            units: vec!["N".into(), "N".into(), "V".into()],
            samples,
        }),
        rigid_bodies: None,
        events: vec![
            Event {
                label: "Foot Strike".into(),
                context: "Left".into(),
                time_s: 0.25,
            },
            Event {
                label: "Foot Off".into(),
                context: "Right".into(),
                time_s: 61.5,
            },
        ],
        warnings: vec![],
        extra: BTreeMap::new(),
    }
}

fn assert_same_points(a: &Recording, b: &Recording) {
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.n_frames, b.n_frames);
    for (i, (p, q)) in a.positions_m.iter().zip(&b.positions_m).enumerate() {
        let pa = p.iter().all(|c| c.is_finite());
        let qa = q.iter().all(|c| c.is_finite());
        assert_eq!(pa, qa, "sample {i}: validity");
        if pa {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() < 1e-6, "sample {i}: {p:?} vs {q:?}");
            }
        }
    }
}

#[test]
fn writer_round_trip_in_rust() {
    let rec = synthetic(250);
    for units in [c3d::WriteUnits::Mm, c3d::WriteUnits::M] {
        let bytes = c3d::to_bytes_with(
            &rec,
            Path::new("mem.c3d"),
            &c3d::WriteOptions {
                units,
                ..Default::default()
            },
        )
        .unwrap();
        let back = c3d::parse(&bytes, Path::new("mem.c3d")).unwrap();
        assert_same_points(&rec, &back);
        assert_eq!(back.rate_hz, 100.0);
        assert_eq!(back.first_frame, 7);
        assert_eq!(back.subject.as_deref(), Some("Subj01"));
        assert_eq!(
            back.original_units,
            if units == c3d::WriteUnits::Mm {
                "mm"
            } else {
                "m"
            }
        );
        assert_eq!(back.events.len(), 2);
        for (e, g) in rec.events.iter().zip(&back.events) {
            assert_eq!((&e.label, &e.context), (&g.label, &g.context));
            assert!((e.time_s - g.time_s).abs() < 1e-5);
        }
        let (a, b) = (rec.analog.as_ref().unwrap(), back.analog.as_ref().unwrap());
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.units, b.units);
        assert_eq!(a.rate_hz, b.rate_hz);
        for (x, y) in a.samples.iter().zip(&b.samples) {
            assert!((x - y).abs() < 1e-4);
        }
        assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    }
}

#[test]
fn writer_round_trips_real_files() {
    for rel in [
        "pyomeca/markers_analogs.c3d",
        "kineticstoolkit/kinematics_tennis_serve_nan.c3d",
    ] {
        let rec = c3d::read(&ws().join("datasets/real").join(rel)).unwrap();
        let bytes = c3d::to_bytes(&rec, Path::new(rel)).unwrap();
        let back = c3d::parse(&bytes, Path::new(rel)).unwrap();
        assert_eq!(rec.labels, back.labels, "{rel}");
        assert_eq!(rec.subject, back.subject, "{rel}");
        assert_eq!(
            rec.extra.get("c3d.marker_subjects"),
            back.extra.get("c3d.marker_subjects")
        );
        assert_eq!(rec.events, back.events);
        assert_eq!(rec.n_frames, back.n_frames);
        assert_eq!(rec.n_markers(), back.n_markers());
        for (i, (p, q)) in rec.positions_m.iter().zip(&back.positions_m).enumerate() {
            let ok = match (
                p.iter().all(|c| c.is_finite()),
                q.iter().all(|c| c.is_finite()),
            ) {
                (true, true) => (0..3).all(|k| (p[k] - q[k]).abs() < 1e-6),
                (false, false) => true,
                _ => false,
            };
            assert!(ok, "{rel} sample {i}: {p:?} vs {q:?}");
        }
    }
}

fn python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("FREEXO_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let p = ws().join(".venv/bin/python");
    p.exists().then_some(p)
}

#[test]
fn ezc3d_reads_what_we_write() {
    let Some(py) = python() else {
        println!("SKIP: no FREEXO_PYTHON and no .venv");
        return;
    };
    let rec = synthetic(120);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("synthetic.c3d");
    std::fs::write(&path, c3d::to_bytes(&rec, &path).unwrap()).unwrap();
    let script = r#"
import json, sys, ezc3d, numpy as np
c = ezc3d.c3d(sys.argv[1])
P = c['parameters']
pts = c['data']['points']
an = c['data']['analogs']
ev = P['EVENT']
out = dict(
    rate=float(c['header']['points']['frame_rate']),
    first=int(c['header']['points']['first_frame']) + 1,
    labels=list(P['POINT']['LABELS']['value']),
    units=list(P['POINT']['UNITS']['value']),
    points=np.where(np.isnan(pts[:3]), None, pts[:3]).tolist(),
    analog_rate=float(c['header']['analogs']['frame_rate']),
    analog_labels=list(P['ANALOG']['LABELS']['value']),
    analog=an[0].tolist(),
    event_labels=list(ev['LABELS']['value']),
    event_contexts=list(ev['CONTEXTS']['value']),
    event_times=np.asarray(ev['TIMES']['value']).tolist(),
)
print(json.dumps(out))
"#;
    let out = std::process::Command::new(&py)
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "ezc3d failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(f(&v["rate"]), 100.0);
    assert_eq!(v["first"].as_u64(), Some(7));
    let labels: Vec<String> = v["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    let expected: Vec<String> = rec.labels.iter().map(|l| format!("Subj01:{l}")).collect();
    assert_eq!(labels, expected);
    assert_eq!(v["units"][0].as_str(), Some("mm"));
    let n_m = rec.n_markers();
    for fr in 0..rec.n_frames {
        for m in 0..n_m {
            let p = rec.positions_m[fr * n_m + m];
            for k in 0..3 {
                let e = &v["points"][k][m][fr];
                if p[k].is_finite() {
                    assert!((f(e) / 1000.0 - p[k]).abs() < 1e-6, "frame {fr} marker {m}");
                } else {
                    assert!(e.is_null(), "frame {fr} marker {m}: ezc3d not NaN");
                }
            }
        }
    }
    let a = rec.analog.as_ref().unwrap();
    assert_eq!(f(&v["analog_rate"]), 1000.0);
    assert_eq!(v["analog_labels"], serde_json::json!(a.labels));
    for c in 0..3 {
        for s in 0..a.n_samples() {
            assert!((f(&v["analog"][c][s]) - a.samples[s * 3 + c]).abs() < 1e-4);
        }
    }
    assert_eq!(
        v["event_labels"],
        serde_json::json!(["Foot Strike", "Foot Off"])
    );
    assert_eq!(v["event_contexts"], serde_json::json!(["Left", "Right"]));
    for (i, e) in rec.events.iter().enumerate() {
        let t = 60.0 * f(&v["event_times"][0][i]) + f(&v["event_times"][1][i]);
        assert!((t - e.time_s).abs() < 1e-5);
    }
}

#[test]
fn residuals_round_trip_and_negative_word_is_missing() {
    let mut rec = synthetic(40);
    let res: Vec<f32> = (0..rec.positions_m.len())
        .map(|i| (i % 200) as f32 * 0.01)
        .collect();
    rec.residuals = Some(res.clone());
    let bytes = c3d::to_bytes(&rec, Path::new("res.c3d")).unwrap();
    let back = c3d::parse(&bytes, Path::new("res.c3d")).unwrap();
    let got = back.residuals.as_ref().unwrap();
    for (i, p) in rec.positions_m.iter().enumerate() {
        if p.iter().all(|c| c.is_finite()) {
            assert!(
                (got[i] - res[i]).abs() < 0.006,
                "residual {i}: {} vs {}",
                got[i],
                res[i]
            );
        } else {
            // Written as residual word −1: missing, NaN coordinates (not zeros).
            assert!(got[i].is_nan());
            assert!(back.positions_m[i].iter().all(|c| c.is_nan()));
        }
    }
    assert!(
        rec.positions_m.iter().any(|p| p[0].is_nan()),
        "the fixture has gaps"
    );
}

/// Byte index of the data of parameter `name` of group `group_id` in a file our writer
/// made (entry: name length, group id, name, 2-byte offset, type, dimension count, data;
/// our scalars have no dimensions).
fn param_data(bytes: &[u8], group_id: u8, name: &str) -> usize {
    let mut key = vec![name.len() as u8, group_id];
    key.extend_from_slice(name.as_bytes());
    let at = bytes
        .windows(key.len())
        .position(|w| w == key.as_slice())
        .unwrap_or_else(|| panic!("parameter {name} not found"));
    at + key.len() + 2 + 1 + 1
}

fn storages() -> [(c3d::Storage, &'static str); 2] {
    [
        (c3d::Storage::Float32, "float"),
        (c3d::Storage::Int16, "int"),
    ]
}

fn written(rec: &Recording, storage: c3d::Storage) -> Vec<u8> {
    let opts = c3d::WriteOptions {
        storage,
        ..Default::default()
    };
    c3d::to_bytes_with(rec, Path::new("mem.c3d"), &opts).unwrap()
}

fn assert_same_analog(a: &Recording, b: &Recording) {
    let (a, b) = (a.analog.as_ref().unwrap(), b.analog.as_ref().unwrap());
    assert_eq!((&a.labels, a.rate_hz), (&b.labels, b.rate_hz));
    assert_eq!(a.samples, b.samples);
}

#[test]
fn int16_storage_round_trips_within_its_step() {
    let rec = synthetic(60);
    let bytes = written(&rec, c3d::Storage::Int16);
    let back = c3d::parse(&bytes, Path::new("mem.c3d")).unwrap();
    assert_eq!(back.extra["c3d.storage"], "int16");
    let step_m = back.extra["c3d.point_scale"].parse::<f64>().unwrap() * 1e-3;
    assert!(step_m > 0.0 && step_m < 1e-4, "{step_m}");
    assert_eq!(back.labels, rec.labels);
    for (p, q) in rec.positions_m.iter().zip(&back.positions_m) {
        assert_eq!(p[0].is_finite(), q[0].is_finite());
        if p[0].is_finite() {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= step_m, "{p:?} vs {q:?}");
            }
        }
    }
    let (a, b) = (rec.analog.as_ref().unwrap(), back.analog.as_ref().unwrap());
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert!((x - y).abs() <= 100.0 / 32_000.0, "{x} vs {y}");
    }
}

/// Header word 3 (analog values per frame) against ANALOG:USED × ANALOG:RATE / POINT:RATE,
/// each way round, int and float storage: the layout that fills the data section is used,
/// with a warning naming both; neither fitting is an error.
#[test]
fn analog_layout_follows_the_data_section_when_header_and_parameters_disagree() {
    // 5 points; 3 channels × 10 samples = 30 analog values per frame.
    let rec = synthetic(50);
    for (storage, name) in storages() {
        let good = written(&rec, storage);
        let truth = c3d::parse(&good, Path::new("good.c3d")).unwrap();
        assert!(
            !truth.warnings.iter().any(|w| w.contains("per frame")),
            "{name}: {:?}",
            truth.warnings
        );

        // The header is wrong: 3 values per frame (the issue's 16-for-112 shape).
        let mut bad_header = good.clone();
        bad_header[4..6].copy_from_slice(&3u16.to_le_bytes());
        let r = c3d::parse(&bad_header, Path::new("h.c3d")).unwrap();
        assert_same_points(&truth, &r);
        assert_same_analog(&truth, &r);
        let w = r.warnings.iter().find(|w| w.contains("per frame")).unwrap();
        assert!(
            w.contains("5 points and 3 analog values")
                && w.contains("5 points and 30 analog values")
                && w.contains("3 × 10")
                && w.ends_with("fits 5 points and 30 analog values per frame, which is used"),
            "{name}: {w}"
        );

        // The parameters are wrong: ANALOG:RATE = the point rate (3 × 1 values per frame).
        let mut bad_params = good.clone();
        let at = param_data(&good, 2, "RATE");
        bad_params[at..at + 4].copy_from_slice(&100f32.to_le_bytes());
        let r = c3d::parse(&bad_params, Path::new("p.c3d")).unwrap();
        assert_same_points(&truth, &r);
        assert_same_analog(&truth, &r);
        let w = r.warnings.iter().find(|w| w.contains("per frame")).unwrap();
        assert!(
            w.contains("3 × 1")
                && w.ends_with("fits 5 points and 30 analog values per frame, which is used"),
            "{name}: {w}"
        );

        // Neither: header 3, parameters 3 × 2 = 6, data 30.
        let mut neither = bad_header.clone();
        neither[at..at + 4].copy_from_slice(&200f32.to_le_bytes());
        let e = c3d::parse(&neither, Path::new("n.c3d"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("n.c3d")
                && e.contains("data layout")
                && e.contains("5 points and 3 analog values")
                && e.contains("5 points and 6 analog values")
                && e.contains("fits neither"),
            "{name}: {e}"
        );
    }
}

/// The same mechanism for the point count: header word 2 against POINT:USED.
#[test]
fn point_count_follows_the_data_section_when_header_and_parameters_disagree() {
    let rec = synthetic(50);
    for (storage, name) in storages() {
        let good = written(&rec, storage);
        let truth = c3d::parse(&good, Path::new("good.c3d")).unwrap();
        let mut bad_header = good.clone();
        bad_header[2..4].copy_from_slice(&4u16.to_le_bytes());
        let r = c3d::parse(&bad_header, Path::new("h.c3d")).unwrap();
        assert_same_points(&truth, &r);
        assert_same_analog(&truth, &r);
        assert!(
            r.warnings.iter().any(|w| w.contains("4 points and 30")
                && w.ends_with("fits 5 points and 30 analog values per frame, which is used")),
            "{name}: {:?}",
            r.warnings
        );
        let mut bad_param = good.clone();
        let at = param_data(&good, 1, "USED");
        bad_param[at..at + 2].copy_from_slice(&9i16.to_le_bytes());
        let r = c3d::parse(&bad_param, Path::new("p.c3d")).unwrap();
        assert_same_points(&truth, &r);
        assert!(
            r.warnings.iter().any(|w| w.contains("9 points and 30")
                && w.ends_with("fits 5 points and 30 analog values per frame, which is used")),
            "{name}: {:?}",
            r.warnings
        );
    }
}

#[test]
fn point_units_spellings_are_read_with_a_warning_and_unknown_units_fail() {
    for (units, stored) in [(c3d::WriteUnits::Mm, "MM"), (c3d::WriteUnits::M, "M")] {
        let rec = synthetic(20);
        let opts = c3d::WriteOptions {
            units,
            ..Default::default()
        };
        let good = c3d::to_bytes_with(&rec, Path::new("u.c3d"), &opts).unwrap();
        let truth = c3d::parse(&good, Path::new("u.c3d")).unwrap();
        let mut upper = good.clone();
        let at = param_data(&good, 1, "UNITS") + 2; // 2-D char array: 2 dimension bytes
        upper[at..at + stored.len()].copy_from_slice(stored.as_bytes());
        let r = c3d::parse(&upper, Path::new("u.c3d")).unwrap();
        assert_same_points(&truth, &r);
        assert_eq!(r.original_units, truth.original_units);
        let want = format!("POINT:UNITS = {stored:?} read as {}", truth.original_units);
        assert!(r.warnings.contains(&want), "{:?}", r.warnings);
        upper[at..at + stored.len()].copy_from_slice(&b"xx"[..stored.len()]);
        let e = c3d::parse(&upper, Path::new("u.c3d"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("u.c3d") && e.contains("POINT:UNITS"), "{e}");
    }
    for (s, name, m) in [
        ("mete", "m", 1.0),
        ("meters", "m", 1.0),
        ("Metres", "m", 1.0),
        ("millimeters", "mm", 1e-3),
        ("MILLIMETRES", "mm", 1e-3),
        ("mm", "mm", 1e-3),
        ("inches", "in", 0.0254),
    ] {
        assert_eq!(c3d::data::parse_unit(s), Some((name, m)), "{s}");
    }
    for s in ["furlong", "mmm", "me", ""] {
        assert_eq!(c3d::data::parse_unit(s), None, "{s}");
    }
}

/// Labels our writer stores twice come back unique (first keeps the label, later `~k`),
/// with the source list, the renames and one warning each in the metadata; the Parquet
/// writer refuses a recording that still repeats a label.
#[test]
fn duplicate_point_labels_are_renamed_recorded_and_never_written_twice() {
    let mut rec = synthetic(30);
    rec.labels = ["RKNE", "RANK", "RKNE", "C7", "RKNE"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let bytes = c3d::to_bytes(&rec, Path::new("dup.c3d")).unwrap();
    let raw = c3d::parse(&bytes, Path::new("dup.c3d")).unwrap();
    assert_eq!(
        raw.labels, rec.labels,
        "the C3D reader alone keeps the source's labels"
    );
    let back = freexo_pipeline::sniff::parse_bytes(&bytes, Path::new("dup.c3d")).unwrap();
    assert_eq!(back.labels, ["RKNE", "RANK", "RKNE~2", "C7", "RKNE~3"]);
    assert_same_points(
        &Recording {
            labels: back.labels.clone(),
            ..raw.clone()
        },
        &back,
    );
    let source: Vec<String> = serde_json::from_str(&back.extra["source_labels"]).unwrap();
    assert_eq!(source, rec.labels);
    let renames = back.label_renames();
    assert_eq!(renames.len(), 2);
    assert_eq!(
        (
            renames[1].index,
            renames[1].from.as_str(),
            renames[1].to.as_str()
        ),
        (4, "RKNE", "RKNE~3")
    );
    let warned: Vec<&String> = back
        .warnings
        .iter()
        .filter(|w| w.contains("renamed"))
        .collect();
    assert_eq!(warned.len(), 2, "{:?}", back.warnings);
    assert!(
        warned[0].contains("`RKNE`")
            && warned[0].contains("marker 3")
            && warned[0].contains("`RKNE~2`")
    );
    assert_eq!(
        back.duplicated_points("RKNE"),
        [
            (0, "RKNE".to_string()),
            (2, "RKNE~2".into()),
            (4, "RKNE~3".into())
        ]
    );
    assert!(back.duplicated_points("RANK").is_empty());

    // The Parquet writer's own check, whoever made the recording.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dup.parquet");
    let opts = freexo_pipeline::parquet_io::WriteOptions::new();
    let e = freexo_pipeline::parquet_io::write_markers(&raw, &out, &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dup.parquet") && e.contains("\"RKNE\"") && e.contains("markers 1 and 3"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );
    freexo_pipeline::parquet_io::write_markers(&back, &out, &opts).unwrap();
    let table = freexo_pipeline::parquet_io::read_markers(&out).unwrap();
    assert_eq!(table.labels, back.labels);
    assert_eq!(table.extra["label_renames"], back.extra["label_renames"]);
}

/// Subject-prefix stripping can make labels repeat too (`boite:X` twice); the same rule
/// applies. Different subjects' `X` keep their prefixes.
#[test]
fn prefixed_duplicates_follow_the_same_rule() {
    let mut rec = synthetic(10);
    rec.subject = None;
    rec.labels = ["boite:X", "boite:Y", "boite:X", "Daphnee:X", "Daphnee:Z"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let bytes = c3d::to_bytes(&rec, Path::new("p.c3d")).unwrap();
    let back = freexo_pipeline::sniff::parse_bytes(&bytes, Path::new("p.c3d")).unwrap();
    assert_eq!(back.labels, ["boite:X", "Y", "boite:X~2", "Daphnee:X", "Z"]);
    rec.labels = ["boite:X", "boite:Y", "boite:X"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut rec3 = rec.clone();
    rec3.positions_m = (0..30).map(|i| [i as f64 * 1e-3, 0.0, 1.0]).collect();
    let bytes = c3d::to_bytes(&rec3, Path::new("p.c3d")).unwrap();
    let back = freexo_pipeline::sniff::parse_bytes(&bytes, Path::new("p.c3d")).unwrap();
    assert_eq!(back.labels, ["X", "Y", "X~2"]);
    assert_eq!(back.subject.as_deref(), Some("boite"));
}

/// Writes the fuzz smoke seeds of the shapes above (duplicate labels; header and parameters
/// disagreeing on the layout, each way round, float and int) into `fuzz/corpus-smoke/`:
/// `cargo test -p freexo-pipeline --release --test c3d -- --ignored write_fuzz_seeds`.
#[test]
#[ignore]
fn write_fuzz_seeds() {
    let corpus = ws().join("fuzz/corpus-smoke");
    let mut rec = synthetic(8);
    rec.labels = ["RKNE", "RANK", "RKNE", "100000", "100000"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut seeds = vec![(
        "dup_labels.c3d".to_string(),
        c3d::to_bytes(&rec, Path::new("s.c3d")).unwrap(),
    )];
    for (storage, name) in storages() {
        let good = written(&synthetic(8), storage);
        let mut header = good.clone();
        header[4..6].copy_from_slice(&3u16.to_le_bytes());
        let mut param = good.clone();
        let at = param_data(&good, 2, "RATE");
        param[at..at + 4].copy_from_slice(&100f32.to_le_bytes());
        let mut points = good.clone();
        points[2..4].copy_from_slice(&4u16.to_le_bytes());
        seeds.push((format!("layout_header_analog_{name}.c3d"), header));
        seeds.push((format!("layout_param_analog_{name}.c3d"), param));
        seeds.push((format!("layout_header_points_{name}.c3d"), points));
    }
    for (name, bytes) in &seeds {
        for target in ["c3d", "sniff"] {
            if target == "sniff" && name.contains("points") {
                continue;
            }
            std::fs::write(corpus.join(target).join(name), bytes).unwrap();
        }
    }
    let csv = std::fs::read_to_string(fixture_dir().join("../nexus_small.csv"))
        .unwrap()
        .replacen("Pat:GH,,,Pat:IJ", "Pat:IJ,,,Pat:IJ", 1);
    std::fs::write(corpus.join("sniff/nexus_dup_labels.csv"), csv).unwrap();
}

/// Errors a user can act on (issue 32): a committed sample cut at test time is reported as a
/// truncated C3D with the byte offsets (not as "not a recognised format"), whether it is cut
/// inside the header, before the parameter section's first bytes, or inside the data (a
/// warning, the frames present read); a PNG renamed `.c3d` (whose byte 2 is 0x50, the C3D
/// key, too) is named by its signature; and a file's bytes appear escaped, at most 16.
#[test]
fn truncated_and_foreign_files_say_what_rules_them_out_with_byte_offsets() {
    use freexo_pipeline::sniff::parse_bytes;
    let bytes = std::fs::read(ws().join("datasets/real/pyomeca/markers_analogs.c3d")).unwrap();
    let name = Path::new("cut.c3d");
    let block = bytes[0];
    let param_at = (usize::from(block) - 1) * 512;
    let e = parse_bytes(&bytes[..300], name).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "cut.c3d: field `file length` = 300 bytes: truncated C3D: the header is the first \
             512 bytes and the parameter section (block {block}, header byte 1) starts at byte \
             offset {param_at}, but the file ends at byte offset 300"
        )
    );
    let e = parse_bytes(&bytes[..param_at + 2], name)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        format!(
            "cut.c3d: field `file length` = {n} bytes: truncated C3D: the parameter section \
             (block {block}, header byte 1) starts at byte offset {param_at}, but the file ends \
             at byte offset {n}",
            n = param_at + 2
        )
    );
    // Two bytes are enough to be recognised as a C3D; one is not (nor is it anything else).
    assert!(
        parse_bytes(&bytes[..2], name)
            .unwrap_err()
            .to_string()
            .contains("truncated C3D")
    );
    assert!(
        parse_bytes(&bytes[..1], name)
            .unwrap_err()
            .to_string()
            .contains("not a C3D: it has 1 byte")
    );
    // Cut inside the data: the frames present are read, with a warning saying where.
    let full = c3d::parse(&bytes, name).unwrap();
    let cut = &bytes[..bytes.len() * 7 / 10];
    let r = parse_bytes(cut, name).unwrap();
    assert!(r.n_frames < full.n_frames && r.n_frames > 0);
    let w = r
        .warnings
        .iter()
        .find(|w| w.starts_with("truncated C3D: "))
        .unwrap();
    assert!(
        w.contains(&format!("the header announces {} frames", full.n_frames))
            && w.ends_with(&format!(
                "but the file ends at byte offset {}: {} frames read",
                cut.len(),
                r.n_frames
            )),
        "{w}"
    );
    // A PNG renamed .c3d: 0x89 'P' are a plausible C3D start; the PNG signature rules it out.
    let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x02\x00\0\0\x01\x80\x08\x06".to_vec();
    png.extend((0..3000u32).map(|i| (i * 7919 % 251) as u8));
    let e = parse_bytes(&png, Path::new("photo.c3d"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "photo.c3d: field `file content` = \"\\x89PNG\\r\\n\\x1a\\n\\0\\0\\0\\rIHDR\"…: not a mocap \
         recording: bytes 1–8 are the signature of a PNG image (freexo reads C3D, Vicon Nexus \
         CSV, TRC, Motive CSV, Qualisys TSV)"
    );
    let e = c3d::parse(&png, Path::new("photo.c3d"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a C3D: bytes 1–8 are the signature of a PNG image"),
        "{e}"
    );
    // Any other binary: the byte that rules out a C3D, the bytes escaped, at most 16.
    let junk: Vec<u8> = (0..600u32).map(|i| (i * 131 % 256) as u8).collect();
    let e = parse_bytes(&junk, name).unwrap_err().to_string();
    assert!(
        e.contains("not a C3D: byte 2 is 0x83, a C3D has 0x50 ('P') there"),
        "{e}"
    );
    assert!(e.contains("= \"\\0\\x83\\x06\\x89"), "{e}");
    assert!(!e.chars().any(|c| c.is_control()), "raw bytes in {e:?}");
    let shown = e.split('"').nth(1).unwrap();
    let mut n_bytes = 0;
    let mut chars = shown.chars();
    while let Some(c) = chars.next() {
        if c == '\\' && chars.next() == Some('x') {
            chars.nth(1);
        }
        n_bytes += 1;
    }
    assert_eq!(n_bytes, 16, "{shown}");
    assert!(e.contains(&format!("{shown}\"…")), "{e}");
}

/// A warning quotes the file's bytes escaped and at most 16 of them (`error::shown_bytes`):
/// c3d.org's SGI sample holds two truncated parameters whose names are binary.
#[test]
fn truncated_parameter_names_are_shown_escaped() {
    let Some(p) = shared_file("c3d.org/sample02/sgi_real.c3d") else {
        return;
    };
    let rec = c3d::read(&p).unwrap();
    let w: Vec<&String> = rec
        .warnings
        .iter()
        .filter(|w| w.contains("is truncated; ignored"))
        .collect();
    assert_eq!(w.len(), 2, "{:?}", rec.warnings);
    for w in w {
        assert!(
            w.chars()
                .all(|c| (c.is_ascii() && !c.is_ascii_control()) || c == '…'),
            "{w}"
        );
    }
}
