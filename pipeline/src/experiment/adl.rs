//! The paper's experiment on real ADL recordings (one subject, several sessions, one folder
//! per session; e.g. `../shared/datasets/adl/bioptim_exo`): mocap files → `freexo angles`
//! (a marker preset, the motion map) → three protocols, printed as tables with the paper's
//! numbers beside them:
//!
//! - **within-session**: for each session, train on its other ADLs and test on the test motion
//!   (touch head). Both sides share the session's `Oc` and markers, so no offset remedy applies.
//! - **cross-session** (the paper's protocol: session 1 trains, session 2 tests): train on every
//!   trial of the first session, test on every trial of the second, per motion; with the offset
//!   remedy chosen ([`OffsetRemedy`]), and a table of each remedy's effect.
//! - **IK**: CTPPG-IK against J-IK on the test-motion trials of each session, driven by that
//!   session's within-session model.
//! - **report**: `OUT/report/` with the synthetic demo's figures on the real runs (Fig. 8 per
//!   motion, Fig. 10 on the test motion, Fig. 11 CTPPG-IK against J-IK) and `index.html`.
//!
//! Plus the offset analysis ([`SessionOffsets`]): per session the `Oc` fit, the GH pivot fit,
//! marker distances and the rest posture, so that the size of each source can be read.

use super::angles::AnglesTrial;
use super::evaluation::{predict_trial, score};
use super::frames::{PredictionFrames, percentile};
use super::ik_run::{SolverChoice, kinematic_model, run_trial, summarise as ik_summarise};
use super::tables::{TextTable, ik_table, paper_table};
use super::training::{TrainConfig, train};
use crate::angles::{AnglesMeta, AnglesOptions, AnglesTable, GhPivot, MarkerRoles, Role};
use crate::batch::{self, BatchConfig, Progress};
use crate::motion_map::MotionMap;
use crate::presets::Preset;
use crate::{Error, Result};
use freexo_core::human::oc::median;
use freexo_core::human::{Side, ThoraxFrame, girdle_angles};
use freexo_core::mlssvr::MlsSvrParams;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How the girdle angles of different sessions are made comparable (`freexo demo --offsets`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OffsetRemedy {
    /// None: each session's angles about its own pooled `Oc`, as `freexo angles` wrote them.
    None,
    /// Zero the girdle angles to the session's rest posture: subtract, per session, the median
    /// (φed, φpr) of the frames with the arm lowest (φpo at or below the session's 5th
    /// percentile). The rest posture is a calibration measurement (arm hanging at donning), so
    /// the remedy is available on line; predictions are relative to it.
    #[default]
    Rest,
    /// Per-session centring: subtract each session's mean (φed, φpr) over all its frames. It
    /// uses the test session's girdle angles (the quantity predicted), so it is an oracle bound,
    /// not a usable protocol.
    Centre,
}

impl OffsetRemedy {
    /// Every remedy, in table order.
    pub const ALL: [OffsetRemedy; 3] =
        [OffsetRemedy::None, OffsetRemedy::Rest, OffsetRemedy::Centre];

    /// One-line description (printed by the demo).
    pub fn describe(self) -> &'static str {
        match self {
            OffsetRemedy::None => "none (each session's angles about its own pooled Oc)",
            OffsetRemedy::Rest => {
                "rest (girdle angles zeroed to each session's rest posture: median φed, φpr of the frames with φpo ≤ the session's 5th percentile)"
            }
            OffsetRemedy::Centre => {
                "centre (each session's mean φed, φpr subtracted; uses the test session's girdle angles: an oracle bound)"
            }
        }
    }

    /// The `--offsets` spelling.
    pub fn name(self) -> &'static str {
        match self {
            OffsetRemedy::None => "none",
            OffsetRemedy::Rest => "rest",
            OffsetRemedy::Centre => "centre",
        }
    }
}

/// Below this standard deviation of the measured angle (rad) R² is not worth reading: an
/// error as small as the paper's (RMSE 0.02 rad on touch head) already drives it to about 0
/// or below, and RMSE is the figure to read.
pub const R2_MIN_STD_RAD: f64 = 0.03;

/// Quantile of φpo below which a frame counts as rest (arm lowest) for [`OffsetRemedy::Rest`].
pub const REST_QUANTILE: f64 = 0.05;

/// Settings of the real-data experiment.
#[derive(Debug, Clone)]
pub struct AdlConfig {
    /// Directory of mocap files, one sub-folder per session (sorted: the first trains the
    /// cross-session model).
    pub data: PathBuf,
    /// Output directory (`angles/`, `within/`, `cross/`, `ik/`).
    pub out_dir: PathBuf,
    /// Marker preset (default [`crate::presets::S2M_SHOULDER`]).
    pub preset: Preset,
    /// Motions named by the user.
    pub motion_map: Option<MotionMap>,
    /// The offset remedy of the cross-session table.
    pub remedy: OffsetRemedy,
    /// The within-session test motion (the paper: `touch_head`).
    pub test_motion: String,
    /// Training settings (grid, CV, sample cap, filter).
    pub train: TrainConfig,
    /// Kinematic model TOML for the IK (default: the built-in FREE model).
    pub kinematic_model: Option<PathBuf>,
    /// Run the IK comparison.
    pub ik: bool,
}

