//! `freexo convert`: discovery, outputs, report, exit code, resumability, partitioning,
//! presets, determinism across `--jobs`.

use freexo_pipeline::batch::{MaxFailed, Status};
use freexo_pipeline::commands::convert::{Args, Config, convert};
use freexo_pipeline::parquet_io;
use freexo_pipeline::presets::ResolvedPreset;
use freexo_pipeline::schema::keys;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn args(inputs: Vec<PathBuf>, out: &Path) -> Args {
    Args {
        inputs,
        out: out.to_path_buf(),
        jobs: Some(2),
        partition: false,
        overwrite: false,
        markers: None,
        quiet: true,
        fsync: false,
        motive_up: Default::default(),
        zstd_level: 3,
        failures: Default::default(),
    }
}

/// A folder with every fixture, one junk file that is skipped by discovery, and (when
/// `bad`) one file that looks like a TRC but is broken.
fn input_dir(bad: bool) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("sub")).unwrap();
    for e in std::fs::read_dir(fixtures()).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, dir.path().join("sub").join(p.file_name().unwrap())).unwrap();
        }
    }
    std::fs::write(dir.path().join("notes.txt"), "not mocap").unwrap();
    if bad {
        std::fs::write(dir.path().join("broken.trc"), "PathFileType\t4\nDataRate\n").unwrap();
    }
    dir
}

fn parquet_files(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

#[test]
fn converts_a_tree_mirrors_folders_and_reports() {
    let input = input_dir(false);
    let out = tempfile::tempdir().unwrap();
    let cfg = Config::from_args(&args(vec![input.path().into()], out.path())).unwrap();
    let report = convert(&cfg, &[input.path().into()]).unwrap();
    assert_eq!(
        (report.n_ok, report.n_failed),
        (5, 0),
        "{}",
        report.summary_table()
    );
    assert_eq!(report.exit_code(MaxFailed::default()), 0);
    for name in [
        "nexus_small",
        "arm_comma_m",
        "motive_take",
        "qtm_with_header",
        "qtm_no_header",
    ] {
        assert!(
            out.path()
                .join("sub")
                .join(format!("{name}.parquet"))
                .is_file(),
            "{name}"
        );
    }
    let r = parquet_io::read_markers(&out.path().join("sub/motive_take.parquet")).unwrap();
    assert_eq!(r.labels, ["RSHO", "RELB", "Unlabeled 2011"]);
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("convert-report.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["n_ok"], 5);
    assert_eq!(
        json["files"].as_array().unwrap().len(),
        5,
        "notes.txt is not an input"
    );
    assert!(
        parquet_files(out.path())
            .iter()
            .all(|p| !p.to_string_lossy().contains(".part")),
        "no temporary file left"
    );
}

#[test]
fn same_stem_inputs_keep_their_extension() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        fixtures().join("arm_comma_m.trc"),
        dir.path().join("t1.trc"),
    )
    .unwrap();
    std::fs::copy(
        fixtures().join("nexus_small.csv"),
        dir.path().join("t1.csv"),
    )
    .unwrap();
    let out = tempfile::tempdir().unwrap();
    let cfg = Config::from_args(&args(vec![dir.path().into()], out.path())).unwrap();
    let report = convert(&cfg, &[dir.path().into()]).unwrap();
    assert_eq!(report.n_ok, 2);
    assert!(out.path().join("t1.trc.parquet").is_file());
    assert!(out.path().join("t1.csv.parquet").is_file());
}

#[test]
fn resumes_skips_up_to_date_and_redoes_changed_sources() {
    let input = input_dir(false);
    let out = tempfile::tempdir().unwrap();
    let a = args(vec![input.path().into()], out.path());
    let cfg = Config::from_args(&a).unwrap();
    assert_eq!(convert(&cfg, &a.inputs).unwrap().n_ok, 5);
    let second = convert(&cfg, &a.inputs).unwrap();
    assert_eq!((second.n_ok, second.n_skipped), (0, 5));
    // A changed source is converted again; the others stay skipped.
    let trc = input.path().join("sub/arm_comma_m.trc");
    let text = std::fs::read_to_string(&trc)
        .unwrap()
        .replace("0.302", "0.303");
    std::fs::write(&trc, text).unwrap();
    let third = convert(&cfg, &a.inputs).unwrap();
    assert_eq!((third.n_ok, third.n_skipped), (1, 4));
    let r = parquet_io::read_markers(&out.path().join("sub/arm_comma_m.parquet")).unwrap();
    assert_eq!(r.position(2, 1), Some([0.303, -0.12, 1.15]));
    // --overwrite redoes everything.
    let cfg = Config::from_args(&Args {
        overwrite: true,
        ..a.clone()
    })
    .unwrap();
    assert_eq!(convert(&cfg, &a.inputs).unwrap().n_ok, 5);
}

