//! `freexo synth` → files → `freexo angles` end to end, and the real ISB / Plug-in Gait trials
//! in `../shared` when present (skipped with a message otherwise).

use freexo_core::human::Side;
use freexo_pipeline::angles::{AnglesOptions, AnglesTable};
use freexo_pipeline::batch::{self, BatchConfig, Progress};
use freexo_pipeline::commands::angles::{accept, run_inputs};
use freexo_pipeline::commands::synth::write_all;
use freexo_pipeline::synth::{SynthConfig, generate};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared")
}

fn angles_of(inputs: &[PathBuf], out: &Path, side: Side) -> Vec<AnglesTable> {
    let found = batch::discover(inputs, accept).unwrap();
    let cfg = BatchConfig::new("angles", out.to_path_buf()).progress(Progress::Quiet);
    let opts = AnglesOptions {
        side,
        ..AnglesOptions::default()
    };
    let report = run_inputs(&cfg, &found, &Default::default(), None, &opts);
    print!("{}", report.summary_table());
    assert_eq!(report.n_failed, 0, "{}", report.summary_table());
    report.write_json(&cfg).unwrap();
    assert!(cfg.report_path().exists());
    report
        .files
        .iter()
        .map(|f| AnglesTable::read_parquet(&f.outputs[0]).unwrap())
        .collect()
}

fn range(v: &[Option<f64>]) -> (f64, f64) {
    v.iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

#[test]
fn synth_files_to_angles_match_truth() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SynthConfig::default().noise_free();
    write_all(&cfg, dir.path()).unwrap();
    let trials = generate(&cfg);
    for (fmt, tol) in [("c3d", 2e-4), ("nexus_csv", 2e-4)] {
        let out = dir.path().join(format!("angles_{fmt}"));
        let tables = angles_of(&[dir.path().join(fmt)], &out, Side::Right);
        assert_eq!(tables.len(), trials.len());
        let mut worst = 0.0f64;
        for a in &tables {
            let t = trials
                .iter()
                .find(|t| t.recording.trial.as_deref() == Some(a.meta.trial.as_str()))
                .unwrap_or_else(|| panic!("trial {}", a.meta.trial));
            assert!(
                a.meta.oc_trials.iter().all(|n| n.contains("calibration")),
                "{:?}",
                a.meta.oc_trials
            );
            assert!(a.meta.scaling.is_some());
            for (c, tr) in [
                (&a.phi_po, &t.truth.phi_po),
                (&a.phi_az, &t.truth.phi_az),
                (&a.phi_ed, &t.truth.phi_ed),
                (&a.phi_pr, &t.truth.phi_pr),
            ] {
                for (x, y) in c.iter().zip(tr) {
                    worst = worst.max((x.unwrap() - y).abs());
                }
            }
        }
        println!("{fmt}: worst |angle − truth| = {worst:.2e} rad (file storage rounding)");
        assert!(worst < tol, "{fmt}: {worst}");
    }
}

#[test]
fn bad_inputs_fail_per_file_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SynthConfig::default().noise_free();
    write_all(&cfg, dir.path()).unwrap();
    // a recording without thorax markers: its own error, the others still succeed
    let mut t = generate(&cfg).remove(1);
    t.recording.labels[0] = "XX".into();
    let bad = dir.path().join("c3d/session1/broken.c3d");
    std::fs::write(
        &bad,
        freexo_pipeline::c3d::to_bytes(&t.recording, &bad).unwrap(),
    )
    .unwrap();
    let found = batch::discover(&[dir.path().join("c3d")], accept).unwrap();
    let out = dir.path().join("out");
    let bcfg = BatchConfig::new("angles", out.clone()).progress(Progress::Quiet);
    let report = run_inputs(
        &bcfg,
        &found,
        &Default::default(),
        None,
        &AnglesOptions::default(),
    );
    assert_eq!(report.n_failed, 1, "{}", report.summary_table());
    let msg = &report
        .files
        .iter()
        .find(|f| f.input == bad)
        .unwrap()
        .message;
    assert!(msg.contains("IJ"), "{msg}");
    assert!(
        !out.join("session1/broken.angles.parquet").exists(),
        "no partial output"
    );
}