/// One session's trials and their angles metadata: a (subject, session) of the study.
#[derive(Debug, Clone)]
pub struct Session {
    /// Subject (the recordings' own, `freexo angles`' `subject`).
    pub subject: String,
    /// Session name (the folder).
    pub name: String,
    /// Trials (motion named by the map).
    pub trials: Vec<AnglesTrial>,
    /// Their angles metadata (same order).
    pub meta: Vec<AnglesMeta>,
    /// Source mocap file of each trial.
    pub sources: Vec<PathBuf>,
}

impl Session {
    /// `subject/session`, the name every table row and file of the session carries.
    pub fn label(&self) -> String {
        format!("{}/{}", self.subject, self.name)
    }

    /// All finite (φpo, φed, φpr) of the session.
    fn samples(&self) -> Vec<[f64; 3]> {
        self.trials
            .iter()
            .flat_map(|t| t.humerus.iter().zip(&t.girdle))
            .filter(|(h, g)| h[0].is_finite() && g.iter().all(|v| v.is_finite()))
            .map(|(h, g)| [h[0], g[0], g[1]])
            .collect()
    }

    /// The rest posture: median (φed, φpr) of the frames with φpo ≤ the session's
    /// [`REST_QUANTILE`] quantile, rad.
    pub fn rest_girdle_rad(&self) -> [f64; 2] {
        let s = self.samples();
        let po: Vec<f64> = s.iter().map(|v| v[0]).collect();
        let cut = percentile(&po, REST_QUANTILE);
        let rest: Vec<&[f64; 3]> = s.iter().filter(|v| v[0] <= cut).collect();
        [
            median(&rest.iter().map(|v| v[1]).collect::<Vec<_>>()),
            median(&rest.iter().map(|v| v[2]).collect::<Vec<_>>()),
        ]
    }

    /// The mean (φed, φpr) over the session, rad.
    pub fn mean_girdle_rad(&self) -> [f64; 2] {
        let s = self.samples();
        let n = s.len().max(1) as f64;
        [
            s.iter().map(|v| v[1]).sum::<f64>() / n,
            s.iter().map(|v| v[2]).sum::<f64>() / n,
        ]
    }

    /// The offset a remedy subtracts from this session's girdle angles, rad.
    pub fn offset_rad(&self, r: OffsetRemedy) -> [f64; 2] {
        match r {
            OffsetRemedy::None => [0.0, 0.0],
            OffsetRemedy::Rest => self.rest_girdle_rad(),
            OffsetRemedy::Centre => self.mean_girdle_rad(),
        }
    }

    /// The trials with the remedy's offset subtracted from φed, φpr (θb1, θb2 unchanged: the IK
    /// uses absolute angles).
    pub fn with_remedy(&self, r: OffsetRemedy) -> Vec<AnglesTrial> {
        let off = self.offset_rad(r);
        self.trials
            .iter()
            .map(|t| {
                let mut t = t.clone();
                for g in &mut t.girdle {
                    g[0] -= off[0];
                    g[1] -= off[1];
                }
                t
            })
            .collect()
    }
}

/// One score row of the real-data tables.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AdlRow {
    /// Protocol (`within SLT_RD/F0`, `cross SLT_RD F0→F3`, `leave-one-subject-out`, …).
    pub protocol: String,
    /// The subject tested.
    pub subject: String,
    /// Motion tested.
    pub motion: String,
    /// `mls_svr` or `polynomial`.
    pub model: String,
    /// Samples scored.
    pub n: usize,
    /// Standard deviation of the measured φed, φpr, rad.
    pub std_rad: [f64; 2],
    /// R² of φed, φpr.
    pub r2: [f64; 2],
    /// RMSE of φed, φpr, rad.
    pub rmse_rad: [f64; 2],
    /// Max abs error of φed, φpr, rad.
    pub max_abs_rad: [f64; 2],
}

impl AdlRow {
    /// True when R² of output `k` is not worth reading (std below [`R2_MIN_STD_RAD`], or
    /// not a number).
    pub fn r2_meaningless(&self, k: usize) -> bool {
        self.std_rad[k].is_nan() || self.std_rad[k] < R2_MIN_STD_RAD
    }
}