#[test]
fn partition_writes_hive_folders() {
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![
        fixtures().join("motive_take.csv"),
        fixtures().join("arm_comma_m.trc"),
    ];
    let cfg = Config::from_args(&Args {
        partition: true,
        ..args(inputs.clone(), out.path())
    })
    .unwrap();
    let report = convert(&cfg, &inputs).unwrap();
    assert_eq!(report.n_ok, 2);
    assert!(
        out.path()
            .join("markers/subject=Pat/trial=motive_take/motive_take.parquet")
            .is_file()
    );
    assert!(
        out.path()
            .join("markers/subject=unknown/trial=arm_comma_m/arm_comma_m.parquet")
            .is_file()
    );
    // Resumable in partition mode too.
    assert_eq!(convert(&cfg, &inputs).unwrap().n_skipped, 2);
}

#[test]
fn preset_is_resolved_and_recorded() {
    let out = tempfile::tempdir().unwrap();
    let user = out.path().join("lab.toml");
    std::fs::write(&user, "name = \"lab\"\n[roles]\nshoulder = [\"ACRO\", \"RSHO\"]\nelbow = \"RELB\"\nwrist = \"RWRA\"\n").unwrap();
    let inputs = vec![fixtures().join("motive_take.csv")];
    let a = Args {
        markers: Some(user.display().to_string()),
        ..args(inputs.clone(), &out.path().join("o"))
    };
    let cfg = Config::from_args(&a).unwrap();
    assert_eq!(convert(&cfg, &inputs).unwrap().n_ok, 1);
    let meta = parquet_io::read_metadata(&out.path().join("o/motive_take.parquet")).unwrap();
    let p = ResolvedPreset::from_metadata(&meta).unwrap();
    assert_eq!(p.name, "lab");
    assert_eq!(p.label("shoulder"), Some("RSHO"));
    assert_eq!(p.label("elbow"), Some("RELB"));
    assert_eq!(p.missing, ["wrist"]);
    // Unknown preset names are a usage error before any file is touched.
    let e = Config::from_args(&Args {
        markers: Some("nope".into()),
        ..a
    })
    .unwrap_err();
    assert!(e.to_string().contains("isb"), "{e}");
}