#[test]
fn real_isb_trials_end_to_end() {
    let d = shared().join("datasets/real/abdn_techforparalysis");
    if !d.exists() {
        println!("SKIP: {} not present", d.display());
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let inputs = vec![
        d.join("NewSession104_abduction.c3d"),
        d.join("NewSession109_protraction_retraction.c3d"),
    ];
    let tables = angles_of(&inputs, out.path(), Side::Right);
    for a in &tables {
        let oc = &a.meta.oc;
        let fit = oc.fit.as_ref();
        println!(
            "{}: Oc {:?} m ({:?}), r_cs {:.4} m, |Oc−SC| median {:.1} mm, fit coverage {:.4}, rms {:.1} mm, oc trials {:?}",
            a.meta.trial,
            oc.oc_m.map(|v| (v * 1e4).round() / 1e4),
            oc.source,
            oc.r_cs_m,
            oc.sc_distance_median_m.unwrap_or(f64::NAN) * 1e3,
            fit.map_or(f64::NAN, |f| f.coverage),
            fit.map_or(f64::NAN, |f| f.rms_residual_m * 1e3),
            a.meta.oc_trials
        );
        for (name, c) in [
            ("phi_po", &a.phi_po),
            ("phi_az", &a.phi_az),
            ("phi_ed", &a.phi_ed),
            ("phi_pr", &a.phi_pr),
            ("theta_b6", &a.theta_b[5]),
            ("theta_b7", &a.theta_b[6]),
        ] {
            let (lo, hi) = range(c);
            println!("  {name}: {lo:.3} … {hi:.3} rad");
        }
        println!(
            "  {}",
            a.meta
                .methods
                .get("baseline_residual")
                .cloned()
                .unwrap_or_default()
        );
        let missing = a.missing_landmarks.iter().filter(|m| **m).count();
        println!("  frames {} (missing landmarks {missing})", a.frame.len());
        // both trials are one session (same folder): one Oc for both
        assert_eq!(a.meta.oc_trials.len(), 2);
        let (lo, hi) = range(&a.phi_po);
        assert!(
            lo >= 0.0 && hi <= std::f64::consts::PI && hi > 0.5,
            "po {lo} {hi}"
        );
        assert!(oc.r_cs_m > 0.03 && oc.r_cs_m < 0.4, "r_cs {}", oc.r_cs_m);
        // The Oc gate on real files: the pooled fit passes coverage (0.059) and residual
        // (1.4 mm) but lies 125 mm from SC, which no girdle centre does: rejected, SC used,
        // and said so.
        assert_eq!(oc.source, freexo_core::human::OcSource::ScFallback);
        assert!(
            a.meta
                .warnings
                .iter()
                .any(|w| w.starts_with("Oc: sphere fit rejected (|Oc − SC| 0.12")
                    && w.ends_with("> 0.04 m), SC used")),
            "{:?}",
            a.meta.warnings
        );
    }
    assert_eq!(
        tables[0].meta.oc.oc_m, tables[1].meta.oc.oc_m,
        "one Oc per session"
    );
}

#[test]
fn real_plug_in_gait_trials() {
    let files = [
        shared().join("datasets/real/c3d.org/sample00_NexGen/test1.c3d"),
        shared().join("datasets/real/c3d.org/sample32/vicon_zerowire.c3d"),
    ];
    if !files[0].exists() {
        println!("SKIP: {} not present", files[0].display());
        return;
    }
    for f in files.iter().filter(|f| f.exists()) {
        let out = tempfile::tempdir().unwrap();
        let tables = angles_of(std::slice::from_ref(f), out.path(), Side::Right);
        let a = &tables[0];
        let (lo, hi) = range(&a.phi_po);
        let (alo, ahi) = range(&a.phi_az);
        println!(
            "{}: GH method: {}\n  phi_po {lo:.3} … {hi:.3} rad ({:.0}…{:.0}°), phi_az {alo:.3} … {ahi:.3} rad, Oc {:?} ({:?}), r_cs {:.3} m, low_quality frames {}",
            f.display(),
            a.meta.methods["gh"],
            lo.to_degrees(),
            hi.to_degrees(),
            a.meta.oc.oc_m.map(|v| (v * 1e3).round() / 1e3),
            a.meta.oc.source,
            a.meta.oc.r_cs_m,
            a.low_quality.iter().filter(|x| **x).count()
        );
        assert!(a.meta.methods["gh"].contains("Rab"));
        // walking trials: the humerus hangs, elevation well below the horizontal
        assert!(lo >= 0.0 && hi < 1.2, "{lo} {hi}");
    }
}

#[test]
fn real_isb_gh_pivot_against_the_virtual_gh() {
    use freexo_pipeline::angles::{GhMethod, MarkerRoles, session_gh_pivot, trial_points};
    use freexo_pipeline::commands::angles::read_input;
    let d = shared().join("datasets/real/abdn_techforparalysis");
    if !d.exists() {
        println!("SKIP: {} not present", d.display());
        return;
    }
    let files = [
        d.join("NewSession104_abduction.c3d"),
        d.join("NewSession109_protraction_retraction.c3d"),
    ];
    let recs: Vec<_> = files
        .iter()
        .map(|p| read_input(p, &Default::default()).unwrap())
        .collect();
    let opts = |gh_method| AnglesOptions {
        roles: MarkerRoles::isb(Side::Right),
        gh_method,
        ..AnglesOptions::default()
    };
    let pts = |m: GhMethod, pivot| -> Vec<_> {
        files
            .iter()
            .zip(&recs)
            .map(|(p, r)| trial_points(r, p, &opts(m), pivot).unwrap())
            .collect()
    };
    let marker = pts(GhMethod::Marker, None);
    let acromion = pts(GhMethod::Acromion, None);
    let first = pts(GhMethod::PivotScapula, None);
    let pivot = session_gh_pivot(&first.iter().collect::<Vec<_>>()).unwrap();
    println!("{}", pivot.describe());
    let pivot_pts = pts(GhMethod::PivotScapula, Some(&pivot));
    let dist = |a: &[Option<nalgebra::Vector3<f64>>], b: &[Option<nalgebra::Vector3<f64>>]| {
        let mut d: Vec<f64> = a
            .iter()
            .zip(b)
            .filter_map(|(x, y)| Some((x.as_ref()? - y.as_ref()?).norm()))
            .collect();
        d.sort_by(f64::total_cmp);
        (d[d.len() / 2], d[d.len() - 1], d.len())
    };
    for k in 0..2 {
        let (med, max, n) = dist(&pivot_pts[k].gh, &marker[k].gh);
        let (amed, amax, _) = dist(&acromion[k].gh, &marker[k].gh);
        println!(
            "{}: |GH_pivot − GH_marker| median {:.1} mm, max {:.1} mm ({n} frames); |GH_acromion − GH_marker| median {:.1} mm, max {:.1} mm",
            marker[k].trial,
            med * 1e3,
            max * 1e3,
            amed * 1e3,
            amax * 1e3
        );
        // skin-marker scapula and a lab-computed virtual GH: agreement within centimetres only
        assert!(med < 0.1, "{med}");
    }
    // repeatability: one fit per trial, distance between the two centres (scapula frame)
    let single: Vec<_> = first
        .iter()
        .map(|t| session_gh_pivot(&[t]).unwrap())
        .collect();
    let apart = (nalgebra::Vector3::from(single[0].centre_local_m)
        - nalgebra::Vector3::from(single[1].centre_local_m))
    .norm();
    println!(
        "per-trial pivot fits: radius {:.4} / {:.4} m, coverage {:.3} / {:.3}, centres {:.1} mm apart",
        single[0].fit.radius_m,
        single[1].fit.radius_m,
        single[0].fit.coverage,
        single[1].fit.coverage,
        apart * 1e3
    );
    assert!(pivot.fit.radius_m > 0.15 && pivot.fit.radius_m < 0.45);
}

/// A role whose label the source gives to two points is an error naming both, before any
/// landmark is looked for.
#[test]
fn a_role_on_a_duplicated_label_is_an_error_naming_both_points() {
    let csv = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/nexus_small.csv"),
    )
    .unwrap()
    .replacen("Pat:GH,,,Pat:IJ", "Pat:IJ,,,Pat:IJ", 1);
    let path = Path::new("dup.csv");
    let rec = freexo_pipeline::sniff::parse_bytes(csv.as_bytes(), path).unwrap();
    assert_eq!(rec.labels, ["IJ", "C7", "IJ~2"]);
    let e = freexo_pipeline::angles::trial_points(&rec, path, &AnglesOptions::default(), None)
        .unwrap_err();
    assert!(
        matches!(e, freexo_pipeline::Error::AmbiguousMarker { .. }),
        "{e}"
    );
    let s = e.to_string();
    assert!(
        s.contains("dup.csv") && s.contains("marker 1 (`IJ`)") && s.contains("marker 3 (`IJ~2`)"),
        "{s}"
    );
}