fn std_of(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = f.len().max(1) as f64;
    let m = f.iter().sum::<f64>() / n;
    (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// Score rows per motion (trials of a motion pooled), both models; `subject` is the tested one.
pub fn rows_by_motion(protocol: &str, subject: &str, frames: &[PredictionFrames]) -> Vec<AdlRow> {
    let mut motions: Vec<String> = Vec::new();
    for p in frames {
        if !motions.contains(&p.motion) {
            motions.push(p.motion.clone());
        }
    }
    let mut rows = Vec::new();
    for m in motions {
        let of: Vec<&PredictionFrames> = frames.iter().filter(|p| p.motion == m).collect();
        let cat = |f: &dyn Fn(&PredictionFrames) -> &Vec<f64>| -> Vec<f64> {
            of.iter().flat_map(|p| f(p).iter().copied()).collect()
        };
        let (ed, pr) = (cat(&|p| &p.phi_ed), cat(&|p| &p.phi_pr));
        for (model, ped, ppr) in [
            ("mls_svr", cat(&|p| &p.mls_ed), cat(&|p| &p.mls_pr)),
            ("polynomial", cat(&|p| &p.poly_ed), cat(&|p| &p.poly_pr)),
        ] {
            let (a, b) = (score(&ed, &ped), score(&pr, &ppr));
            rows.push(AdlRow {
                protocol: protocol.into(),
                subject: subject.into(),
                motion: m.clone(),
                model: model.into(),
                n: a.n,
                std_rad: [std_of(&ed), std_of(&pr)],
                r2: [a.r2, b.r2],
                rmse_rad: [a.rmse_rad, b.rmse_rad],
                max_abs_rad: [a.max_abs_rad, b.max_abs_rad],
            });
        }
    }
    rows
}

/// The paper's figure for a row, when it reports one: touch head RMSE θ1 / θ2 (§4.3, Fig. 10)
/// and the session-2 R² θ2 of its training motions (Fig. 9).
pub fn paper_figure(motion: &str, model: &str) -> String {
    match (motion, model) {
        ("touch_head", "mls_svr") => "RMSE 0.0201 / 0.0125".into(),
        ("touch_head", "polynomial") => "RMSE 0.0242 / 0.0237".into(),
        ("clean_table", "mls_svr") => "R² > 0.8 / 0.952".into(),
        ("reach_to_mouth", "mls_svr") => "R² > 0.8 / 0.592".into(),
        ("arm_cycling", "mls_svr") => "R² > 0.8 / 0.621".into(),
        _ => "—".into(),
    }
}

fn f4(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "—".into()
    }
}

/// The score rows as a table: R² cells are starred where the measured angle's std is below
/// [`R2_MIN_STD_RAD`] (read RMSE there), the paper's figure beside each row.
pub fn score_table(caption: &str, rows: &[AdlRow]) -> TextTable {
    let r2 = |r: &AdlRow, k: usize| {
        let s = f4(r.r2[k]);
        if r.r2_meaningless(k) {
            format!("{s}*")
        } else {
            s
        }
    };
    TextTable {
        caption: format!(
            "{caption}\n(θ1 = φed, θ2 = φpr; * = std of the measured angle < {R2_MIN_STD_RAD} rad: R² is meaningless there, read RMSE)"
        ),
        headers: [
            "protocol",
            "subject",
            "motion",
            "model",
            "n",
            "std θ1/θ2 (rad)",
            "R² θ1",
            "R² θ2",
            "RMSE θ1 (rad)",
            "RMSE θ2 (rad)",
            "max|e| θ1/θ2 (rad)",
            "paper θ1 / θ2",
        ]
        .map(String::from)
        .to_vec(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.protocol.clone(),
                    r.subject.clone(),
                    r.motion.clone(),
                    r.model.clone(),
                    r.n.to_string(),
                    format!("{} / {}", f4(r.std_rad[0]), f4(r.std_rad[1])),
                    r2(r, 0),
                    r2(r, 1),
                    f4(r.rmse_rad[0]),
                    f4(r.rmse_rad[1]),
                    format!("{} / {}", f4(r.max_abs_rad[0]), f4(r.max_abs_rad[1])),
                    paper_figure(&r.motion, &r.model),
                ]
            })
            .collect(),
    }
}

