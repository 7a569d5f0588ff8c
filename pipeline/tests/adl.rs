//! The real ADL recordings of `datasets/adl/bioptim_exo` (S2M / Wu shoulder set, two sessions
//! F0 and F3 of one subject; MIT-licensed copies committed with their LICENSE, see
//! `datasets/adl/PROVENANCE.md`): the `s2m_shoulder` preset, the motion map, one trial's angles
//! against an independent computation, and the real-data demo.

use freexo_core::human::Side;
use freexo_pipeline::angles::{AnglesOptions, AnglesTable, MarkerRoles, Role};
use freexo_pipeline::batch::{self, BatchConfig, Progress};
use freexo_pipeline::commands::angles::{preset_gh, run_inputs};
use freexo_pipeline::experiment::adl::{AdlConfig, OffsetRemedy, run_adl};
use freexo_pipeline::experiment::angles::AnglesTrial;
use freexo_pipeline::experiment::demo::quick_grid;
use freexo_pipeline::experiment::training::TrainConfig;
use freexo_pipeline::motion_map::MotionMap;
use freexo_pipeline::presets::{Preset, S2M_SHOULDER};
use std::path::{Path, PathBuf};

/// The motion map of the docs (docs/angles.md, docs/experiment.md): both subjects' spellings
/// (`dents` in bioptim_exo, `dent` in bioptim_exo_martin).
const MAP: &str = "boire=reach_to_mouth,manger=eat,tete=touch_head,dessiner=clean_table,dents=brush_teeth,dent=brush_teeth,aisselle=wash_armpit";

/// Every role the s2m_shoulder preset must resolve on the ADL files.
const PRESET_ROLES: [Role; 13] = [
    Role::IJ,
    Role::PX,
    Role::C7,
    Role::T8,
    Role::SC,
    Role::AC,
    Role::AA,
    Role::TS,
    Role::AI,
    Role::EL,
    Role::EM,
    Role::RS,
    Role::US,
];

fn data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../datasets/adl/bioptim_exo");
    assert!(
        d.join("F0").is_dir(),
        "{} is committed: the checkout lacks it",
        d.display()
    );
    Some(d)
}

fn c3d_files(d: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = batch::discover(&[d.to_path_buf()], |p| {
        p.extension().is_some_and(|e| e == "c3d")
    })
    .unwrap()
    .into_iter()
    .map(|i| i.path)
    .collect();
    v.sort();
    v
}

/// `freexo angles --markers s2m_shoulder --motion-map MAP` on every trial, into `out`.
fn angles(d: &Path, out: &Path) -> Vec<AnglesTable> {
    let preset = Preset::builtin(S2M_SHOULDER).unwrap();
    let inputs = batch::discover(&[d.to_path_buf()], |p| {
        p.extension().is_some_and(|e| e == "c3d")
    })
    .unwrap();
    let cfg = BatchConfig::new("angles", out.to_path_buf()).progress(Progress::Quiet);
    let opts = AnglesOptions {
        motion_map: Some(MotionMap::parse_inline(MAP).unwrap()),
        gh_preferred: preset_gh(&preset).unwrap(),
        ..AnglesOptions::default()
    };
    let report = run_inputs(&cfg, &inputs, &Default::default(), Some(&preset), &opts);
    assert_eq!(report.n_failed, 0, "{}", report.summary_table());
    report
        .files
        .iter()
        .map(|f| AnglesTable::read_parquet(&f.outputs[0]).unwrap())
        .collect()
}

#[test]
fn s2m_preset_resolves_every_role_on_the_real_files() {
    let Some(d) = data() else { return };
    let preset = Preset::builtin(S2M_SHOULDER).unwrap();
    let files = c3d_files(&d);
    assert_eq!(files.len(), 11);
    for f in &files {
        let rec = freexo_pipeline::sniff::read_with(f, &Default::default()).unwrap();
        let r = preset.resolve(&rec, f).unwrap();
        assert!(
            r.missing.is_empty(),
            "{}: missing {:?}",
            f.display(),
            r.missing
        );
        assert_eq!(r.label("IJ"), Some("MAN"));
        assert_eq!(r.label("T8"), Some("T10"), "T10 stands in for T8");
        assert_eq!(r.label("TS"), Some("SCAP_BACK"));
        let roles = MarkerRoles::from_preset(&preset, Side::Right);
        for role in PRESET_ROLES {
            assert!(
                roles.find(&rec, role).is_some(),
                "{}: {role:?}",
                f.display()
            );
        }
    }
}