#[test]
fn one_and_two_jobs_write_identical_files() {
    let input = input_dir(false);
    let (o1, o2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (o, j) in [(&o1, 1), (&o2, 2)] {
        let a = Args {
            jobs: Some(j),
            ..args(vec![input.path().into()], o.path())
        };
        convert(&Config::from_args(&a).unwrap(), &a.inputs).unwrap();
    }
    let f1: Vec<_> = parquet_files(o1.path())
        .into_iter()
        .filter(|p| p.extension().unwrap() == "parquet")
        .collect();
    // The fixtures' marker tables, plus the Motive fixture's rigid-body table.
    assert_eq!(f1.len(), 6, "{f1:?}");
    assert!(
        f1.iter()
            .any(|p| p.to_string_lossy().ends_with(".rigid_bodies.parquet"))
    );
    for p in f1 {
        let q = o2.path().join(p.strip_prefix(o1.path()).unwrap());
        assert_eq!(
            std::fs::read(&p).unwrap(),
            std::fs::read(&q).unwrap(),
            "{}",
            p.display()
        );
    }
}

#[test]
fn binary_exits_3_on_a_bad_file_and_converts_the_rest() {
    let input = input_dir(true);
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_freexo"))
        .args(["convert", "--jobs", "2", "-o"])
        .arg(out.path())
        .arg(input.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("FAILED") && stderr.contains("broken.trc"),
        "{stderr}"
    );
    assert!(stderr.contains("5 ok, 0 skipped, 1 failed"), "{stderr}");
    assert!(
        stderr.contains("1 of 6 files failed, more than --max-failed 0 allows: exit 3"),
        "{stderr}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("convert-report.json")).unwrap(),
    )
    .unwrap();
    let failed: Vec<_> = json["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["status"] == "failed")
        .collect();
    assert_eq!(failed.len(), 1);
    assert!(
        failed[0]["message"]
            .as_str()
            .unwrap()
            .contains("TRC header"),
        "{:?}",
        failed[0]
    );
    assert!(
        !out.path().join("broken.parquet").exists(),
        "no output for the failed file"
    );
    // Plain progress lines (stderr is not a TTY here).
    assert!(stderr.contains("[1/6]"), "{stderr}");
}

/// The exit rule (docs/convert.md#exit-status): 0 when the failed files are within
/// `--max-failed` (a count or a percentage of the inputs), 3 when more failed (the batch
/// finished, the failed file still named), 1 when the job itself failed, 2 for a bad value.
#[test]
fn max_failed_sets_the_exit_code_and_bad_values_are_usage_errors() {
    let input = input_dir(true);
    let out = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_freexo"))
            .args(["convert", "--quiet", "-o"])
            .arg(out)
            .arg(input.path())
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    // 1 of 6 inputs fails: 16.7 %.
    for (tolerance, code) in [("0", 3), ("1", 0), ("16%", 3), ("17%", 0), ("100%", 0)] {
        let (got, stderr) = run(&["--max-failed", tolerance], out.path());
        assert_eq!(got, Some(code), "--max-failed {tolerance}: {stderr}");
        assert!(stderr.contains("broken.trc"), "{stderr}");
        let verdict = if code == 0 { "within" } else { "more than" };
        assert!(
            stderr.contains(&format!(
                "1 of 6 files failed, {verdict} --max-failed {tolerance}"
            )),
            "{stderr}"
        );
    }
    for bad in ["-1", "abc", "150%", "2.5"] {
        let (got, stderr) = run(&["--max-failed", bad], out.path());
        assert_eq!(got, Some(2), "--max-failed {bad}: {stderr}");
        assert!(
            stderr.contains(&format!("`{bad}`: expected a count of files")),
            "{stderr}"
        );
    }
    // The job itself failing (an output folder that cannot be created) is 1, whatever the
    // tolerance.
    let file = out.path().join("a-file");
    std::fs::write(&file, "").unwrap();
    let (got, stderr) = run(&["--max-failed", "100%"], &file.join("out"));
    assert_eq!(got, Some(1), "{stderr}");
}

#[test]
fn real_set_converts_every_file_but_the_malformed_golfswing_and_the_empty_motive_export() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/datasets/real");
    if !root.exists() {
        eprintln!("SKIP: {} absent", root.display());
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let cfg = Config::from_args(&args(vec![root.clone()], out.path())).unwrap();
    let report = convert(&cfg, &[root]).unwrap();
    assert_eq!(
        report.files.len(),
        30,
        "all 30 real files (25 + qtm/ 2 + motive/ 3) are discovered by content"
    );
    // Two real files are refused on purpose: a C3D whose parameter section is malformed,
    // and a Motive export holding only Frame and Time (issue 18).
    let must_fail = ["golfswing.c3d", "ha5dzs_default_no_assets_v123.csv"];
    for f in &report.files {
        if must_fail.iter().any(|n| f.input.ends_with(n)) {
            assert_eq!(f.status, Status::Failed, "{} must fail", f.input.display());
        } else {
            assert_eq!(f.status, Status::Ok, "{}: {}", f.input.display(), f.message);
        }
    }
    let empty = report
        .files
        .iter()
        .find(|f| f.input.ends_with(must_fail[1]))
        .unwrap();
    assert!(
        empty.message.contains("no marker or rigid-body"),
        "{}",
        empty.message
    );
    let meta = parquet_io::read_metadata(
        &out.path()
            .join("abdn_techforparalysis/NewSession104_abduction.csv.parquet"),
    )
    .unwrap();
    assert_eq!(meta[keys::SUBJECT], "New Patient 1");
    // C3D: markers round-trip exactly through Parquet; analog goes to its own file.
    let dir = out.path().join("abdn_techforparalysis");
    let src = freexo_pipeline::sniff::read(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/datasets/real/abdn_techforparalysis/NewSession104_abduction.c3d"),
    )
    .unwrap();
    let back = parquet_io::read_markers(&dir.join("NewSession104_abduction.c3d.parquet")).unwrap();
    assert_eq!(back.labels, src.labels);
    assert_eq!(back.n_frames, src.n_frames);
    for (p, q) in back.positions_m.iter().zip(&src.positions_m) {
        assert!(
            p.iter()
                .zip(q)
                .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()))
        );
    }
    let analog =
        parquet_io::read_analog(&dir.join("NewSession104_abduction.c3d.analog.parquet")).unwrap();
    let a = src.analog.as_ref().unwrap();
    assert_eq!(
        (analog.rate_hz, analog.labels.len()),
        (a.rate_hz, a.labels.len())
    );
    assert_eq!(analog.samples.len(), a.samples.len());
    assert!(
        analog
            .samples
            .iter()
            .zip(&a.samples)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    );
}