/// Per-session measurements behind the cross-session offset (thorax frame, m and rad).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SessionOffsets {
    /// Session (`subject/session`, [`Session::label`]).
    pub session: String,
    /// Subject.
    pub subject: String,
    /// `Oc`, thorax frame, m.
    pub oc_m: [f64; 3],
    /// Girdle radius r_cs, m.
    pub r_cs_m: f64,
    /// Median |Oc − SC|, m.
    pub oc_sc_m: f64,
    /// Oc sphere fit: RMS residual (m) and coverage.
    pub oc_fit_rms_m: f64,
    /// Coverage of the Oc fit.
    pub oc_fit_coverage: f64,
    /// GH pivot: GH in the scapula frame, m.
    pub gh_local_m: [f64; 3],
    /// GH pivot radius (≈ |GH − E|), m.
    pub gh_radius_m: f64,
    /// GH pivot RMS residual, m.
    pub gh_rms_m: f64,
    /// Median marker distances (lab frame, m): |IJ−PX|, |C7−T8|, |IJ−C7|, |SC−AC|, |AA−TS|,
    /// |TS−AI|, |AA−AI|.
    pub marker_distances_m: [f64; 7],
    /// Median SC in the thorax frame, m.
    pub sc_thorax_m: [f64; 3],
    /// Median GH in the thorax frame at rest (the rest frames), m.
    pub gh_rest_thorax_m: [f64; 3],
    /// Rest posture (φed, φpr), rad.
    pub rest_rad: [f64; 2],
    /// Median φpo of the rest frames, rad.
    pub rest_phi_po_rad: f64,
}

/// Labels of [`SessionOffsets::marker_distances_m`].
pub const MARKER_DISTANCES: [&str; 7] = [
    "|IJ−PX|",
    "|C7−T8|",
    "|IJ−C7|",
    "|SC−AC|",
    "|AA−TS|",
    "|TS−AI|",
    "|AA−AI|",
];

fn med3(v: &[Vector3<f64>]) -> [f64; 3] {
    std::array::from_fn(|k| median(&v.iter().map(|p| p[k]).collect::<Vec<_>>()))
}

/// Measures a session's offsets from its recordings (re-read) and angles metadata.
pub fn session_offsets(s: &Session, roles: &MarkerRoles, side: Side) -> Result<SessionOffsets> {
    let meta = s.meta.first().ok_or_else(|| Error::Malformed {
        path: s.label().into(),
        field: "trials".into(),
        value: "0".into(),
        reason: "a session without trials".into(),
    })?;
    let oc = &meta.oc;
    let pivot: Option<&GhPivot> = meta.gh_pivot.as_ref();
    let mut dist: [Vec<f64>; 7] = Default::default();
    let mut sc = Vec::new();
    let mut gh_rest = Vec::new();
    let rest_cut = {
        let po: Vec<f64> = s.samples().iter().map(|v| v[0]).collect();
        percentile(&po, REST_QUANTILE)
    };
    let opts = AnglesOptions {
        roles: roles.clone(),
        side,
        ..AnglesOptions::default()
    };
    for (src, t) in s.sources.iter().zip(&s.trials) {
        let rec = crate::sniff::read_with(src, &Default::default())?;
        let idx = |r: Role| roles.find(&rec, r);
        let pairs = [
            (Role::IJ, Role::PX),
            (Role::C7, Role::T8),
            (Role::IJ, Role::C7),
            (Role::SC, Role::AC),
            (Role::AA, Role::TS),
            (Role::TS, Role::AI),
            (Role::AA, Role::AI),
        ];
        for f in 0..rec.n_frames {
            let p = |r: Role| idx(r).and_then(|i| rec.position(f, i)).map(Vector3::from);
            for (k, (a, b)) in pairs.iter().enumerate() {
                if let (Some(a), Some(b)) = (p(*a), p(*b)) {
                    dist[k].push((a - b).norm());
                }
            }
            if let (Some(ij), Some(px), Some(c7), Some(t8), Some(scp)) = (
                p(Role::IJ),
                p(Role::PX),
                p(Role::C7),
                p(Role::T8),
                p(Role::SC),
            ) && let Ok(th) = ThoraxFrame::from_landmarks(ij, px, c7, t8)
            {
                sc.push(side.mirror(th.to_thorax(scp)));
            }
        }
        if let Some(pv) = pivot {
            let tp = crate::angles::trial_points(&rec, src, &opts, Some(pv))?;
            for (g, h) in tp.gh.iter().zip(&t.humerus) {
                if let Some(g) = g
                    && h[0] <= rest_cut
                {
                    gh_rest.push(*g);
                }
            }
        }
    }
    let md: [f64; 7] = std::array::from_fn(|k| median(&dist[k]));
    let rest = s.rest_girdle_rad();
    let rest_po = {
        let po: Vec<f64> = s
            .samples()
            .iter()
            .map(|v| v[0])
            .filter(|p| *p <= rest_cut)
            .collect();
        median(&po)
    };
    Ok(SessionOffsets {
        session: s.label(),
        subject: s.subject.clone(),
        oc_m: oc.oc_m,
        r_cs_m: oc.r_cs_m,
        oc_sc_m: oc.sc_distance_median_m.unwrap_or(f64::NAN),
        oc_fit_rms_m: oc.fit.as_ref().map_or(f64::NAN, |f| f.rms_residual_m),
        oc_fit_coverage: oc.fit.as_ref().map_or(f64::NAN, |f| f.coverage),
        gh_local_m: pivot.map_or([f64::NAN; 3], |p| p.centre_local_m),
        gh_radius_m: pivot.map_or(f64::NAN, |p| p.fit.radius_m),
        gh_rms_m: pivot.map_or(f64::NAN, |p| p.fit.rms_residual_m),
        marker_distances_m: md,
        sc_thorax_m: med3(&sc),
        gh_rest_thorax_m: med3(&gh_rest),
        rest_rad: rest,
        rest_phi_po_rad: rest_po,
    })
}