/// The same trial exported twice into one folder (C3D and Nexus CSV, as a lab's export often
/// leaves it): each input gets its own angles file (`trial.c3d.angles.parquet`,
/// `trial.csv.angles.parquet`), whose metadata names its own source; nothing overwritten.
#[test]
fn inputs_sharing_a_stem_keep_their_extension_and_their_own_file() {
    let synth = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/synthetic");
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("session2");
    std::fs::create_dir(&session).unwrap();
    for (from, to) in [
        (
            "c3d/session2/session2_calibration.c3d",
            "session2_calibration.c3d",
        ),
        (
            "c3d/session2/session2_touch_head.c3d",
            "session2_touch_head.c3d",
        ),
        (
            "nexus_csv/session2/session2_touch_head.csv",
            "session2_touch_head.csv",
        ),
    ] {
        std::fs::copy(synth.join(from), session.join(to)).unwrap();
    }
    let out = dir.path().join("out");
    let found = batch::discover(std::slice::from_ref(&session), accept).unwrap();
    let cfg = BatchConfig::new("angles", out.clone()).progress(Progress::Quiet);
    let report = run_inputs(
        &cfg,
        &found,
        &Default::default(),
        None,
        &AnglesOptions::default(),
    );
    assert_eq!(report.n_failed, 0, "{}", report.summary_table());
    let mut outputs: Vec<(String, String)> = report
        .files
        .iter()
        .map(|f| {
            let name = f.outputs[0]
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let t = AnglesTable::read_parquet(&f.outputs[0]).unwrap();
            let source = t.meta.source.clone();
            (
                name,
                Path::new(&source)
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned(),
            )
        })
        .collect();
    outputs.sort();
    assert_eq!(
        outputs,
        [
            (
                "session2_calibration.angles.parquet",
                "session2_calibration.c3d"
            ),
            (
                "session2_touch_head.c3d.angles.parquet",
                "session2_touch_head.c3d"
            ),
            (
                "session2_touch_head.csv.angles.parquet",
                "session2_touch_head.csv"
            ),
        ]
        .map(|(a, b)| (a.to_string(), b.to_string()))
    );
}