#[test]
fn motion_map_groups_the_real_trials_and_preset_picks_the_scapula_pivot() {
    let Some(d) = data() else { return };
    let out = tempfile::tempdir().unwrap();
    let tables = angles(&d, out.path());
    assert_eq!(tables.len(), 11);
    let mut groups: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for t in &tables {
        let path = out
            .path()
            .join(&t.meta.session)
            .join(format!("{}.angles.parquet", t.meta.trial));
        // the motion recorded in the metadata is what the experiment stages read
        let trial = AnglesTrial::read(&path).unwrap();
        assert_eq!(
            Some(trial.motion.clone()),
            t.meta.motion,
            "{}",
            t.meta.trial
        );
        assert!(
            t.meta
                .motion_source
                .as_deref()
                .unwrap()
                .contains("--motion-map")
        );
        groups.entry(trial.motion).or_default().push(trial.trial);
        let choice = &t.meta.methods["gh_choice"];
        assert!(
            choice.starts_with("pivot-scapula: preset s2m_shoulder"),
            "{choice}"
        );
        assert!(t.meta.gh_pivot.is_some());
    }
    println!("{groups:?}");
    assert_eq!(groups["touch_head"], ["F0_tete_05", "F3_tete_01"]);
    assert_eq!(groups["reach_to_mouth"], ["F0_boire_05", "F3_boire_01"]);
    assert_eq!(groups["clean_table"], ["F0_dessiner_05", "F3_dessiner_02"]);
    assert_eq!(groups["eat"], ["F0_manger_05"]);
    assert_eq!(groups.len(), 6, "other ADLs keep their own names");
}

/// The take-agreement gate on real takes: no clean session of either subject names a take; the
/// first subject's F3 session with one take's elbow markers moved 30 mm (as if re-placed
/// between takes) names that take, and only it.
#[test]
fn a_take_with_a_moved_marker_is_named() {
    use freexo_pipeline::angles::TAKE_MAX_RMS_M;
    let Some(d) = data() else { return };
    let out = tempfile::tempdir().unwrap();
    let disagree = |t: &AnglesTable| -> Vec<String> {
        let w: Vec<String> = t
            .meta
            .warnings
            .iter()
            .filter(|w| w.contains("disagree with the others"))
            .cloned()
            .collect();
        w
    };
    let mut clean = angles(&d, &out.path().join("clean"));
    let martin = both_subjects().join("bioptim_exo_martin");
    if martin.is_dir() {
        clean.extend(angles(&martin, &out.path().join("martin")));
    } else {
        println!("SKIP (second subject): {} not present", martin.display());
    }
    for t in &clean {
        // no clean take fails the pivot's anatomy and residual gate either
        assert!(
            !t.meta
                .warnings
                .iter()
                .any(|w| w.contains("pivot fit implausible")),
            "{}: {:?}",
            t.meta.trial,
            t.meta.warnings
        );
        assert!(
            disagree(t).is_empty(),
            "{}: {:?}",
            t.meta.trial,
            disagree(t)
        );
        let p = t.meta.gh_pivot.as_ref().unwrap();
        let worst = p
            .takes
            .iter()
            .map(|k| k.rms_about_others_m.unwrap())
            .fold(0.0, f64::max);
        assert!(worst > 0.0 && worst < TAKE_MAX_RMS_M, "{worst}");
    }
    // F3 with the tete take's elbow markers moved 30 mm (lab frame, constant)
    let preset = Preset::builtin(S2M_SHOULDER).unwrap();
    let roles = MarkerRoles::from_preset(&preset, Side::Right);
    let moved_dir = out.path().join("data/F3");
    std::fs::create_dir_all(&moved_dir).unwrap();
    for f in c3d_files(&d.join("F3")) {
        let dst = moved_dir.join(f.file_name().unwrap());
        if !f.ends_with("F3_tete_01.c3d") {
            std::fs::copy(&f, &dst).unwrap();
            continue;
        }
        let mut rec = freexo_pipeline::sniff::read_with(&f, &Default::default()).unwrap();
        let n_markers = rec.n_markers();
        for role in [Role::EL, Role::EM] {
            let m = roles.find(&rec, role).unwrap();
            for fr in 0..rec.n_frames {
                rec.positions_m[fr * n_markers + m][2] += 0.03;
            }
        }
        std::fs::write(&dst, freexo_pipeline::c3d::to_bytes(&rec, &dst).unwrap()).unwrap();
    }
    let moved = angles(&out.path().join("data"), &out.path().join("moved"));
    assert_eq!(moved.len(), 5);
    for t in &moved {
        let w = disagree(t);
        assert_eq!(w.len(), 1, "{}: {w:?}", t.meta.trial);
        assert!(w[0].starts_with("GH pivot: 1 of the 5 takes"), "{}", w[0]);
        assert!(w[0].contains("F3_tete_01 ("), "{}", w[0]);
    }
    let p = moved[0].meta.gh_pivot.as_ref().unwrap();
    println!(
        "moved F3: pooled pivot radius {:.1} mm, RMS {:.1} mm; warnings {:?}",
        p.fit.radius_m * 1e3,
        p.fit.rms_residual_m * 1e3,
        moved[0].meta.warnings
    );
    // The whole fit absorbs the moved take (RMS 8.1 mm, under its 10 mm gate): only the take
    // gate sees it.
    assert!(p.fit.rms_residual_m < freexo_pipeline::angles::GH_PIVOT_MAX_RMS_M);
    for k in &p.takes {
        println!(
            "{}: RMS about the others {:.1} mm, about the pooled fit {:.1} mm",
            k.trial,
            k.rms_about_others_m.unwrap() * 1e3,
            k.rms_about_pooled_m.unwrap() * 1e3
        );
    }
}