/// Splits the rest-posture difference between two sessions (b − a) into the part due to the
/// `Oc` fit and the part due to GH's position in the thorax frame (marker placement, thorax
/// frame and GH estimate): `[[total φed, total φpr], [Oc part], [GH part]]`, rad.
pub fn rest_decomposition(a: &SessionOffsets, b: &SessionOffsets) -> Option<[[f64; 2]; 3]> {
    let ang = |gh: [f64; 3], oc: [f64; 3]| {
        girdle_angles(Vector3::from(gh), Vector3::from(oc))
            .ok()
            .map(|g| [g.phi_ed_rad, g.phi_pr_rad])
    };
    let aa = ang(a.gh_rest_thorax_m, a.oc_m)?;
    let bb = ang(b.gh_rest_thorax_m, b.oc_m)?;
    let b_with_a_oc = ang(b.gh_rest_thorax_m, a.oc_m)?;
    let d = |x: [f64; 2], y: [f64; 2]| [x[0] - y[0], x[1] - y[1]];
    Some([d(bb, aa), d(bb, b_with_a_oc), d(b_with_a_oc, aa)])
}

/// The offset analysis as two tables: per-session measurements, and the decomposition of the
/// rest-posture difference between the first session and each other one.
pub fn offsets_tables(off: &[SessionOffsets]) -> Vec<TextTable> {
    let mm = |v: [f64; 3]| format!("{:.1}, {:.1}, {:.1}", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3);
    let mut headers: Vec<String> = [
        "session",
        "Oc (mm)",
        "r_cs (mm)",
        "|Oc−SC| (mm)",
        "Oc fit rms (mm) / cov",
        "GH in scapula (mm)",
        "GH pivot r / rms (mm)",
        "SC in thorax (mm)",
        "GH at rest in thorax (mm)",
        "rest φpo / φed / φpr (rad)",
    ]
    .map(String::from)
    .to_vec();
    headers.extend(MARKER_DISTANCES.iter().map(|d| format!("{d} (mm)")));
    let t1 = TextTable {
        caption: "Offset analysis per session (thorax frame; marker distances: medians over frames, lab frame)".into(),
        headers,
        rows: off
            .iter()
            .map(|o| {
                let mut r = vec![
                    o.session.clone(),
                    mm(o.oc_m),
                    format!("{:.1}", o.r_cs_m * 1e3),
                    format!("{:.1}", o.oc_sc_m * 1e3),
                    format!("{:.1} / {:.3}", o.oc_fit_rms_m * 1e3, o.oc_fit_coverage),
                    mm(o.gh_local_m),
                    format!("{:.1} / {:.1}", o.gh_radius_m * 1e3, o.gh_rms_m * 1e3),
                    mm(o.sc_thorax_m),
                    mm(o.gh_rest_thorax_m),
                    format!(
                        "{:.3} / {:.3} / {:.3}",
                        o.rest_phi_po_rad, o.rest_rad[0], o.rest_rad[1]
                    ),
                ];
                r.extend(o.marker_distances_m.iter().map(|d| format!("{:.1}", d * 1e3)));
                r
            })
            .collect(),
    };
    let mut rows = Vec::new();
    // The first session of each subject against each other one of the same subject.
    for (i, a) in off.iter().enumerate() {
        if off[..i].iter().any(|o| o.subject == a.subject) {
            continue;
        }
        for b in off[i + 1..].iter().filter(|o| o.subject == a.subject) {
            if let Some([tot, ocp, ghp]) = rest_decomposition(a, b) {
                for (what, v) in [("total", tot), ("Oc fit", ocp), ("GH position", ghp)] {
                    rows.push(vec![
                        format!("{} − {}", b.session, a.session),
                        what.into(),
                        format!("{:+.4}", v[0]),
                        format!("{:+.4}", v[1]),
                    ]);
                }
            }
        }
    }
    let t2 = TextTable {
        caption: "Rest-posture difference between sessions, split: Oc fit (same GH, the other session's Oc) and GH position (same Oc)".into(),
        headers: ["sessions", "source", "Δφed (rad)", "Δφpr (rad)"]
            .map(String::from)
            .to_vec(),
        rows,
    };
    vec![t1, t2]
}