/// Renames the markers `from` → `{from}_hidden` (the stage then no longer finds them).
fn hide(rec: &mut freexo_pipeline::Recording, from: &[&str]) {
    for l in rec.labels.iter_mut() {
        if from.contains(&l.as_str()) {
            *l = format!("{l}_hidden");
        }
    }
}

/// Writes `rec` as a C3D file at `path` (folders created).
fn write_c3d(rec: &freexo_pipeline::Recording, path: &Path) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, freexo_pipeline::c3d::to_bytes(rec, path).unwrap()).unwrap();
}

/// Each fallback of the angles stage made to happen on synthetic data (one session folder per
/// case, named unlike its trial), through the command's own batch path: the message is in the
/// output file's top-level `freexo.warnings`, in `freexo.angles`' `warnings`, in the file's
/// report line (`ok, 1 warning: …`, what the status line prints), in the summary table and in
/// the JSON report.
#[test]
fn every_angles_warning_reaches_the_file_the_report_and_the_summary() {
    use freexo_pipeline::warnings::Warning;
    let dir = tempfile::tempdir().unwrap();
    let trials = generate(&SynthConfig::default().noise_free());
    let noisy = generate(&SynthConfig::default());
    let pick = |set: &[freexo_pipeline::synth::SynthTrial], session: &str, motion: &str| {
        set.iter()
            .find(|t| {
                t.session == session
                    && t.recording.trial.as_deref() == Some(&format!("{session}_{motion}"))
            })
            .unwrap()
            .recording
            .clone()
    };
    let data = dir.path().join("data");
    let reach = pick(&trials, "session2", "reach_to_mouth");
    // The session's Oc fit on one ADL trial alone: rejected, SC used.
    write_c3d(&reach, &data.join("oc_sc/a.c3d"));
    // The same without SC: the model's default Oc.
    let mut r = reach.clone();
    hide(&mut r, &["SC"]);
    write_c3d(&r, &data.join("oc_default/a.c3d"));
    // No GH, no scapula, no acromion: the thorax pivot fit (a whole session, so only that).
    for t in trials.iter().filter(|t| t.session == "session1") {
        let mut r = t.recording.clone();
        hide(&mut r, &["GH", "AA", "TS", "AI", "AC"]);
        let name = format!("{}.c3d", r.trial.as_deref().unwrap());
        write_c3d(&r, &data.join("thorax_pivot").join(name));
    }
    // No GH, no scapula: the acromion regression, without the other acromion.
    let mut r = reach.clone();
    hide(&mut r, &["GH", "AA", "TS", "AI"]);
    write_c3d(&r, &data.join("acromion/a.c3d"));
    // No GH, scapula markers: the scapula pivot fit on one one-plane trial (thin arc).
    let mut r = reach.clone();
    hide(&mut r, &["GH"]);
    write_c3d(&r, &data.join("pivot_one_trial/a.c3d"));
    // One elbow and one wrist marker.
    let calib = pick(&trials, "session2", "calibration");
    for (name, rec) in [("calib.c3d", &calib), ("reach.c3d", &reach)] {
        let mut r = rec.clone();
        hide(&mut r, &["EM", "US"]);
        write_c3d(&r, &data.join("one_elbow_one_wrist").join(name));
    }
    // The wrist never present: no forearm length, so no subject scaling.
    for (name, rec) in [("calib.c3d", &calib), ("reach.c3d", &reach)] {
        let mut r = rec.clone();
        let rs = r.labels.iter().position(|l| l == "RS").unwrap();
        let n_markers = r.n_markers();
        for f in 0..r.n_frames {
            r.positions_m[f * n_markers + rs] = [f64::NAN; 3];
        }
        write_c3d(&r, &data.join("no_wrist").join(name));
    }
    // The plausibility gates, made to fail on a whole session (whose fits pass every other
    // rule). GH pivot: GH hidden, and in one trial the elbow markers moved 20 % further from
    // GH (a humerus ≈ 55 mm longer, as if a marker moved between takes): the pooled fit's
    // RMS residual is far above the clean fits'. Oc: the SC marker moved 0.1 m forward in
    // every trial, so the fitted Oc lies 0.1 m from it.
    let session1: Vec<&freexo_pipeline::synth::SynthTrial> =
        trials.iter().filter(|t| t.session == "session1").collect();
    for (k, t) in session1.iter().enumerate() {
        let mut r = t.recording.clone();
        if k == 0 {
            let n_markers = r.n_markers();
            let idx = |l: &str| r.labels.iter().position(|x| x == l).unwrap();
            let (gh, el, em) = (idx("GH"), idx("EL"), idx("EM"));
            for f in 0..r.n_frames {
                let g = r.positions_m[f * n_markers + gh];
                for m in [el, em] {
                    let p = &mut r.positions_m[f * n_markers + m];
                    *p = std::array::from_fn(|a| g[a] + 1.2 * (p[a] - g[a]));
                }
            }
        }
        hide(&mut r, &["GH"]);
        let name = format!("{}.c3d", r.trial.as_deref().unwrap());
        write_c3d(&r, &data.join("gh_pivot_implausible").join(&name));
        let mut r = t.recording.clone();
        let sc = r.labels.iter().position(|l| l == "SC").unwrap();
        let n_markers = r.n_markers();
        for f in 0..r.n_frames {
            r.positions_m[f * n_markers + sc][0] += 0.1;
        }
        write_c3d(&r, &data.join("oc_far_from_sc").join(name));
    }
    // Gaps, filled with --fill-gaps (noisy default sessions have gaps).
    for name in ["calibration", "touch_head"] {
        let r = pick(&noisy, "session1", name);
        write_c3d(&r, &data.join("gaps").join(format!("{name}.c3d")));
    }
    // A reader's note on the input (a marker Parquet file keeps it in freexo.warnings).
    for (name, rec) in [("calib", &calib), ("reach", &reach)] {
        let mut r = rec.clone();
        r.warnings = vec!["POINT:UNITS missing, assumed mm".into()];
        let p = data.join("source_note").join(format!("{name}.parquet"));
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        freexo_pipeline::parquet_io::write_markers(
            &r,
            &p,
            &freexo_pipeline::parquet_io::WriteOptions::new(),
        )
        .unwrap();
    }

    let out = dir.path().join("out");
    let found = batch::discover(std::slice::from_ref(&data), accept).unwrap();
    let cfg = BatchConfig::new("angles", out.clone()).progress(Progress::Quiet);
    let opts = AnglesOptions {
        fill_gaps_max_frames: Some(20),
        ..AnglesOptions::default()
    };
    let report = run_inputs(&cfg, &found, &Default::default(), None, &opts);
    let table = report.summary_table();
    print!("{table}");
    assert_eq!(report.n_failed, 0, "{table}");
    let json_path = report.write_json(&cfg).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json_path).unwrap()).unwrap();
    // Where one case's warning must surface: every file of the case's folder carries it.
    let check = |case: &str, wanted: &dyn Fn(&str) -> bool| {
        let mut n = 0;
        for (i, f) in report.files.iter().enumerate() {
            if f.input.parent().unwrap().file_name().unwrap() != case {
                continue;
            }
            n += 1;
            let hit = f.warnings.iter().find(|w| wanted(w));
            let hit = hit
                .unwrap_or_else(|| panic!("{case}: {:?}", f.warnings))
                .clone();
            assert!(f.note().contains(&hit), "{case}: report line {}", f.note());
            assert!(f.note().contains(" warning"), "{}", f.note());
            assert!(table.contains(&hit), "{case}: not in the summary");
            let in_json = json["files"][i]["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .any(|w| w == hit.as_str());
            assert!(in_json, "{case}: not in angles-report.json");
            let kv = freexo_pipeline::parquet_io::read_metadata(&f.outputs[0]).unwrap();
            let file: Vec<String> = serde_json::from_str(&kv["freexo.warnings"]).unwrap();
            assert_eq!(file, f.warnings, "{case}: freexo.warnings = the report's");
            let t = AnglesTable::read_parquet(&f.outputs[0]).unwrap();
            assert_eq!(
                t.meta.warnings, f.warnings,
                "{case}: freexo.angles warnings"
            );
        }
        assert!(n > 0, "{case}: no file");
    };
    check("oc_sc", &|w| {
        w.starts_with("Oc: sphere fit rejected (coverage ") && w.ends_with("), SC used")
    });
    check("oc_default", &|w| {
        w.starts_with("Oc: sphere fit rejected (")
            && w.ends_with("and no SC marker: the kinematic model's default Oc used")
    });
    check("thorax_pivot", &|w| w == Warning::GhThoraxPivot.to_string());
    check("gh_pivot_implausible", &|w| {
        w.starts_with("GH: pivot fit implausible (radius ") && w.contains("; RMS ")
    });
    // ... and the take agreement names the take whose elbow moved, and no other.
    let moved_take = session1[0].recording.trial.clone().unwrap();
    check("gh_pivot_implausible", &|w| {
        w.starts_with("GH pivot: 1 of the ")
            && w.contains(&format!(": {moved_take} ("))
            && w.contains("disagree with the others")
    });
    check("oc_far_from_sc", &|w| {
        w.starts_with("Oc: sphere fit rejected (|Oc − SC| 0.1")
            && w.ends_with(" m > 0.04 m), SC used")
    });
    check("acromion", &|w| w == Warning::GhAcromion.to_string());
    check("acromion", &|w| {
        w == Warning::BiacromialDefault {
            assumed_m: freexo_pipeline::angles::DEFAULT_BIACROMIAL_M,
        }
        .to_string()
    });
    check("pivot_one_trial", &|w| {
        w.starts_with("GH: pivot fit coverage ")
    });
    check("one_elbow_one_wrist", &|w| {
        w == Warning::SingleElbowMarker {
            offset_m: freexo_pipeline::angles::PIG_ELBOW_OFFSET_M,
        }
        .to_string()
    });
    check("one_elbow_one_wrist", &|w| {
        w == Warning::SingleWristMarker.to_string()
    });
    check("no_wrist", &|w| {
        w.starts_with("model scaling failed, θb3…θb7 null: ")
    });
    check("gaps", &|w| w.starts_with("gaps filled: "));
    check("source_note", &|w| {
        w == "source: POINT:UNITS missing, assumed mm"
    });
    // The numbers in the Oc message are the metadata's, and only rejected fits warn.
    let oc_of = |case: &str| {
        let f = report
            .files
            .iter()
            .find(|f| f.input.parent().unwrap().file_name().unwrap() == case)
            .unwrap();
        (
            AnglesTable::read_parquet(&f.outputs[0]).unwrap(),
            f.warnings.clone(),
        )
    };
    let (t, w) = oc_of("oc_sc");
    let fit = t.meta.oc.fit.unwrap();
    assert_eq!(t.meta.oc.source, freexo_core::human::OcSource::ScFallback);
    assert!(fit.coverage < 0.01, "{}", fit.coverage);
    assert!(
        w[0].contains(&format!("coverage {:.4} < 0.0100", fit.coverage)),
        "{w:?}"
    );
    let (t, _) = oc_of("oc_default");
    assert_eq!(t.meta.oc.source, freexo_core::human::OcSource::ModelDefault);
    let (t, w) = oc_of("gaps");
    assert_eq!(t.meta.oc.source, freexo_core::human::OcSource::SphereFit);
    assert!(!w.iter().any(|w| w.starts_with("Oc:")), "{w:?}");
    // The totals count the files with warnings; the summary names each session.
    assert!(table.contains(&format!(
        "{} ok, 0 skipped, 0 failed, {} with warnings;",
        report.n_ok, report.n_warned
    )));
    assert!(table.contains("session "), "{table}");
}

