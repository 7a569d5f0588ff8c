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