/// `--motive-up z` keeps a Z-up Motive export's axes, and changing it (or the preset) redoes
/// an otherwise up-to-date output; the same settings again skip it.
#[test]
fn motive_up_axis_and_changed_settings_redo_the_file() {
    use freexo_pipeline::text::motive::MotiveUp;
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![fixtures().join("motive_take.csv")];
    let out_file = out.path().join("motive_take.parquet");
    let run = |up: MotiveUp, markers: Option<&str>| {
        let a = Args {
            motive_up: up,
            markers: markers.map(str::to_string),
            ..args(inputs.clone(), out.path())
        };
        let r = convert(&Config::from_args(&a).unwrap(), &inputs).unwrap();
        (r.n_ok, r.n_skipped)
    };
    assert_eq!(run(MotiveUp::Y, None), (1, 0));
    let y = parquet_io::read_markers(&out_file).unwrap();
    assert_eq!(run(MotiveUp::Y, None), (0, 1), "same settings: skipped");
    assert_eq!(run(MotiveUp::Z, None), (1, 0), "another up axis: redone");
    let z = parquet_io::read_markers(&out_file).unwrap();
    assert_eq!(run(MotiveUp::Z, None), (0, 1));
    assert_eq!(run(MotiveUp::Z, Some("isb")), (1, 0), "a preset: redone");
    // Y-up reading rotated (x, y, z) to (x, −z, y); Z-up reading kept the file's axes.
    let mut compared = 0;
    for f in 0..y.n_frames {
        for m in 0..y.labels.len() {
            if let (Some(a), Some(b)) = (y.position(f, m), z.position(f, m)) {
                assert_eq!(a, [b[0], -b[2], b[1]]);
                compared += 1;
            }
        }
    }
    assert!(compared > 0);
    let meta = parquet_io::read_metadata(&out_file).unwrap();
    assert!(
        meta[keys::EXTRA].contains(MotiveUp::Z.axis_change()),
        "{}",
        meta[keys::EXTRA]
    );
    assert!(meta[keys::CONVERT_SETTINGS].contains("\"motive_up\":\"z\""));
}

/// `--zstd-level` changes the bytes, not the data.
#[test]
fn zstd_level_changes_size_not_data() {
    let inputs = vec![fixtures().join("nexus_small.csv")];
    let convert_at = |level: i32| {
        let out = tempfile::tempdir().unwrap();
        let a = Args {
            zstd_level: level,
            ..args(inputs.clone(), out.path())
        };
        assert_eq!(
            convert(&Config::from_args(&a).unwrap(), &inputs)
                .unwrap()
                .n_ok,
            1
        );
        let p = out.path().join("nexus_small.parquet");
        (
            std::fs::metadata(&p).unwrap().len(),
            parquet_io::read_markers(&p).unwrap(),
            out,
        )
    };
    let (fast_bytes, fast, _a) = convert_at(1);
    let (small_bytes, small, _b) = convert_at(19);
    assert_ne!(fast_bytes, small_bytes);
    assert_eq!(fast.labels, small.labels);
    assert!(
        fast.positions_m
            .iter()
            .zip(&small.positions_m)
            .all(|(a, b)| a == b || (a[0].is_nan() && b[0].is_nan()))
    );
}