type V = [f64; 3];
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: V) -> V {
    scale(a, 1.0 / dot(a, a).sqrt())
}
fn mid(a: V, b: V) -> V {
    scale(add(a, b), 0.5)
}

#[test]
fn one_real_trial_matches_an_independent_computation() {
    let Some(d) = data() else { return };
    matches_an_independent_computation(&d, "F0/F0_tete_05.c3d");
}

/// The same check on a trial of the second subject (labels with the `Martin:` prefix, the
/// Kinova robot's markers beside the anatomical ones).
#[test]
fn a_second_subject_trial_matches_an_independent_computation() {
    matches_an_independent_computation(
        &both_subjects().join("bioptim_exo_martin"),
        "f3/kinova_martin_tete_f3_1.c3d",
    );
}

/// `freexo angles` on every trial under `d`, then the angles of the trial `file` (relative to
/// `d`) recomputed here from its markers, the session's GH pivot centre and Oc: ≤ 1e-9 rad.
fn matches_an_independent_computation(d: &Path, file: &str) {
    let out = tempfile::tempdir().unwrap();
    let tables = angles(d, out.path());
    let trial = Path::new(file).file_stem().unwrap().to_str().unwrap();
    let t = tables.iter().find(|t| t.meta.trial == trial).unwrap();
    let pivot = t.meta.gh_pivot.as_ref().unwrap();
    let c = pivot.centre_local_m;
    let oc = t.meta.oc.oc_m;
    let rec = freexo_pipeline::sniff::read_with(&d.join(file), &Default::default()).unwrap();
    let idx = |l: &str| rec.labels.iter().position(|x| x == l).unwrap();
    let (ij, px, c7, t10) = (idx("MAN"), idx("XYP"), idx("C7"), idx("T10"));
    let (aa, ts, ai) = (idx("SCAP_AA"), idx("SCAP_BACK"), idx("SCAP_IA"));
    let (el, em) = (idx("EPI_lat"), idx("EPI_med"));
    let mut checked = 0;
    let mut worst = 0.0f64;
    for f in 0..rec.n_frames {
        let p = |i: usize| rec.position(f, i);
        let (
            Some(ij),
            Some(px),
            Some(c7),
            Some(t10),
            Some(aa),
            Some(ts),
            Some(ai),
            Some(el),
            Some(em),
        ) = (
            p(ij),
            p(px),
            p(c7),
            p(t10),
            p(aa),
            p(ts),
            p(ai),
            p(el),
            p(em),
        )
        else {
            assert!(t.phi_po[f].is_none(), "frame {f}: angles without landmarks");
            continue;
        };
        // thorax frame (ISB; T10 for T8), written out here
        let lower = mid(px, t10);
        let y = unit(sub(mid(ij, c7), lower));
        let z = unit(cross(sub(c7, ij), sub(lower, ij)));
        let x = unit(cross(y, z));
        let z = cross(x, y);
        let to_thorax = |q: V| {
            let v = sub(q, ij);
            [dot(v, x), dot(v, y), dot(v, z)]
        };
        // GH: the session's pivot centre in the scapula frame (origin AA, Z = AA − TS,
        // X ⟂ plane AI, AA, TS forward, Y = Z × X), taken to the lab, then to the thorax
        let zs = unit(sub(aa, ts));
        let xs = unit(cross(sub(aa, ai), zs));
        let ys = cross(zs, xs);
        let gh_lab = add(
            aa,
            add(add(scale(xs, c[0]), scale(ys, c[1])), scale(zs, c[2])),
        );
        let gh = to_thorax(gh_lab);
        let e = to_thorax(mid(el, em));
        let u = unit(sub(e, gh));
        let phi_po = (-u[1]).acos();
        let w = sub(gh, oc);
        let phi_ed = (w[1] / dot(w, w).sqrt()).asin();
        let phi_pr = w[0].atan2(w[2]);
        for (name, ours, theirs) in [
            ("phi_po", phi_po, t.phi_po[f]),
            ("phi_ed", phi_ed, t.phi_ed[f]),
            ("phi_pr", phi_pr, t.phi_pr[f]),
        ] {
            let theirs = theirs.unwrap_or_else(|| panic!("frame {f}: {name} null"));
            worst = worst.max((ours - theirs).abs());
            assert!(
                (ours - theirs).abs() < 1e-9,
                "frame {f} {name}: {ours} vs {theirs}"
            );
        }
        checked += 1;
    }
    println!("{file}: {checked} frames checked, worst |Δ| {worst:.2e} rad");
    assert!(checked > 200, "{checked} frames");
}

