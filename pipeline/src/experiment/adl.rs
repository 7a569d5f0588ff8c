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
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OffsetRemedy {
    /// None: each session's angles about its own pooled `Oc`, as `freexo angles` wrote them.
    None,
    /// Zero the girdle angles to the session's rest posture: subtract, per session, the median
    /// (φed, φpr) of the frames with the arm lowest (φpo at or below the session's 5th
    /// percentile). The rest posture is a calibration measurement (arm hanging at donning), so
    /// the remedy is available on line; predictions are relative to it.
    Rest,
    /// Zero the girdle angles to the subject's recorded static posture: the trials the motion
    /// map names [`STATIC_MOTION`] (the session's own, else the subject's from any folder, e.g.
    /// `calibration/`), their markers put through *this* session's GH pivot and `Oc`, median
    /// (φed, φpr). A fixed posture seen through each session's estimates: what differs between
    /// sessions is the estimates (and any re-placed markers), not the posture. Unavailable for
    /// a subject without a static trial.
    Static,
    /// Per-session centring: subtract each session's mean (φed, φpr) over all its frames. It
    /// uses the test session's girdle angles (the quantity predicted), so it is an oracle bound,
    /// not a usable protocol.
    Centre,
}

impl OffsetRemedy {
    /// Every remedy, in table order.
    pub const ALL: [OffsetRemedy; 4] = [
        OffsetRemedy::None,
        OffsetRemedy::Rest,
        OffsetRemedy::Static,
        OffsetRemedy::Centre,
    ];

    /// One-line description (printed by the demo).
    pub fn describe(self) -> &'static str {
        match self {
            OffsetRemedy::None => "none (each session's angles about its own pooled Oc)",
            OffsetRemedy::Rest => {
                "rest (girdle angles zeroed to each session's rest posture: median φed, φpr of the frames with φpo ≤ the session's --rest-quantile quantile, 0.05 by default)"
            }
            OffsetRemedy::Static => {
                "static (girdle angles zeroed to the subject's recorded static posture, seen through each session's GH pivot and Oc)"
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
            OffsetRemedy::Static => "static",
            OffsetRemedy::Centre => "centre",
        }
    }
}

/// Below this standard deviation of the measured angle (rad) R² is not worth reading: an
/// error as small as the paper's (RMSE 0.02 rad on touch head) already drives it to about 0
/// or below, and RMSE is the figure to read.
pub const R2_MIN_STD_RAD: f64 = 0.03;

/// Default quantile of φpo below which a frame counts as rest (arm lowest) for
/// [`OffsetRemedy::Rest`] ([`AdlConfig::rest_quantile`], `freexo demo --rest-quantile`).
pub const REST_QUANTILE: f64 = 0.05;

/// The motion a motion map gives a static calibration trial (e.g. `statique=static`): no
/// protocol trains or tests on it; [`OffsetRemedy::Static`] reads its posture.
pub const STATIC_MOTION: &str = "static";

/// The motion a motion map gives a functional (range-of-motion) trial (e.g.
/// `dynamique=functional`): no protocol trains or tests on it; it is pooled into the GH pivot
/// and `Oc` fits of every session of its subject.
pub const FUNCTIONAL_MOTION: &str = "functional";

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
    /// The offset remedy of the cross-session and leave-one-subject-out tables; `None`: every
    /// remedy side by side (the grid search on the angles as written, `none`, and each remedy
    /// trained with those hyper-parameters).
    pub remedy: Option<OffsetRemedy>,
    /// The within-session test motion (the paper: `touch_head`).
    pub test_motion: String,
    /// Training settings (grid, CV, sample cap, filter).
    pub train: TrainConfig,
    /// Kinematic model TOML for the IK (default: the built-in FREE model).
    pub kinematic_model: Option<PathBuf>,
    /// Run the IK comparison.
    pub ik: bool,
    /// Quantile of φpo below which a frame counts as rest ([`OffsetRemedy::Rest`]), in (0, 1).
    pub rest_quantile: f64,
    /// How GH is obtained (`None`: the preset's choice, [`Preset::gh`]).
    pub gh_method: Option<crate::angles::GhMethod>,
    /// GH methods also run, side by side: the angles again with each, and the pooled
    /// cross-session table per remedy (the hyper-parameters of the main grid search).
    pub gh_alternatives: Vec<crate::angles::GhMethod>,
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
    /// The recorded static posture through this session's GH pivot and `Oc` (median φed,
    /// φpr, rad; [`OffsetRemedy::Static`]), and where it came from; `None` without a static
    /// trial of the subject.
    pub static_posture: Option<([f64; 2], String)>,
    /// Quantile of φpo below which a frame counts as rest ([`AdlConfig::rest_quantile`]).
    pub rest_quantile: f64,
}