/// What the real-data experiment produced.
#[derive(Debug, Clone)]
pub struct AdlOutput {
    /// Sessions read (sorted by subject, then name; trials the motion map names).
    pub sessions: Vec<Session>,
    /// Within-session rows (per session, test motion).
    pub within: Vec<AdlRow>,
    /// Cross-session rows with the chosen remedy (per subject and motion).
    pub cross: Vec<AdlRow>,
    /// Leave-one-subject-out rows with the chosen remedy (per tested subject and motion;
    /// empty with one subject).
    pub loso: Vec<AdlRow>,
    /// Cross-session rows per remedy (fixed hyper-parameters), all remedies.
    pub remedies: Vec<(OffsetRemedy, Vec<AdlRow>)>,
    /// Offset analysis per session.
    pub offsets: Vec<SessionOffsets>,
    /// Tables, in print order.
    pub tables: Vec<TextTable>,
    /// Notes (skipped files, choices).
    pub notes: Vec<String>,
    /// Wall time per stage, s.
    pub stage_s: Vec<(String, f64)>,
}

fn predict_all(
    model: &super::model_file::GirdleModel,
    trials: &[AnglesTrial],
) -> Result<Vec<PredictionFrames>> {
    trials
        .iter()
        .map(|t| predict_trial(model, t, model.doc.filter_hz))
        .collect()
}

/// Appends each of `warnings` to `notes` as `warning: {context}: {w}`, once (a fallback or
/// degraded method of any stage is shown, never silent: docs/angles.md#warnings).
fn warn(notes: &mut Vec<String>, context: &str, warnings: &[String]) {
    for w in warnings {
        let line = format!("warning: {context}: {w}");
        if !notes.contains(&line) {
            notes.push(line);
        }
    }
}