#[test]
fn real_data_demo_runs() {
    let Some(d) = data() else { return };
    let out = tempfile::tempdir().unwrap();
    let res = quick_demo(d.clone(), out.path(), true, MAP, Some(OffsetRemedy::Rest));
    assert_eq!(res.sessions.len(), 2);
    // within: both sessions, both models, on touch head
    assert_eq!(res.within.len(), 4);
    assert!(res.within.iter().all(|r| r.motion == "touch_head"));
    // cross: every F3 motion, both models
    assert_eq!(res.cross.len(), 2 * 5);
    for r in res.within.iter().chain(&res.cross) {
        assert!(
            r.rmse_rad.iter().all(|e| e.is_finite() && *e < 0.5),
            "{r:?}"
        );
    }
    assert_eq!(res.remedies.len(), 4);
    // one subject without a static trial: the static remedy has no rows, and a note says so
    for (r, rows) in &res.remedies {
        assert_eq!(rows.is_empty(), *r == OffsetRemedy::Static, "{r:?}");
    }
    assert!(res.notes.iter().any(|n| n
        == "cross-session SLT_RD, offsets static: not available (no static trial of the subject)"));
    assert!(
        res.notes
            .iter()
            .any(|n| n.starts_with("offset remedy used: rest"))
    );
    let text: String = res.tables.iter().map(|t| t.to_text()).collect();
    assert!(text.contains("CTPPG") || text.contains("ctppg"), "IK table");
    assert!(text.contains("R² is meaningless"));
    assert_eq!(res.offsets.len(), 2);
    // The report: the paper's figures on the real predictions and IK runs.
    let report = out.path().join("report");
    for f in ["index.html", "fig10_touch_head.png"] {
        assert!(
            report.join(f).is_file(),
            "{f} missing in {}",
            report.display()
        );
    }
    let figs: Vec<String> = std::fs::read_dir(&report)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        figs.iter()
            .any(|f| f.starts_with("fig11") && f.ends_with(".png")),
        "{figs:?}"
    );
    assert!(
        figs.iter()
            .any(|f| f.starts_with("fig8") && f.ends_with(".png")),
        "{figs:?}"
    );
    assert!(res.notes.iter().any(|n| n.starts_with("figures: ")));
    // Every stage's warnings are notes the demo prints (`note: warning: …`): the quick grid
    // and the 300-sample cap of this run, for each training.
    for n in &res.notes {
        println!("{n}");
    }
    for (stage, tag) in [
        ("within ", "training: reduced grid of "),
        ("cross ", "training: subsampled to "),
    ] {
        assert!(
            res.notes
                .iter()
                .any(|n| n.starts_with(&format!("warning: {stage}")) && n.contains(tag)),
            "{stage}{tag}: {:?}",
            res.notes
        );
    }
}