impl Session {
    /// `subject/session`, the name every table row and file of the session carries.
    pub fn label(&self) -> String {
        format!("{}/{}", self.subject, self.name)
    }

    /// The angles metadata of its first trial (the session's `Oc` and GH pivot are shared by
    /// all); an error for a session without trials.
    pub fn first_meta(&self) -> Result<&AnglesMeta> {
        self.meta.first().ok_or_else(|| Error::Malformed {
            path: self.label().into(),
            field: "trials".into(),
            value: "0".into(),
            reason: "a session without trials".into(),
        })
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
    /// [`Self::rest_quantile`] quantile, rad.
    pub fn rest_girdle_rad(&self) -> [f64; 2] {
        let s = self.samples();
        let po: Vec<f64> = s.iter().map(|v| v[0]).collect();
        let cut = percentile(&po, self.rest_quantile);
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

    /// The offset a remedy subtracts from this session's girdle angles, rad; `None` when the
    /// remedy has nothing to go on (static: no static trial of the subject).
    pub fn offset_rad(&self, r: OffsetRemedy) -> Option<[f64; 2]> {
        match r {
            OffsetRemedy::None => Some([0.0, 0.0]),
            OffsetRemedy::Rest => Some(self.rest_girdle_rad()),
            OffsetRemedy::Static => self.static_posture.as_ref().map(|(v, _)| *v),
            OffsetRemedy::Centre => Some(self.mean_girdle_rad()),
        }
    }

    /// The trials with the remedy's offset subtracted from φed, φpr (θb1, θb2 unchanged: the IK
    /// uses absolute angles); `None` when the remedy is unavailable ([`Self::offset_rad`]).
    pub fn with_remedy(&self, r: OffsetRemedy) -> Option<Vec<AnglesTrial>> {
        let off = self.offset_rad(r)?;
        Some(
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
                .collect(),
        )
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
    /// The spread over the test trials pooled in the row: each trial scored alone, (trial,
    /// RMSE φed, φpr), rad.
    pub per_trial_rmse_rad: Vec<(String, [f64; 2])>,
}

impl AdlRow {
    /// The smallest and largest per-trial RMSE of output `k` (0 = φed, 1 = φpr), rad.
    pub fn trial_rmse_range_rad(&self, k: usize) -> [f64; 2] {
        let v = self
            .per_trial_rmse_rad
            .iter()
            .map(|(_, e)| e[k])
            .filter(|e| e.is_finite());
        [
            v.clone().fold(f64::INFINITY, f64::min),
            v.fold(f64::NEG_INFINITY, f64::max),
        ]
    }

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
            let per_trial_rmse_rad: Vec<(String, [f64; 2])> = of
                .iter()
                .map(|p| {
                    let (m_ed, m_pr) = if model == "mls_svr" {
                        (&p.mls_ed, &p.mls_pr)
                    } else {
                        (&p.poly_ed, &p.poly_pr)
                    };
                    let e = [
                        score(&p.phi_ed, m_ed).rmse_rad,
                        score(&p.phi_pr, m_pr).rmse_rad,
                    ];
                    (p.trial.clone(), e)
                })
                .collect();
            rows.push(AdlRow {
                per_trial_rmse_rad,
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
    // one trial: its RMSE is the row's, no spread to show
    let spread = |r: &AdlRow, k: usize| match r.per_trial_rmse_rad.len() {
        0 | 1 => "—".to_string(),
        n => {
            let [lo, hi] = r.trial_rmse_range_rad(k);
            format!("{n}: {}–{}", f4(lo), f4(hi))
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
            "per trial: RMSE θ1 min–max",
            "RMSE θ2 min–max",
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
                    spread(r, 0),
                    spread(r, 1),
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
    let meta = s.first_meta()?;
    let oc = &meta.oc;
    let pivot: Option<&GhPivot> = meta.gh_pivot.as_ref();
    let mut dist: [Vec<f64>; 7] = Default::default();
    let mut sc = Vec::new();
    let mut gh_rest = Vec::new();
    let rest_cut = {
        let po: Vec<f64> = s.samples().iter().map(|v| v[0]).collect();
        percentile(&po, s.rest_quantile)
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

/// The static posture of the trials `statics` (mocap files) seen through session `s`'s GH
/// estimate and `Oc`: GH per frame from the static markers by `opts`' GH method (the session's
/// pivot, scapula frame, when it has one), girdle angles about the session's `Oc`, median
/// (φed, φpr) over every frame, rad ([`OffsetRemedy::Static`]). Errors name the file
/// (unreadable, no usable frame).
pub fn static_posture_rad(
    statics: &[PathBuf],
    s: &Session,
    opts: &AnglesOptions,
) -> Result<[f64; 2]> {
    let meta = s.first_meta()?;
    let oc = Vector3::from(meta.oc.oc_m);
    let (mut ed, mut pr) = (Vec::new(), Vec::new());
    for src in statics {
        let rec = crate::sniff::read_with(src, &Default::default())?;
        let tp = crate::angles::trial_points(&rec, src, opts, meta.gh_pivot.as_ref())?;
        for g in tp.gh.iter().flatten() {
            if let Ok(a) = girdle_angles(*g, oc) {
                ed.push(a.phi_ed_rad);
                pr.push(a.phi_pr_rad);
            }
        }
    }
    if ed.is_empty() {
        return Err(Error::NoUsableFrames {
            path: statics.first().cloned().unwrap_or_default(),
            frames: 0,
            reason: format!("no frame of the static trial(s) gave GH for {}", s.label()),
        });
    }
    Ok([median(&ed), median(&pr)])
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
    /// Per alternative GH method ([`AdlConfig::gh_alternatives`]): the pooled cross-session
    /// rows of every remedy.
    pub gh_alternatives: Vec<(crate::angles::GhMethod, Vec<AdlRow>)>,
    /// Offset analysis per session.
    pub offsets: Vec<SessionOffsets>,
    /// Tables, in print order.
    pub tables: Vec<TextTable>,
    /// Notes (skipped files, choices).
    pub notes: Vec<String>,
    /// Wall time per stage, s.
    pub stage_s: Vec<(String, f64)>,
}

impl AdlOutput {
    /// Every score row as one JSON document (`OUT/adl.json` of `freexo demo --data`): the
    /// settings, the sessions with their rest and static postures, and the within-session,
    /// cross-session, leave-one-subject-out and per-remedy rows ([`AdlRow`], rad).
    pub fn to_json(&self, cfg: &AdlConfig) -> String {
        let sessions: Vec<serde_json::Value> = self
            .sessions
            .iter()
            .map(|s| {
                serde_json::json!({
                    "session": s.label(),
                    "trials": s.trials.iter().map(|t| &t.trial).collect::<Vec<_>>(),
                    "rest_rad": s.rest_girdle_rad(),
                    "static_rad": s.static_posture.as_ref().map(|(v, _)| v),
                    "static_from": s.static_posture.as_ref().map(|(_, f)| f),
                })
            })
            .collect();
        let remedies: Vec<serde_json::Value> = self
            .remedies
            .iter()
            .map(|(r, rows)| serde_json::json!({"remedy": r, "rows": rows}))
            .collect();
        let doc = serde_json::json!({
            "format": "freexo-adl-scores",
            "version": 1,
            "settings": {
                "data": cfg.data.display().to_string(),
                "preset": cfg.preset.name,
                "motion_map": cfg.motion_map.as_ref().map(|m| m.to_inline()),
                "remedy": cfg.remedy,
                "rest_quantile": cfg.rest_quantile,
                "gh_method": cfg.gh_method,
                "filter_hz": cfg.train.filter_hz,
                "grid_points": cfg.train.grid.len(),
                "max_samples": cfg.train.max_samples,
            },
            "sessions": sessions,
            "within": self.within,
            "cross": self.cross,
            "leave_one_subject_out": self.loso,
            "remedies": remedies,
            "gh_alternatives": self
                .gh_alternatives
                .iter()
                .map(|(m, rows)| serde_json::json!({"gh_method": m, "rows": rows}))
                .collect::<Vec<_>>(),
            "notes": self.notes,
        });
        serde_json::to_string_pretty(&doc).unwrap_or_default()
    }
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

/// The angles stage on `cfg.data` with `gh_method` (`None`: the preset's), written under
/// `angles_dir`, grouped into the study's sessions (sorted by subject, then name; trials the
/// motion map names), each with its static posture; notes (failures, unmapped trials, the
/// stage's warnings) appended to `notes`.
fn load_sessions(
    cfg: &AdlConfig,
    gh_method: Option<crate::angles::GhMethod>,
    angles_dir: &Path,
    notes: &mut Vec<String>,
) -> Result<Vec<Session>> {
    let side = Side::Right;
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
    let bcfg = BatchConfig::new("angles", angles_dir.to_path_buf()).progress(Progress::Quiet);
    let roles = MarkerRoles::from_preset(&cfg.preset, side);
    let base = AnglesOptions {
        side,
        motion_map: cfg.motion_map.clone(),
        gh_method: gh_method.unwrap_or_default(),
        gh_preferred: match gh_method {
            None => crate::commands::angles::preset_gh(&cfg.preset)?,
            Some(_) => None,
        },
        ..AnglesOptions::default()
    };
    if !(cfg.rest_quantile > 0.0 && cfg.rest_quantile < 1.0) {
        return Err(Error::Malformed {
            path: cfg.data.clone(),
            field: "--rest-quantile".into(),
            value: cfg.rest_quantile.to_string(),
            reason: "a quantile in (0, 1)".into(),
        });
    }
    // A functional trial (the map names it `functional`) is pooled into the GH pivot and Oc
    // fits of every other session of its subject: a copy of it in each session's folder under
    // OUT/functional/, and the angles stage once more.
    let mut inputs = inputs;
    let first_note = notes.len();
    let mut staged = false;
    let mut sessions: Vec<Session>;
    let mut unmapped: Vec<String>;
    // (subject, session, trial, source) of the static and the functional calibration trials
    let mut statics: Vec<(String, String, String, PathBuf)>;
    let mut functionals: Vec<(String, String, String, PathBuf)>;
    loop {
        let report = crate::commands::angles::run_inputs(
            &bcfg,
            &inputs,
            &Default::default(),
            Some(&cfg.preset),
            &base,
        );
        report.write_json(&bcfg)?;
        sessions = Vec::new();
        unmapped = Vec::new();
        statics = Vec::new();
        functionals = Vec::new();
        for (inp, f) in inputs.iter().zip(&report.files) {
            warn(notes, &inp.path.display().to_string(), &f.warnings);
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
            if trial.motion == STATIC_MOTION {
                statics.push((subject, name, trial.trial.clone(), inp.path.clone()));
                continue;
            }
            if trial.motion == FUNCTIONAL_MOTION {
                functionals.push((subject, name, trial.trial.clone(), inp.path.clone()));
                continue;
            }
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
                        static_posture: None,
                        rest_quantile: cfg.rest_quantile,
                    });
                    sessions.last_mut().expect("just pushed")
                }
            };
            s.trials.push(trial);
            s.meta.push(table.meta);
            s.sources.push(inp.path.clone());
        }
        if staged || functionals.is_empty() {
            break;
        }
        for (subject, from, _, src) in &functionals {
            for s in sessions
                .iter()
                .filter(|s| &s.subject == subject && &s.name != from)
            {
                let name = src.file_name().map(PathBuf::from).unwrap_or_default();
                let rel = PathBuf::from("functional")
                    .join(super::io::file_safe(subject))
                    .join(&s.name)
                    .join(&name);
                let dst = cfg.out_dir.join(&rel);
                let bytes = std::fs::read(src).map_err(|e| Error::Io {
                    path: src.clone(),
                    source: e,
                })?;
                batch::write_bytes(&dst, &bytes)?;
                inputs.push(batch::Input { path: dst, rel });
            }
        }
        notes.truncate(first_note);
        staged = true;
    }
    // one note per functional trial, naming the sessions its copies joined
    let staged_dir = cfg.out_dir.join("functional");
    let (copies, originals): (Vec<_>, Vec<_>) = functionals
        .iter()
        .partition(|f| f.3.starts_with(&staged_dir));
    for (subject, _, trial, _) in originals {
        let into: Vec<String> = copies
            .iter()
            .filter(|g| &g.0 == subject && &g.2 == trial)
            .map(|g| format!("{subject}/{}", g.1))
            .collect();
        notes.push(format!(
            "functional trial {subject}/{trial} pooled into the GH pivot and Oc fits of {}",
            if into.is_empty() {
                "no other session".to_string()
            } else {
                into.join(", ")
            }
        ));
    }
    sessions.sort_by(|a, b| (&a.subject, &a.name).cmp(&(&b.subject, &b.name)));
    // The static posture of each session: its own static trials, else its subject's.
    for s in &mut sessions {
        let own: Vec<&(String, String, String, PathBuf)> = statics
            .iter()
            .filter(|t| t.0 == s.subject && t.1 == s.name)
            .collect();
        let used = if own.is_empty() {
            statics.iter().filter(|t| t.0 == s.subject).collect()
        } else {
            own
        };
        if used.is_empty() {
            continue;
        }
        let paths: Vec<PathBuf> = used.iter().map(|t| t.3.clone()).collect();
        let from = used
            .iter()
            .map(|t| format!("{}/{}", t.1, t.2))
            .collect::<Vec<_>>()
            .join(", ");
        let opts = AnglesOptions {
            roles: roles.clone(),
            ..base.clone()
        };
        match static_posture_rad(&paths, s, &opts) {
            Ok(v) => {
                notes.push(format!(
                    "static posture of {} from {from}: φed {:.4}, φpr {:.4} rad (through the session's GH estimate and Oc)",
                    s.label(),
                    v[0],
                    v[1]
                ));
                s.static_posture = Some((v, from));
            }
            Err(e) => notes.push(format!("static posture of {}: {e}", s.label())),
        }
    }
    if !unmapped.is_empty() {
        notes.push(format!(
            "not used ({} no pattern of the motion map names): {}",
            if unmapped.len() == 1 {
                "1 trial".to_string()
            } else {
                format!("{} trials", unmapped.len())
            },
            unmapped.join(", ")
        ));
    }
    Ok(sessions)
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
    let roles = MarkerRoles::from_preset(&cfg.preset, side);
    let sessions = load_sessions(cfg, cfg.gh_method, &cfg.out_dir.join("angles"), &mut notes)?;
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

    // 3. cross-session, per subject: its first session trains, each other one tests. The grid
    // search runs once, on the chosen remedy (or on the angles as written when every remedy
    // is shown); each other remedy is trained with those hyper-parameters.
    let search = cfg.remedy.unwrap_or(OffsetRemedy::None);
    let shown: Vec<OffsetRemedy> = cfg.remedy.map_or(OffsetRemedy::ALL.to_vec(), |r| vec![r]);
    let mut cross = Vec::new();
    let mut remedies: Vec<(OffsetRemedy, Vec<AdlRow>)> =
        OffsetRemedy::ALL.iter().map(|r| (*r, Vec::new())).collect();
    // the hyper-parameters of each subject's cross-session search, for the GH alternatives
    let mut cross_params: Vec<(String, MlsSvrParams)> = Vec::new();
    let fixed = |params: MlsSvrParams| TrainConfig {
        fixed: Some(params),
        ..cfg.train.clone()
    };
    for subject in &subjects {
        let own: Vec<&Session> = sessions.iter().filter(|s| &s.subject == subject).collect();
        let [a, others @ ..] = own.as_slice() else {
            continue;
        };
        if others.is_empty() {
            notes.push(format!("cross-session {subject}: skipped (one session)"));
            continue;
        }
        let names: Vec<String> = a
            .trials
            .iter()
            .map(|t| t.path.display().to_string())
            .collect();
        let Some(search_trials) = a.with_remedy(search) else {
            notes.push(format!(
                "cross-session {subject}: skipped (offsets {}: {} has no static trial)",
                search.name(),
                a.label()
            ));
            continue;
        };
        let searched = train(&search_trials, &names, &cfg.train, progress)?;
        warn(
            &mut notes,
            &format!("cross {}", a.label()),
            &searched.model.doc.warnings,
        );
        let params: MlsSvrParams = searched.params;
        cross_params.push((subject.clone(), params));
        super::io::write_bytes(
            &cfg.out_dir.join(format!(
                "cross_{}.model.json",
                super::io::file_safe(&a.label())
            )),
            searched.model.to_json().as_bytes(),
        )?;
        for (r, pooled) in &mut remedies {
            let (Some(tt), true) = (
                a.with_remedy(*r),
                others.iter().all(|b| b.offset_rad(*r).is_some()),
            ) else {
                notes.push(format!(
                    "cross-session {subject}, offsets {}: not available (no static trial of the subject)",
                    r.name()
                ));
                continue;
            };
            let model = if *r == search {
                searched.model.clone()
            } else {
                let m = train(&tt, &names, &fixed(params), progress)?;
                warn(
                    &mut notes,
                    &format!("cross {}, offsets {}", a.label(), r.name()),
                    &m.model.doc.warnings,
                );
                m.model
            };
            for b in others {
                let proto = format!(
                    "cross {subject} {}→{}, offsets {}",
                    a.name,
                    b.name,
                    r.name()
                );
                let test = b.with_remedy(*r).expect("checked above");
                let mut frames = predict_all(&model, &test)?;
                for f in &frames {
                    warn(&mut notes, &format!("{proto}: {}", f.trial), &f.warnings);
                }
                if shown.contains(r) {
                    cross.extend(rows_by_motion(&proto, subject, &frames));
                    if *r == search {
                        report_predictions.extend(frames.iter().cloned());
                    }
                }
                for f in &mut frames {
                    f.motion = "all".into();
                }
                pooled.extend(rows_by_motion(&proto, subject, &frames));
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
            let with = |set: &[&Session], r: OffsetRemedy| -> Option<Vec<AnglesTrial>> {
                let mut v = Vec::new();
                for s in set {
                    v.extend(s.with_remedy(r)?);
                }
                Some(v)
            };
            let train_names = train_s
                .iter()
                .map(|s| s.label())
                .collect::<Vec<_>>()
                .join(" + ");
            let mut params: Option<MlsSvrParams> = None;
            // the searched remedy first, so that the others reuse its hyper-parameters
            let order: Vec<OffsetRemedy> = std::iter::once(search)
                .chain(shown.iter().copied().filter(|r| *r != search))
                .collect();
            for r in order {
                let (Some(train_trials), Some(test)) = (with(&train_s, r), with(&test_s, r)) else {
                    notes.push(format!(
                        "leave-one-subject-out → {subject}, offsets {}: not available (a subject without a static trial)",
                        r.name()
                    ));
                    continue;
                };
                let names: Vec<String> = train_trials
                    .iter()
                    .map(|t| t.path.display().to_string())
                    .collect();
                let proto = format!(
                    "leave-one-subject-out: {train_names} → {subject}, offsets {}",
                    r.name()
                );
                let tc = match params {
                    Some(p) => fixed(p),
                    None => cfg.train.clone(),
                };
                let out = train(&train_trials, &names, &tc, progress)?;
                warn(&mut notes, &proto, &out.model.doc.warnings);
                if params.is_none() {
                    params = Some(out.params);
                    super::io::write_bytes(
                        &cfg.out_dir
                            .join(format!("loso_{}.model.json", super::io::file_safe(subject))),
                        out.model.to_json().as_bytes(),
                    )?;
                }
                let frames = predict_all(&out.model, &test)?;
                for f in &frames {
                    warn(&mut notes, &format!("{proto}: {}", f.trial), &f.warnings);
                }
                if shown.contains(&r) {
                    loso.extend(rows_by_motion(&proto, subject, &frames));
                }
            }
        }
    }
    lap("leave-one-subject-out", &mut stage_s);

    // 3c. the GH alternatives: the angles again with each method, the pooled cross-session
    // rows per remedy with each subject's hyper-parameters from above
    let mut gh_alternatives = Vec::new();
    for &alt in &cfg.gh_alternatives {
        let name = crate::angles::gh_method_name(alt);
        let dir = cfg
            .out_dir
            .join(format!("angles_{}", name.replace('-', "_")));
        let mut alt_notes = Vec::new();
        let alt_sessions = load_sessions(cfg, Some(alt), &dir, &mut alt_notes)?;
        let n_warn = alt_notes
            .iter()
            .filter(|n| n.starts_with("warning: "))
            .count();
        notes.extend(
            alt_notes
                .into_iter()
                .filter(|n| !n.starts_with("warning: ") && !n.starts_with("not used ("))
                .map(|n| format!("GH {name}: {n}")),
        );
        notes.push(format!(
            "GH {name}: {n_warn} warnings of its angles stage, in {} (angles-report.json)",
            dir.display()
        ));
        let mut rows = Vec::new();
        for (subject, params) in &cross_params {
            let own: Vec<&Session> = alt_sessions
                .iter()
                .filter(|s| &s.subject == subject)
                .collect();
            let [a, others @ ..] = own.as_slice() else {
                continue;
            };
            let names: Vec<String> = a
                .trials
                .iter()
                .map(|t| t.path.display().to_string())
                .collect();
            for r in OffsetRemedy::ALL {
                let Some(tt) = a.with_remedy(r) else { continue };
                let m = train(&tt, &names, &fixed(*params), progress)?;
                for b in others {
                    let Some(test) = b.with_remedy(r) else {
                        continue;
                    };
                    let proto = format!(
                        "cross {subject} {}→{}, offsets {}, GH {name}",
                        a.name,
                        b.name,
                        r.name()
                    );
                    let mut frames = predict_all(&m.model, &test)?;
                    for f in &mut frames {
                        f.motion = "all".into();
                    }
                    rows.extend(rows_by_motion(&proto, subject, &frames));
                }
            }
        }
        gh_alternatives.push((alt, rows));
    }
    lap("GH alternatives", &mut stage_s);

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
    let offsets_caption = match cfg.remedy {
        Some(r) => format!("offsets: {}", r.describe()),
        None => {
            "every offset remedy side by side (none holds on both subjects: docs/experiment.md)"
                .into()
        }
    };
    tables.push(score_table(
        &format!(
            "Cross-session (the paper's protocol: first session trains, the next tests), {offsets_caption}"
        ),
        &cross,
    ));
    if !loso.is_empty() {
        tables.push(score_table(
            &format!(
                "Leave-one-subject-out: every other subject's sessions train, the subject's own sessions test, {offsets_caption}"
            ),
            &loso,
        ));
    }
    let all_remedies: Vec<AdlRow> = remedies.iter().flat_map(|(_, r)| r.clone()).collect();
    if !all_remedies.is_empty() {
        tables.push(score_table(
            &format!(
                "Cross-session per offset remedy (all test trials pooled; hyper-parameters of the grid search on offsets {})",
                search.name()
            ),
            &all_remedies,
        ));
    }
    let main_gh = sessions
        .iter()
        .flat_map(|s| s.meta.first())
        .find_map(|m| m.methods.get("gh_choice").cloned())
        .map(|c| c.split(':').next().unwrap_or_default().to_string())
        .unwrap_or_else(|| "as chosen".into());
    for (alt, rows) in &gh_alternatives {
        if !rows.is_empty() {
            tables.push(score_table(
                &format!(
                    "Cross-session per offset remedy with GH from {} (all test trials pooled; the hyper-parameters above). The tables above: GH {main_gh}",
                    crate::angles::gh_method_name(*alt)
                ),
                rows,
            ));
        }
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
    notes.push(match cfg.remedy {
        Some(r) => format!("offset remedy used: {}", r.describe()),
        None => format!(
            "offset remedies: {} side by side (--offsets R shows one)",
            OffsetRemedy::ALL.map(|r| r.name()).join(", ")
        ),
    });
    Ok(AdlOutput {
        sessions,
        within,
        cross,
        loso,
        remedies,
        gh_alternatives,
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