/// A small C3D recording of subject `subject`, 2 markers × 20 frames offset by `dx_m`, with
/// one analog channel; returns its bytes.
fn small_c3d(subject: &str, dx_m: f64) -> Vec<u8> {
    use freexo_pipeline::recording::{Analog, Recording, SourceFormat};
    let n = 20;
    let rec = Recording {
        format: SourceFormat::Synthetic,
        rate_hz: 100.0,
        first_frame: 1,
        original_units: "m".into(),
        subject: Some(subject.into()),
        trial: None,
        labels: vec!["IJ".into(), "C7".into()],
        n_frames: n,
        positions_m: (0..2 * n)
            .map(|i| [dx_m + i as f64 * 1e-3, 0.1, 1.2])
            .collect(),
        residuals: None,
        analog: Some(Analog {
            rate_hz: 200.0,
            labels: vec!["Fz".into()],
            units: vec!["N".into()],
            samples: (0..2 * n).map(|i| dx_m + i as f64).collect(),
        }),
        rigid_bodies: None,
        events: vec![],
        warnings: vec![],
        extra: Default::default(),
    };
    freexo_pipeline::c3d::to_bytes(&rec, Path::new("small.c3d")).unwrap()
}

fn sha_of(path: &Path) -> String {
    freexo_pipeline::batch::sha256_hex(&std::fs::read(path).unwrap())
}

fn meta(path: &Path, key: &str) -> String {
    parquet_io::read_metadata(path).unwrap()[key].clone()
}

/// `freexo convert a/trial.c3d b/trial.c3d -o OUT`: two recordings, two sets of outputs,
/// each with its own source's sha256 (they used to overwrite each other).
#[test]
fn same_named_files_of_two_folders_get_their_own_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        dir.path().join("a/trial.c3d"),
        dir.path().join("b/trial.c3d"),
    );
    for (p, dx) in [(&a, 0.0), (&b, 0.5)] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, small_c3d("S", dx)).unwrap();
    }
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![a.clone(), b.clone()];
    let cfg = Config::from_args(&args(inputs.clone(), out.path())).unwrap();
    let report = convert(&cfg, &inputs).unwrap();
    assert_eq!(
        (report.n_ok, report.n_failed),
        (2, 0),
        "{}",
        report.summary_table()
    );
    for (src, sub) in [(&a, "a"), (&b, "b")] {
        for name in ["trial.parquet", "trial.analog.parquet"] {
            let o = out.path().join(sub).join(name);
            assert_eq!(
                meta(&o, keys::SOURCE_SHA256),
                sha_of(src),
                "{}",
                o.display()
            );
        }
    }
    assert_ne!(sha_of(&a), sha_of(&b));
    // Resumable: both skipped, each against its own source.
    let again = convert(&cfg, &inputs).unwrap();
    assert_eq!(again.n_skipped, 2);
}

/// `--partition` with one subject's same-named trial in two session folders.
#[test]
fn partition_keeps_same_named_trials_of_two_sessions_apart() {
    let dir = tempfile::tempdir().unwrap();
    let s1 = dir.path().join("S/session1/walk.c3d");
    let s2 = dir.path().join("S/session2/walk.c3d");
    for (p, dx) in [(&s1, 0.0), (&s2, 0.25)] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, small_c3d("Pat", dx)).unwrap();
    }
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![dir.path().join("S")];
    let cfg = Config::from_args(&Args {
        partition: true,
        ..args(inputs.clone(), out.path())
    })
    .unwrap();
    let report = convert(&cfg, &inputs).unwrap();
    assert_eq!(
        (report.n_ok, report.n_failed),
        (2, 0),
        "{}",
        report.summary_table()
    );
    for (src, name) in [
        (&s1, "session1__walk.parquet"),
        (&s2, "session2__walk.parquet"),
    ] {
        for table in ["markers", "analog"] {
            let o = out
                .path()
                .join(table)
                .join("subject=Pat/trial=walk")
                .join(name);
            assert_eq!(
                meta(&o, keys::SOURCE_SHA256),
                sha_of(src),
                "{}",
                o.display()
            );
        }
    }
    assert_eq!(
        parquet_files(out.path()).len(),
        5,
        "4 tables and the report"
    );
}