/// The issue-32 layout: a session exported with one folder per trial, named after the trial
/// (`S01/<trial>/<trial>.c3d`), no calibration trial, nothing naming a session. It is one
/// session (Oc fitted once, on the four trials pooled), and the command's summary says which
/// trials formed it. The same four files in folders of their own names (`S02/t1/…`) are four
/// sessions, and each rejected per-trial fit is on its file's status line.
#[test]
fn one_folder_per_trial_is_one_session_and_the_cli_says_which_trials_formed_it() {
    let dir = tempfile::tempdir().unwrap();
    let trials = generate(&SynthConfig::default().noise_free());
    let adl: Vec<&freexo_pipeline::Recording> = trials
        .iter()
        .filter(|t| {
            t.session == "session2"
                && t.motion != freexo_pipeline::synth::motions::Motion::Calibration
        })
        .map(|t| &t.recording)
        .collect();
    assert_eq!(adl.len(), 4);
    let data = dir.path().join("data");
    let names: Vec<String> = adl.iter().map(|r| r.trial.clone().unwrap()).collect();
    for (k, r) in adl.iter().enumerate() {
        let name = &names[k];
        write_c3d(r, &data.join("S01").join(name).join(format!("{name}.c3d")));
        write_c3d(
            r,
            &data
                .join("S02")
                .join(format!("t{k}"))
                .join(format!("{name}.c3d")),
        );
    }
    let out = dir.path().join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_freexo"))
        .args([
            "angles",
            data.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    print!("{stderr}");
    assert!(run.status.success(), "{stderr}");
    let subject = adl[0].subject.clone().unwrap_or_else(|| "unknown".into());
    // S01: one session of the four trials, and the summary lists them.
    let line = stderr
        .lines()
        .find(|l| l.starts_with(&format!("session {subject} / S01: 4 trials (")))
        .unwrap_or_else(|| panic!("no S01 session line in\n{stderr}"));
    for n in &names {
        assert!(line.contains(n.as_str()), "{n} not in {line}");
    }
    let pooled: Vec<AnglesTable> = names
        .iter()
        .map(|n| {
            AnglesTable::read_parquet(&out.join("S01").join(n).join(format!("{n}.angles.parquet")))
                .unwrap()
        })
        .collect();
    for t in &pooled {
        assert_eq!(t.meta.session, "S01");
        assert_eq!(t.meta.oc_trials.len(), 4, "{:?}", t.meta.oc_trials);
        assert_eq!(t.meta.oc.oc_m, pooled[0].meta.oc.oc_m, "one Oc per session");
    }
    // What the fallback costs: the girdle angles with the calibration trial's Oc (the same
    // four trials computed with their session's calibration trial, in memory).
    let with_calibration: Vec<AnglesTable> = {
        use freexo_pipeline::angles::compute;
        let inputs: Vec<(PathBuf, freexo_pipeline::Recording)> = trials
            .iter()
            .filter(|t| t.session == "session2")
            .map(|t| {
                let name = t.recording.trial.clone().unwrap();
                (
                    PathBuf::from(format!("session2/{name}.c3d")),
                    t.recording.clone(),
                )
            })
            .collect();
        compute(&inputs, &AnglesOptions::default())
            .into_iter()
            .map(Result::unwrap)
            .collect()
    };
    let girdle_change = |t: &AnglesTable| {
        let c = with_calibration
            .iter()
            .find(|c| c.meta.trial == t.meta.trial)
            .unwrap();
        assert_eq!(c.meta.oc.source, freexo_core::human::OcSource::SphereFit);
        t.phi_ed
            .iter()
            .zip(&c.phi_ed)
            .chain(t.phi_pr.iter().zip(&c.phi_pr))
            .filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).abs()))
            .fold(0.0f64, f64::max)
    };
    let cov = |t: &AnglesTable| t.meta.oc.fit.as_ref().map_or(f64::NAN, |f| f.coverage);
    println!(
        "S01 (4 trials pooled): coverage {:.4}, Oc {:?}; max |girdle angle − with the calibration trial's Oc| {:.3} rad",
        cov(&pooled[0]),
        pooled[0].meta.oc.source,
        pooled.iter().map(girdle_change).fold(0.0f64, f64::max)
    );
    // S02: per-trial folders with names of their own stay per-trial sessions; a rejected
    // fit is on the file's status line (`[k/n] ok PATH: 1 warning: Oc: …`) and in the summary.
    let mut rejected = 0;
    for (k, n) in names.iter().enumerate() {
        let input = data
            .join("S02")
            .join(format!("t{k}"))
            .join(format!("{n}.c3d"));
        let t = AnglesTable::read_parquet(
            &out.join("S02")
                .join(format!("t{k}"))
                .join(format!("{n}.angles.parquet")),
        )
        .unwrap();
        assert_eq!(t.meta.session, format!("t{k}"));
        assert!(
            stderr.contains(&format!("session {subject} / t{k}: 1 trial ({n})")),
            "{stderr}"
        );
        if t.meta.oc.source != freexo_core::human::OcSource::ScFallback {
            continue;
        }
        rejected += 1;
        let status = stderr
            .lines()
            .find(|l| l.contains(input.to_str().unwrap()) && l.starts_with('['))
            .unwrap();
        assert!(
            status.contains(&format!(
                ": 1 warning: Oc: sphere fit rejected (coverage {:.4} < 0.0100), SC used",
                cov(&t)
            )),
            "{status}"
        );
        println!(
            "{n} alone: coverage {:.4} rejected, SC used; max |girdle angle − with the calibration trial's Oc| {:.3} rad",
            cov(&t),
            girdle_change(&t)
        );
    }
    assert!(rejected > 0, "no per-trial fit was rejected:\n{stderr}");
    assert!(stderr.contains("with warnings"), "{stderr}");
}