/// `freexo demo --data data` (the real-data path) with the reduced grid and at most 300
/// samples, outputs in `out`; prints the tables.
fn quick_demo(
    data: PathBuf,
    out: &Path,
    ik: bool,
    map: &str,
    remedy: Option<OffsetRemedy>,
) -> freexo_pipeline::experiment::adl::AdlOutput {
    let cfg = AdlConfig {
        data,
        out_dir: out.to_path_buf(),
        preset: Preset::builtin(S2M_SHOULDER).unwrap(),
        motion_map: Some(MotionMap::parse_inline(map).unwrap()),
        remedy,
        test_motion: "touch_head".into(),
        train: TrainConfig {
            grid: quick_grid(),
            max_samples: Some(300),
            ..TrainConfig::default()
        },
        kinematic_model: None,
        ik,
        rest_quantile: freexo_pipeline::experiment::adl::REST_QUANTILE,
        gh_method: None,
        gh_alternatives: vec![freexo_pipeline::angles::GhMethod::Acromion],
    };
    let res = run_adl(&cfg, &|_, _| {}).unwrap();
    for t in &res.tables {
        println!("{}", t.to_text());
    }
    res
}

/// Both subjects' folders (`datasets/adl`: bioptim_exo and bioptim_exo_martin).
fn both_subjects() -> PathBuf {
    data().unwrap().parent().unwrap().to_path_buf()
}

/// The second subject's files: every role of the preset resolves on its anatomical markers,
/// and none on the Kinova robot's (`First_link_end`, `fourth_link_*`, …) or the table's.
#[test]
fn s2m_preset_resolves_every_role_on_the_second_subject_and_ignores_the_robot() {
    let preset = Preset::builtin(S2M_SHOULDER).unwrap();
    let files = c3d_files(&both_subjects().join("bioptim_exo_martin"));
    assert_eq!(files.len(), 13);
    let mut robot_seen = 0;
    for f in &files {
        let rec = freexo_pipeline::sniff::read_with(f, &Default::default()).unwrap();
        assert_eq!(rec.subject.as_deref(), Some("Martin"), "{}", f.display());
        let r = preset.resolve(&rec, f).unwrap();
        assert!(
            r.missing.is_empty(),
            "{}: missing {:?}",
            f.display(),
            r.missing
        );
        let roles = MarkerRoles::from_preset(&preset, Side::Right);
        let robot = |l: &str| l.contains("link") || l.contains("_end") || l.starts_with("Table");
        robot_seen += rec.labels.iter().filter(|l| robot(l)).count();
        for role in PRESET_ROLES {
            let i = roles
                .find(&rec, role)
                .unwrap_or_else(|| panic!("{}: {role:?}", f.display()));
            assert!(
                !robot(&rec.labels[i]),
                "{}: {role:?} = {}",
                f.display(),
                rec.labels[i]
            );
        }
    }
    assert!(robot_seen > 0, "the robot's markers are in the files");
}