/// Runs the experiment (see the module docs). `progress` reports the grid searches.
pub fn run_adl(cfg: &AdlConfig, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<AdlOutput> {
    let mut stage_s = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &str, stage_s: &mut Vec<(String, f64)>| {
        stage_s.push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let mut notes = Vec::new();
    let side = Side::Right;
    // 1. angles, one Oc and one GH pivot per session (folder)
    let inputs = batch::discover(
        std::slice::from_ref(&cfg.data),
        crate::commands::convert::looks_like_mocap,
    )?;
    if inputs.is_empty() {
        return Err(Error::Malformed {
            path: cfg.data.clone(),
            field: "--data".into(),
            value: cfg.data.display().to_string(),
            reason: "no mocap files (C3D, CSV, TRC, TSV) found".into(),
        });
    }
    let angles_dir = cfg.out_dir.join("angles");
    let bcfg = BatchConfig::new("angles", angles_dir).progress(Progress::Quiet);
    let roles = MarkerRoles::from_preset(&cfg.preset, side);
    let base = AnglesOptions {
        side,
        motion_map: cfg.motion_map.clone(),
        gh_preferred: crate::commands::angles::preset_gh(&cfg.preset)?,
        ..AnglesOptions::default()
    };
    let report = crate::commands::angles::run_inputs(
        &bcfg,
        &inputs,
        &Default::default(),
        Some(&cfg.preset),
        &base,
    );
    report.write_json(&bcfg)?;
    let mut sessions: Vec<Session> = Vec::new();
    let mut unmapped: Vec<String> = Vec::new();
    for (inp, f) in inputs.iter().zip(&report.files) {
        warn(&mut notes, &inp.path.display().to_string(), &f.warnings);
        let Some(out) = f.outputs.first() else {
            notes.push(format!(
                "angles failed for {}: {}",
                inp.path.display(),
                f.message
            ));
            continue;
        };
        let table = AnglesTable::read_parquet(out)?;
        let mut trial = AnglesTrial::read(out)?;
        if let Some(m) = &cfg.motion_map
            && !m.apply(std::slice::from_mut(&mut trial)).is_empty()
        {
            // Not an ADL of the map (a static or functional calibration trial, say): its
            // angles are written, but no protocol trains or tests on it.
            unmapped.push(format!("{}/{}", table.meta.subject, trial.trial));
            continue;
        }
        let (subject, name) = (table.meta.subject.clone(), table.meta.session.clone());
        let s = match sessions
            .iter_mut()
            .position(|s| s.subject == subject && s.name == name)
        {
            Some(i) => &mut sessions[i],
            None => {
                sessions.push(Session {
                    subject,
                    name,
                    trials: vec![],
                    meta: vec![],
                    sources: vec![],
                });
                sessions.last_mut().expect("just pushed")
            }
        };
        s.trials.push(trial);
        s.meta.push(table.meta);
        s.sources.push(inp.path.clone());
    }
    sessions.sort_by(|a, b| (&a.subject, &a.name).cmp(&(&b.subject, &b.name)));
    if !unmapped.is_empty() {
        notes.push(format!(
            "not used ({} trials no pattern of the motion map names): {}",
            unmapped.len(),
            unmapped.join(", ")
        ));
    }
    let subjects: Vec<String> = sessions.iter().fold(Vec::new(), |mut v, s| {
        if !v.contains(&s.subject) {
            v.push(s.subject.clone());
        }
        v
    });
    lap("angles", &mut stage_s);
    if sessions.is_empty() {
        return Err(Error::NoUsableFrames {
            path: cfg.data.clone(),
            frames: 0,
            reason: format!("no trial gave angles: {}", notes.join("; ")),
        });
    }

    // 2. within-session: train on the other ADLs, test on the test motion
    let kin = kinematic_model(cfg.kinematic_model.as_deref())?;
    let mut within = Vec::new();
    let mut ik_runs = Vec::new();
    // Per-frame predictions for the report's figures: within-session first (Fig. 10 is its
    // test motion), then cross-session.
    let mut report_predictions: Vec<PredictionFrames> = Vec::new();
    for s in &sessions {
        let label = s.label();
        let (test, rest): (Vec<AnglesTrial>, Vec<AnglesTrial>) = s
            .trials
            .iter()
            .cloned()
            .partition(|t| t.motion == cfg.test_motion);
        if test.is_empty() || rest.is_empty() {
            notes.push(format!(
                "within-session {label}: skipped ({} {} trial(s), {} other)",
                test.len(),
                cfg.test_motion,
                rest.len()
            ));
            continue;
        }
        let tc = TrainConfig {
            motions: vec![],
            poly_motions: vec![],
            ..cfg.train.clone()
        };
        let names: Vec<String> = rest.iter().map(|t| t.path.display().to_string()).collect();
        let out = train(&rest, &names, &tc, progress)?;
        let within_s = format!("within {label}");
        warn(&mut notes, &within_s, &out.model.doc.warnings);
        let model_path = cfg.out_dir.join(format!(
            "within_{}.model.json",
            super::io::file_safe(&label)
        ));
        super::io::write_bytes(&model_path, out.model.to_json().as_bytes())?;
        let frames = predict_all(&out.model, &test)?;
        for f in &frames {
            warn(&mut notes, &format!("{within_s}: {}", f.trial), &f.warnings);
        }
        within.extend(rows_by_motion(&within_s, &s.subject, &frames));
        report_predictions.extend(frames);
        if cfg.ik {
            for t in &test {
                match run_trial(&out.model, &kin, t, SolverChoice::Both) {
                    Ok(r) => ik_runs.extend(r.into_iter().map(|mut f| {
                        warn(&mut notes, &format!("{within_s}: {}", f.trial), &f.warnings);
                        f.motion = format!("{} ({label})", f.motion);
                        f
                    })),
                    Err(e) => notes.push(format!("ik skipped: {e}")),
                }
            }
        }
    }
    lap("within", &mut stage_s);

    // 3. cross-session, per subject: its first session trains, each other one tests
    let mut cross = Vec::new();
    let mut remedies: Vec<(OffsetRemedy, Vec<AdlRow>)> =
        OffsetRemedy::ALL.iter().map(|r| (*r, Vec::new())).collect();
    for subject in &subjects {
        let own: Vec<&Session> = sessions.iter().filter(|s| &s.subject == subject).collect();
        let [a, others @ ..] = own.as_slice() else {
            continue;
        };
        if others.is_empty() {
            notes.push(format!("cross-session {subject}: skipped (one session)"));
            continue;
        }
        let train_trials = a.with_remedy(cfg.remedy);
        let names: Vec<String> = train_trials
            .iter()
            .map(|t| t.path.display().to_string())
            .collect();
        let out = train(&train_trials, &names, &cfg.train, progress)?;
        warn(
            &mut notes,
            &format!("cross {}", a.label()),
            &out.model.doc.warnings,
        );
        let params: MlsSvrParams = out.params;
        super::io::write_bytes(
            &cfg.out_dir.join(format!(
                "cross_{}.model.json",
                super::io::file_safe(&a.label())
            )),
            out.model.to_json().as_bytes(),
        )?;
        for b in others {
            let proto = format!("cross {subject} {}→{}", a.name, b.name);
            let frames = predict_all(&out.model, &b.with_remedy(cfg.remedy))?;
            for f in &frames {
                warn(&mut notes, &format!("{proto}: {}", f.trial), &f.warnings);
            }
            cross.extend(rows_by_motion(&proto, subject, &frames));
            report_predictions.extend(frames);
            // each remedy with the hyper-parameters chosen above, all motions pooled
            for (r, rows) in &mut remedies {
                let tt = a.with_remedy(*r);
                let fixed = TrainConfig {
                    fixed: Some(params),
                    ..cfg.train.clone()
                };
                let m = train(&tt, &names, &fixed, progress)?;
                warn(
                    &mut notes,
                    &format!("cross {}, offsets {}", a.label(), r.name()),
                    &m.model.doc.warnings,
                );
                let mut frames = predict_all(&m.model, &b.with_remedy(*r))?;
                for f in &mut frames {
                    f.motion = "all".into();
                }
                rows.extend(rows_by_motion(
                    &format!("{proto}, offsets {}", r.name()),
                    subject,
                    &frames,
                ));
            }
        }
    }
    if cross.is_empty() {
        notes.push("cross-session: skipped (no subject has two sessions)".into());
    }
    lap("cross", &mut stage_s);

    // 3b. leave-one-subject-out: every other subject's sessions train, this one's test
    let mut loso = Vec::new();
    if subjects.len() >= 2 {
        for subject in &subjects {
            let (test_s, train_s): (Vec<&Session>, Vec<&Session>) =
                sessions.iter().partition(|s| &s.subject == subject);
            let train_trials: Vec<AnglesTrial> = train_s
                .iter()
                .flat_map(|s| s.with_remedy(cfg.remedy))
                .collect();
            let names: Vec<String> = train_trials
                .iter()
                .map(|t| t.path.display().to_string())
                .collect();
            let proto = format!(
                "leave-one-subject-out: {} → {subject}",
                train_s
                    .iter()
                    .map(|s| s.label())
                    .collect::<Vec<_>>()
                    .join(" + ")
            );
            let out = train(&train_trials, &names, &cfg.train, progress)?;
            warn(&mut notes, &proto, &out.model.doc.warnings);
            super::io::write_bytes(
                &cfg.out_dir
                    .join(format!("loso_{}.model.json", super::io::file_safe(subject))),
                out.model.to_json().as_bytes(),
            )?;
            let test: Vec<AnglesTrial> = test_s
                .iter()
                .flat_map(|s| s.with_remedy(cfg.remedy))
                .collect();
            let frames = predict_all(&out.model, &test)?;
            for f in &frames {
                warn(&mut notes, &format!("{proto}: {}", f.trial), &f.warnings);
            }
            loso.extend(rows_by_motion(&proto, subject, &frames));
        }
    }
    lap("leave-one-subject-out", &mut stage_s);

    // 4. offsets
    let mut offsets = Vec::new();
    for s in &sessions {
        match session_offsets(s, &roles, side) {
            Ok(o) => offsets.push(o),
            Err(e) => notes.push(format!("offset analysis {}: {e}", s.label())),
        }
    }
    lap("offsets", &mut stage_s);

    let mut tables = offsets_tables(&offsets);
    tables.push(score_table(
        &format!(
            "Within-session: train on the session's other ADLs, test on {}",
            cfg.test_motion
        ),
        &within,
    ));
    tables.push(score_table(
        &format!(
            "Cross-session (the paper's protocol: first session trains, the next tests), offsets: {}",
            cfg.remedy.describe()
        ),
        &cross,
    ));
    if !loso.is_empty() {
        tables.push(score_table(
            &format!(
                "Leave-one-subject-out: every other subject's sessions train, the subject's own sessions test, offsets: {}",
                cfg.remedy.describe()
            ),
            &loso,
        ));
    }
    let all_remedies: Vec<AdlRow> = remedies.iter().flat_map(|(_, r)| r.clone()).collect();
    if !all_remedies.is_empty() {
        tables.push(score_table(
            "Cross-session per offset remedy (all test trials pooled; hyper-parameters of the chosen remedy's grid search)",
            &all_remedies,
        ));
    }
    let mut ik_summaries = Vec::new();
    if !ik_runs.is_empty() {
        let s = ik_summarise(&ik_runs, "within-session models", vec![]);
        tables.push(ik_table(&s));
        ik_summaries.push(s);
    }
    tables.push(paper_table());
    // 5. the report: the same figures as the synthetic demo's (Fig. 8 per motion, Fig. 10 on
    // the test motion, Fig. 11 CTPPG-IK vs J-IK) on the real predictions and IK runs.
    if !report_predictions.is_empty() || !ik_runs.is_empty() {
        let inputs = super::report::ReportInputs {
            predictions: report_predictions,
            ik: ik_runs,
            evaluate: vec![],
            ik_summaries,
        };
        let out =
            super::report::build_report(&inputs, &cfg.out_dir.join("report"), &cfg.test_motion)?;
        notes.push(format!(
            "figures: {} ({})",
            out.index.display(),
            out.figures.join(", ")
        ));
    }
    lap("report", &mut stage_s);
    notes.push(format!("offset remedy used: {}", cfg.remedy.describe()));
    Ok(AdlOutput {
        sessions,
        within,
        cross,
        loso,
        remedies,
        offsets,
        tables,
        notes,
        stage_s,
    })
}

/// True when `dir` holds mocap files and no `*.angles.parquet` (the real-data path of
/// `freexo demo`).
pub fn is_mocap_dir(dir: &Path) -> bool {
    batch::discover(
        &[dir.to_path_buf()],
        crate::commands::convert::looks_like_mocap,
    )
    .is_ok_and(|v| !v.is_empty())
}