/// `freexo angles --max-failed`: the exit rule of `freexo convert` (docs/convert.md#exit-status).
#[test]
fn angles_max_failed_sets_the_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = SynthConfig::default().noise_free();
    write_all(&cfg, dir.path()).unwrap();
    let mut t = generate(&cfg).remove(1);
    t.recording.labels[0] = "XX".into();
    let bad = dir.path().join("c3d/session1/broken.c3d");
    std::fs::write(
        &bad,
        freexo_pipeline::c3d::to_bytes(&t.recording, &bad).unwrap(),
    )
    .unwrap();
    let n = batch::discover(&[dir.path().join("c3d")], accept)
        .unwrap()
        .len();
    let run = |tolerance: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_freexo"))
            .args(["angles", "--quiet", "--max-failed", tolerance, "-o"])
            .arg(dir.path().join("out"))
            .arg(dir.path().join("c3d"))
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    for (tolerance, code) in [("0", 3), ("1", 0), ("0%", 3), ("50%", 0)] {
        let (got, stderr) = run(tolerance);
        assert_eq!(got, Some(code), "--max-failed {tolerance}: {stderr}");
        assert!(
            stderr.contains(&format!("1 of {n} files failed")),
            "{stderr}"
        );
    }
    let (got, stderr) = run("150%");
    assert_eq!(got, Some(2), "{stderr}");
    assert!(
        stderr.contains("`150%`: expected a count of files"),
        "{stderr}"
    );
}