/// The two-subject study as one run (`freexo demo --data datasets/adl`, the default: every
/// offset remedy side by side): sessions keyed by (subject, session), the static trials
/// (`statique=static`) read for the static remedy only, the functional trial (no motion of the
/// map) left out and named, within-session per session, cross-session per subject and remedy,
/// leave-one-subject-out per remedy, and every row naming its subject.
#[test]
fn two_subject_demo_runs_every_protocol() {
    let out = tempfile::tempdir().unwrap();
    let map = format!("{MAP},statique=static");
    let res = quick_demo(both_subjects(), out.path(), false, &map, None);
    let labels: Vec<String> = res.sessions.iter().map(|s| s.label()).collect();
    assert_eq!(labels, ["Martin/f3", "Martin/f6", "SLT_RD/F0", "SLT_RD/F3"]);
    assert!(
        res.notes.iter().any(|n| n
            == "not used (1 trial no pattern of the motion map names): Martin/martin_dynamique"),
        "{:?}",
        res.notes
    );
    // The static posture: Martin's two static trials (calibration/), through each session's
    // own GH pivot and Oc; none for SLT_RD.
    for s in &res.sessions {
        let got = s.static_posture.as_ref();
        assert_eq!(got.is_some(), s.subject == "Martin", "{}", s.label());
        if let Some((v, from)) = got {
            assert_eq!(
                from,
                "calibration/kinova_martin_statique, calibration/martin_statique"
            );
            assert!(v.iter().all(|x| x.is_finite() && x.abs() < 1.0), "{v:?}");
        }
    }
    let remedy_of = |p: &str| p.rsplit("offsets ").next().unwrap().to_string();
    // Within: 4 sessions × 2 models on touch head.
    assert_eq!(res.within.len(), 8);
    // Cross: per subject, the second session's motions (5 each) × 2 models, per remedy:
    // Martin all four, SLT_RD all but static.
    assert_eq!(res.cross.len(), 4 * 10 + 3 * 10);
    for r in &res.cross {
        assert!(
            r.subject == "Martin" || remedy_of(&r.protocol) != "static",
            "{r:?}"
        );
    }
    // Leave-one-subject-out: Martin's 5 motions and SLT_RD's 6, × 2 models, per remedy but
    // static (a subject trains or tests without one).
    assert_eq!(res.loso.len(), 3 * 22);
    assert!(res.loso.iter().all(|r| remedy_of(&r.protocol) != "static"));
    // The GH alternative (acromion regression): its angles written apart, pooled rows per
    // remedy for both subjects (static for Martin only), GH named in every protocol.
    let [(alt, alt_rows)] = res.gh_alternatives.as_slice() else {
        panic!("{:?}", res.gh_alternatives.len())
    };
    assert_eq!(*alt, freexo_pipeline::angles::GhMethod::Acromion);
    assert_eq!(alt_rows.len(), 2 * (4 + 3));
    assert!(
        alt_rows
            .iter()
            .all(|r| r.protocol.ends_with(", GH acromion") && r.motion == "all")
    );
    let alt_file = out
        .path()
        .join("angles_acromion/bioptim_exo/F0/F0_tete_05.angles.parquet");
    let t = AnglesTable::read_parquet(&alt_file).unwrap();
    assert!(
        t.meta.methods["gh"].contains("Rab"),
        "{}",
        t.meta.methods["gh"]
    );
    // Every pooled row shows the spread over its test trials.
    for (_, rows) in &res.remedies {
        for r in rows {
            assert_eq!(r.per_trial_rmse_rad.len(), 5, "{r:?}");
            for k in 0..2 {
                let [lo, hi] = r.trial_rmse_range_rad(k);
                assert!(lo <= r.rmse_rad[k] && r.rmse_rad[k] <= hi, "{r:?}");
            }
        }
    }
    for r in res.within.iter().chain(&res.cross).chain(&res.loso) {
        assert!(r.protocol.contains(&r.subject), "{r:?}");
        assert!(r.rmse_rad.iter().all(|e| e.is_finite()), "{r:?}");
    }
    for r in &res.loso {
        let train = r.protocol.split(" → ").next().unwrap();
        assert!(
            !train.contains(&r.subject),
            "{r:?}: the tested subject trains"
        );
    }
    let brush: Vec<&str> = res
        .cross
        .iter()
        .filter(|r| r.motion == "brush_teeth")
        .map(|r| r.subject.as_str())
        .collect();
    assert!(
        brush.contains(&"Martin") && brush.contains(&"SLT_RD"),
        "both spellings: {brush:?}"
    );
    let text: String = res.tables.iter().map(|t| t.to_text()).collect();
    assert!(text.contains("Leave-one-subject-out"));
    // The rest-posture decomposition compares sessions of one subject only.
    assert!(text.contains("Martin/f6 − Martin/f3") && text.contains("SLT_RD/F3 − SLT_RD/F0"));
    assert!(!text.contains("Martin/f3 − SLT_RD") && !text.contains("SLT_RD/F0 − Martin"));
}