/// A collision the mapping cannot avoid (`t.analog.c3d`'s markers file is `t.c3d`'s analog
/// file) is a per-file error, found before anything is written.
#[test]
fn a_remaining_output_collision_is_a_per_file_error() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.c3d"), small_c3d("S", 0.0)).unwrap();
    std::fs::write(dir.path().join("t.analog.c3d"), small_c3d("S", 1.0)).unwrap();
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![dir.path().into()];
    let cfg = Config::from_args(&args(inputs.clone(), out.path())).unwrap();
    let report = convert(&cfg, &inputs).unwrap();
    assert_eq!(
        (report.n_ok, report.n_failed),
        (1, 1),
        "{}",
        report.summary_table()
    );
    let failed = report
        .files
        .iter()
        .find(|f| f.status == Status::Failed)
        .unwrap();
    assert!(
        failed.input.ends_with("t.c3d"),
        "inputs are sorted: t.analog.c3d first"
    );
    assert!(
        failed.message.contains("t.analog.parquet") && failed.message.contains("t.analog.c3d"),
        "{}",
        failed.message
    );
    let o = out.path().join("t.analog.parquet");
    assert_eq!(
        meta(&o, keys::SOURCE_SHA256),
        sha_of(&dir.path().join("t.analog.c3d"))
    );
    assert!(!out.path().join("t.parquet").exists());
}

/// An output written from another source is never overwritten without `--overwrite`, and
/// never taken for up to date, even when that source has the same bytes.
#[test]
fn an_output_of_another_source_is_never_overwritten_or_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (
        dir.path().join("a/trial.c3d"),
        dir.path().join("b/trial.c3d"),
    );
    for p in [&a, &b] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, small_c3d("S", 0.0)).unwrap();
    }
    assert_eq!(sha_of(&a), sha_of(&b));
    let out = tempfile::tempdir().unwrap();
    let first = Config::from_args(&args(vec![a.clone()], out.path())).unwrap();
    assert_eq!(convert(&first, std::slice::from_ref(&a)).unwrap().n_ok, 1);
    let markers = out.path().join("trial.parquet");
    let before = std::fs::read(&markers).unwrap();
    let second = Config::from_args(&args(vec![b.clone()], out.path())).unwrap();
    let report = convert(&second, std::slice::from_ref(&b)).unwrap();
    assert_eq!((report.n_failed, report.n_skipped), (1, 0));
    let msg = &report.files[0].message;
    assert!(
        msg.contains("trial.parquet")
            && msg.contains(&a.display().to_string())
            && msg.contains("--overwrite"),
        "{msg}"
    );
    assert_eq!(std::fs::read(&markers).unwrap(), before, "untouched");
    let forced = Config::from_args(&Args {
        overwrite: true,
        ..args(vec![b.clone()], out.path())
    })
    .unwrap();
    assert_eq!(convert(&forced, std::slice::from_ref(&b)).unwrap().n_ok, 1);
    assert_eq!(meta(&markers, keys::SOURCE_PATH), b.display().to_string());
}

/// A `--markers` role whose label the source gives to two points is an error naming both.
#[test]
fn a_preset_role_on_a_duplicated_label_names_both_points() {
    let dir = tempfile::tempdir().unwrap();
    let csv = std::fs::read_to_string(fixtures().join("nexus_small.csv"))
        .unwrap()
        .replacen("Pat:GH,,,Pat:IJ", "Pat:IJ,,,Pat:IJ", 1);
    let src = dir.path().join("dup.csv");
    std::fs::write(&src, csv).unwrap();
    let out = tempfile::tempdir().unwrap();
    let cfg = Config::from_args(&Args {
        markers: Some("isb".into()),
        ..args(vec![src.clone()], out.path())
    })
    .unwrap();
    let report = convert(&cfg, std::slice::from_ref(&src)).unwrap();
    assert_eq!(report.n_failed, 1);
    let msg = &report.files[0].message;
    assert!(
        msg.contains("role `IJ`")
            && msg.contains("marker 1 (`IJ`)")
            && msg.contains("marker 3 (`IJ~2`)"),
        "{msg}"
    );
    assert!(
        parquet_files(out.path())
            .iter()
            .all(|p| !p.ends_with("dup.parquet"))
    );
    // Without the preset the file converts, renamed and recorded.
    let cfg = Config::from_args(&args(vec![src.clone()], out.path())).unwrap();
    assert_eq!(convert(&cfg, std::slice::from_ref(&src)).unwrap().n_ok, 1);
    let rec = parquet_io::read_markers(&out.path().join("dup.parquet")).unwrap();
    assert_eq!(rec.labels, ["IJ", "C7", "IJ~2"]);
    assert_eq!(rec.label_renames().len(), 1);
}