/// The static remedy with a session's own static trial (copied into its folder): the posture is
/// that trial's median girdle angles as the angles stage wrote them for the session (the same
/// GH pivot and Oc), computed independently from the written file.
#[test]
fn a_sessions_own_static_trial_is_its_posture() {
    let martin = both_subjects().join("bioptim_exo_martin");
    let dir = tempfile::tempdir().unwrap();
    let f3 = dir.path().join("data/f3");
    std::fs::create_dir_all(&f3).unwrap();
    for f in c3d_files(&martin.join("f3"))
        .into_iter()
        .chain([martin.join("calibration/martin_statique.c3d")])
    {
        std::fs::copy(&f, f3.join(f.file_name().unwrap())).unwrap();
    }
    let out = dir.path().join("out");
    let map = format!("{MAP},statique=static");
    let res = quick_demo(
        dir.path().join("data"),
        &out,
        false,
        &map,
        Some(OffsetRemedy::Static),
    );
    let (v, from) = res.sessions[0].static_posture.clone().unwrap();
    assert_eq!(from, "f3/martin_statique");
    let written = AnglesTrial::read(&out.join("angles/f3/martin_statique.angles.parquet")).unwrap();
    let median = |k: usize| {
        let mut x: Vec<f64> = written
            .girdle
            .iter()
            .map(|g| g[k])
            .filter(|x| x.is_finite())
            .collect();
        x.sort_by(f64::total_cmp);
        let n = x.len();
        if n % 2 == 1 {
            x[n / 2]
        } else {
            0.5 * (x[n / 2 - 1] + x[n / 2])
        }
    };
    for (k, got) in v.iter().enumerate() {
        let want = median(k);
        assert!((got - want).abs() < 1e-12, "{k}: {got} vs {want}");
    }
    println!(
        "static posture of Martin/f3 (own static trial): φed {:.4}, φpr {:.4} rad",
        v[0], v[1]
    );
}

/// `freexo train` / `evaluate` on a study folder: `--subject` / `--session` pick the trials by
/// the recordings' own metadata, whatever the folder layout; a filter that matches nothing is
/// an error naming it.
#[test]
fn study_folders_are_selected_by_subject_and_session() {
    use freexo_pipeline::motion_map::StudyArg;
    let out = tempfile::tempdir().unwrap();
    let all = angles(&both_subjects(), out.path());
    let pick = |subject: Option<&str>, session: Option<&str>| {
        StudyArg {
            subject: subject.map(str::to_owned),
            session: session.map(str::to_owned),
        }
        .select(&[out.path().to_path_buf()])
    };
    assert_eq!(pick(None, None).unwrap().len(), all.len());
    let f6 = pick(Some("Martin"), Some("f6")).unwrap();
    assert_eq!(f6.len(), 5);
    for f in &f6 {
        let t = AnglesTable::read_parquet(f).unwrap();
        assert_eq!(
            (t.meta.subject.as_str(), t.meta.session.as_str()),
            ("Martin", "f6")
        );
    }
    let slt = pick(Some("SLT_RD"), None).unwrap();
    assert_eq!(slt.len(), 11);
    let e = pick(Some("Martin"), Some("F0")).unwrap_err().to_string();
    assert!(
        e.contains("--subject / --session") && e.contains("Martin / F0"),
        "{e}"
    );
}

/// A functional trial named by the map (`dynamique=functional`) is pooled into the GH pivot and
/// Oc fits of each session of its subject, and of no other subject's; no protocol uses it. On
/// Martin it brings the two sessions' GH (scapula frame) together: 2.6 mm apart, 10.4 mm
/// without it (docs/experiment.md, "Calibration trials").
#[test]
fn a_functional_trial_is_pooled_into_each_session_of_its_subject() {
    let out = tempfile::tempdir().unwrap();
    let map = format!("{MAP},statique=static,dynamique=functional");
    let res = quick_demo(both_subjects(), out.path(), false, &map, None);
    assert!(
        res.notes.iter().any(|n| n
            == "functional trial Martin/martin_dynamique pooled into the GH pivot and Oc fits of Martin/f3, Martin/f6"),
        "{:?}",
        res.notes
    );
    assert!(
        !res.notes.iter().any(|n| n.starts_with("not used (")),
        "{:?}",
        res.notes
    );
    let mut centres = Vec::new();
    for s in &res.sessions {
        assert!(
            s.trials.iter().all(|t| t.motion != "functional"),
            "{}",
            s.label()
        );
        let pivot = s.meta[0].gh_pivot.as_ref().unwrap();
        let pooled = pivot.trials.iter().any(|t| t == "martin_dynamique");
        assert_eq!(
            pooled,
            s.subject == "Martin",
            "{}: {:?}",
            s.label(),
            pivot.trials
        );
        if s.subject == "Martin" {
            centres.push(nalgebra::Vector3::from(pivot.centre_local_m));
        }
    }
    let apart = (centres[0] - centres[1]).norm();
    println!(
        "Martin f3 / f6 GH in the scapula frame {:.1} mm apart",
        apart * 1e3
    );
    assert!(apart < 0.005, "{apart}");
}
