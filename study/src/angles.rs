//! The angles stage: marker trajectories → per-frame humerus angles (φpo, φaz), girdle
//! angles (φed, φpr), baseline exoskeleton joint angles θb1…θb7 and the wrist target pose, all
//! in the ISB thorax frame (CONVENTIONS.md), with quality flags and the methods in metadata.
//!
//! `Oc` is fitted **once per subject and session** ([`group_sessions`]): on the session's
//! calibration trial when it has one (trial name or `motion` metadata containing
//! `calibration`), otherwise on all the session's trials pooled; or given by the user.
//!
//! Missing landmarks are never invented: a frame lacking one is written with null angles and
//! `missing_landmarks = true`. Short gaps are filled only on request
//! ([`AnglesOptions::fill_gaps_max_frames`], `--fill-gaps`; method in [`gapfill`]), and the
//! filled frames are flagged `gap_filled`.

pub mod gapfill;
pub mod inputs;

use crate::warnings::{self, Warning};
use crate::{Error, Result};
use freexo_core::human::{
    self, OcEstimate, OcOptions, Side, ThoraxFrame, elbow_centre, estimate_oc, forearm_frame,
    gh_from_acromion, girdle_angles, humerus_angles, humerus_frame_isb1, humerus_frame_isb2,
    wrist_centre,
};
use freexo_core::human::{BaselineInput, BaselineSolver};
use freexo_core::model::KinematicModel;
use freexo_io::Recording;
use freexo_io::parquet_io::{self, pq_err};
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A landmark role the stage understands.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Role {
    /// Incisura jugularis (Plug-in Gait: CLAV).
    IJ,
    /// Processus xiphoideus (Plug-in Gait: STRN).
    PX,
    /// C7 spinous process.
    C7,
    /// T8 spinous process (Plug-in Gait: T10).
    T8,
    /// Sternoclavicular joint marker.
    SC,
    /// Acromion (Plug-in Gait: the shoulder marker of this side).
    AC,
    /// Acromion of the other side (for the bi-acromial distance of the GH regression).
    ACContra,
    /// Virtual GH rotation centre marker.
    GH,
    /// Lateral epicondyle (Plug-in Gait: ELB, the single elbow marker).
    EL,
    /// Medial epicondyle.
    EM,
    /// Radial styloid (Plug-in Gait: WRA).
    RS,
    /// Ulnar styloid (Plug-in Gait: WRB).
    US,
    /// Scapula: angulus acromialis.
    AA,
    /// Scapula: trigonum spinae.
    TS,
    /// Scapula: angulus inferior.
    AI,
}

impl Role {
    /// Every role, in a fixed order.
    pub const ALL: [Role; 15] = [
        Role::IJ,
        Role::PX,
        Role::C7,
        Role::T8,
        Role::SC,
        Role::AC,
        Role::ACContra,
        Role::GH,
        Role::EL,
        Role::EM,
        Role::RS,
        Role::US,
        Role::AA,
        Role::TS,
        Role::AI,
    ];

    /// Parses a role name (`IJ`, `PX`, …, `AC_CONTRA`), case-insensitive.
    pub fn from_name(s: &str) -> Option<Role> {
        let u = s.to_ascii_uppercase();
        Role::ALL.into_iter().find(|r| r.name() == u)
    }

    /// The role's name as used in preset files.
    pub fn name(self) -> &'static str {
        match self {
            Role::IJ => "IJ",
            Role::PX => "PX",
            Role::C7 => "C7",
            Role::T8 => "T8",
            Role::SC => "SC",
            Role::AC => "AC",
            Role::ACContra => "AC_CONTRA",
            Role::GH => "GH",
            Role::EL => "EL",
            Role::EM => "EM",
            Role::RS => "RS",
            Role::US => "US",
            Role::AA => "AA",
            Role::TS => "TS",
            Role::AI => "AI",
        }
    }
}

/// Role → candidate labels (the first label present in a file wins). Labels are matched
/// exactly after the reader has stripped `Subject:` prefixes.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MarkerRoles {
    /// Preset name, recorded in the output metadata.
    pub name: String,
    /// Candidate labels per role.
    pub labels: BTreeMap<Role, Vec<String>>,
}

impl MarkerRoles {
    fn from_pairs(name: &str, pairs: &[(Role, &[&str])]) -> Self {
        Self {
            name: name.into(),
            labels: pairs
                .iter()
                .map(|(r, l)| (*r, l.iter().map(|s| s.to_string()).collect()))
                .collect(),
        }
    }

    /// The ISB (Wu et al. 2005) landmark set, right or left arm: plain labels (`IJ`, `EL`, …;
    /// also `LE`/`ME` for the epicondyles as in the abdn files) and side-prefixed ones (`RAC`,
    /// `R_AC`, …).
    pub fn isb(side: Side) -> Self {
        let s = if side == Side::Right { "R" } else { "L" };
        let o = if side == Side::Right { "L" } else { "R" };
        let own = |base: &[&str]| -> Vec<String> {
            let mut v: Vec<String> = base.iter().map(|b| b.to_string()).collect();
            for b in base {
                v.push(format!("{s}{b}"));
                v.push(format!("{s}_{b}"));
            }
            v
        };
        let mut labels = BTreeMap::new();
        for (r, l) in [
            (Role::IJ, own(&["IJ"])),
            (Role::PX, own(&["PX"])),
            (Role::C7, own(&["C7"])),
            (Role::T8, own(&["T8"])),
        ] {
            labels.insert(r, l);
        }
        labels.insert(Role::SC, own(&["SC"]));
        labels.insert(Role::AC, own(&["AC"]));
        labels.insert(Role::ACContra, vec![format!("{o}AC"), format!("{o}_AC")]);
        labels.insert(Role::GH, own(&["GH"]));
        labels.insert(Role::EL, own(&["EL", "LE"]));
        labels.insert(Role::EM, own(&["EM", "ME"]));
        labels.insert(Role::RS, own(&["RS"]));
        labels.insert(Role::US, own(&["US"]));
        labels.insert(Role::AA, own(&["AA"]));
        labels.insert(Role::TS, own(&["TS"]));
        labels.insert(Role::AI, own(&["AI"]));
        Self {
            name: "isb".into(),
            labels,
        }
    }

    /// Vicon Plug-in Gait upper body: IJ ≈ CLAV, PX ≈ STRN, C7, T8 ≈ T10, AC = RSHO/LSHO,
    /// EL = RELB (single elbow marker), RS = RWRA, US = RWRB.
    pub fn plug_in_gait(side: Side) -> Self {
        let (s, o) = if side == Side::Right {
            ("R", "L")
        } else {
            ("L", "R")
        };
        let sho = format!("{s}SHO");
        let osho = format!("{o}SHO");
        let elb = format!("{s}ELB");
        let wra = format!("{s}WRA");
        let wrb = format!("{s}WRB");
        Self::from_pairs(
            "plug_in_gait",
            &[
                (Role::IJ, &["CLAV"]),
                (Role::PX, &["STRN"]),
                (Role::C7, &["C7"]),
                (Role::T8, &["T10"]),
                (Role::AC, &[sho.as_str()]),
                (Role::ACContra, &[osho.as_str()]),
                (Role::EL, &[elb.as_str()]),
                (Role::RS, &[wra.as_str()]),
                (Role::US, &[wrb.as_str()]),
            ],
        )
    }

    /// A built-in preset by name: `isb` or `plug_in_gait` (also `pig`).
    pub fn preset(name: &str, side: Side) -> Option<Self> {
        match name.to_ascii_lowercase().replace('-', "_").as_str() {
            "isb" => Some(Self::isb(side)),
            "plug_in_gait" | "pig" | "plugingait" => Some(Self::plug_in_gait(side)),
            _ => None,
        }
    }

    /// Parses a TOML preset file body: `name = "…"` and a `[roles]` table mapping role names
    /// to a label or a list of labels. `path` is for errors only.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self> {
        let bad = |field: &str, value: String, reason: &str| Error::Malformed {
            path: path.to_path_buf(),
            field: field.into(),
            value,
            reason: reason.into(),
        };
        let v: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| bad("toml", String::new(), &e.to_string()))?;
        let name = v
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("custom")
            .to_string();
        let roles = v
            .get("roles")
            .and_then(|r| r.as_table())
            .ok_or_else(|| bad("roles", String::new(), "expected a [roles] table"))?;
        let mut labels = BTreeMap::new();
        for (k, val) in roles {
            let role = Role::from_name(k)
                .ok_or_else(|| bad(&format!("roles.{k}"), k.clone(), "unknown role"))?;
            let l: Vec<String> = match val {
                toml::Value::String(s) => vec![s.clone()],
                toml::Value::Array(a) => a
                    .iter()
                    .map(|x| {
                        x.as_str().map(str::to_string).ok_or_else(|| {
                            bad(
                                &format!("roles.{k}"),
                                x.to_string(),
                                "labels must be strings",
                            )
                        })
                    })
                    .collect::<Result<_>>()?,
                other => {
                    return Err(bad(
                        &format!("roles.{k}"),
                        other.to_string(),
                        "expected a label or a list of labels",
                    ));
                }
            };
            labels.insert(role, l);
        }
        Ok(Self { name, labels })
    }

    /// Index of the marker playing `role` in `rec`, if any.
    pub fn find(&self, rec: &Recording, role: Role) -> Option<usize> {
        self.labels
            .get(&role)?
            .iter()
            .find_map(|l| rec.marker_index(l))
    }

    /// [`Error::AmbiguousMarker`] when a role present in `rec` resolves to a label that
    /// several points of the source carried ([`Recording::duplicated_points`]).
    pub fn check_unambiguous(&self, rec: &Recording, path: &Path) -> Result<()> {
        for &role in self.labels.keys() {
            if let Some(m) = self.find(rec, role) {
                rec.check_unambiguous(role.name(), &rec.labels[m], path)?;
            }
        }
        Ok(())
    }

    fn require(&self, rec: &Recording, role: Role, path: &Path) -> Result<usize> {
        self.find(rec, role).ok_or_else(|| Error::MissingMarker {
            path: path.to_path_buf(),
            role: role.name().into(),
            candidates: self.labels.get(&role).cloned().unwrap_or_default(),
            available: label_list(rec),
        })
    }
}

/// The recording's labels for an error message: at most 20, then how many more.
fn label_list(rec: &Recording) -> String {
    const SHOWN: usize = 20;
    let mut s = format!("{:?}", &rec.labels[..rec.labels.len().min(SHOWN)]);
    if rec.labels.len() > SHOWN {
        s.push_str(&format!(" and {} more", rec.labels.len() - SHOWN));
    }
    s
}

/// Default bi-acromial distance when the other side's acromion is missing, metres
/// (adult male; used only with the acromion-offset GH regression, and recorded).
pub const DEFAULT_BIACROMIAL_M: f64 = 0.38;

/// Plug-in Gait single-elbow-marker substitute: the elbow centre lies this far medial of the
/// lateral elbow marker (half a typical 70 mm elbow width plus a 7 mm marker radius), metres.
pub const PIG_ELBOW_OFFSET_M: f64 = 0.042;

/// How the GH centre is obtained (`freexo angles --gh`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum GhMethod {
    /// Per recording: the virtual GH marker when the file has one, else the scapula pivot fit
    /// when it has AA, TS and AI, else the acromion-offset regression when it has AC, else
    /// the thorax pivot fit.
    #[default]
    Auto,
    /// The file's virtual GH marker.
    Marker,
    /// Functional pivot: the elbow point expressed in the ISB scapula frame (AA, TS, AI)
    /// moves on a sphere about GH; geometric least-squares sphere fit, once per session.
    PivotScapula,
    /// Functional pivot in the thorax frame (no scapula markers): the fitted centre is a
    /// mean GH position (the girdle's own motion is ignored — rough).
    PivotThorax,
    /// Acromion-offset regression (Plug-in Gait, after Rab et al. 2002).
    Acromion,
}

/// The `--gh` spelling of a method (`pivot-scapula`, …): the serde name with `-` for `_`.
pub fn gh_method_name(m: GhMethod) -> String {
    serde_json::to_value(m)
        .ok()
        .and_then(|v| v.as_str().map(|s| s.replace('_', "-")))
        .unwrap_or_else(|| format!("{m:?}"))
}

impl std::str::FromStr for GhMethod {
    type Err = String;

    /// The names `freexo angles --gh` takes: `auto`, `marker`, `pivot-scapula`,
    /// `pivot-thorax`, `acromion` (`_` for `-` accepted).
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let v = serde_json::Value::String(s.replace('-', "_"));
        serde_json::from_value(v).map_err(|_| {
            format!(
                "gh = {s:?}: expected one of \"auto\", \"marker\", \"pivot-scapula\", \
                 \"pivot-thorax\", \"acromion\""
            )
        })
    }
}

impl GhMethod {
    /// True for the two functional pivot fits.
    pub fn is_pivot(self) -> bool {
        matches!(self, GhMethod::PivotScapula | GhMethod::PivotThorax)
    }
}

/// A session's functional GH estimate: the centre of the sphere on which the elbow point
/// (E = mid(EL, EM), or EL with a single elbow marker) moves, in the pivot segment's frame
/// (the ISB scapula frame of AA, TS, AI, or the thorax frame). Fitted once per subject and
/// session by [`freexo_core::human::fit_sphere`] (the same geometric fit as `Oc`), pooled
/// over the session's trials. Written to the angles metadata.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GhPivot {
    /// [`GhMethod::PivotScapula`] or [`GhMethod::PivotThorax`].
    pub method: GhMethod,
    /// The pivoting point (`E = mid(EL, EM)` or `EL`).
    pub point: String,
    /// GH in the segment frame, metres (scapula frame: origin AA).
    pub centre_local_m: [f64; 3],
    /// The sphere fit (radius ≈ |GH − point|, RMS residual, coverage), segment frame.
    pub fit: freexo_core::human::SphereFit,
    /// Trials pooled.
    pub trials: Vec<String>,
    /// How each pooled take agrees with the pooled fit ([`take_agreement`]); empty for one take.
    #[serde(default)]
    pub takes: Vec<TakeAgreement>,
}

/// How one take (trial) pooled into a session's sphere fit (the GH pivot, or `Oc`) agrees with
/// the fit of the whole session: the residual of its own samples about the pooled sphere, and
/// about the sphere of the other takes, and the take fitted alone. Written to the angles
/// metadata; [`TAKE_MAX_RMS_M`] gates the residual about the other takes' sphere.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TakeAgreement {
    /// The take.
    pub trial: String,
    /// Its samples in the fit.
    pub n_points: usize,
    /// RMS geometric residual of its samples about the pooled sphere, m (`None` without
    /// samples).
    pub rms_about_pooled_m: Option<f64>,
    /// RMS geometric residual of its samples about the sphere fitted to the *other* takes
    /// (leave-one-take-out, without the takes already marked), m; `None` when that fit failed
    /// or the take has no samples. A pooled fit can absorb a take that disagrees; the others'
    /// fit cannot.
    pub rms_about_others_m: Option<f64>,
    /// Marked as disagreeing with the other takes ([`TAKE_MAX_RMS_M`], [`take_agreement`]).
    #[serde(default)]
    pub disagrees: bool,
    /// The take fitted alone: |its centre − the pooled centre|, m (`None` when its own fit
    /// failed). One take often covers a thin patch of the sphere, so this distance can be large
    /// for a take that agrees: it is reported, not gated.
    pub own_centre_offset_m: Option<f64>,
    /// The coverage of the take's own fit.
    pub own_coverage: Option<f64>,
}

/// Above this RMS residual about the sphere fitted to the other takes of a session
/// ([`TakeAgreement::rms_about_others_m`]) a pooled take disagrees with them, metres. Measured on
/// the real ADLs of both bioptim_exo subjects (four sessions and a calibration set, 3–6 takes
/// each): 1.5–12.3 mm for the GH pivot; 15 mm is above every one of them. (Their `Oc` fits are
/// all rejected for coverage, so `Oc` takes are not judged there.)
/// A take whose elbow points sit 30 mm off in the scapula frame (a marker moved) gives far more
/// (the test `a_take_with_a_moved_marker_is_named`).
pub const TAKE_MAX_RMS_M: f64 = 0.015;

/// Per take, its agreement with the pooled `fit` ([`TakeAgreement`]); `takes` are (trial,
/// its samples in the fit's frame, metres). Empty for fewer than two takes.
///
/// The residual about the other takes' sphere is judged one take at a time: the worst take
/// above [`TAKE_MAX_RMS_M`] is marked and left out of the others' fits, and the rest are judged
/// again, so that one moved take does not make its neighbours look wrong. Of two takes that
/// disagree, neither can be told right: both are marked.
pub fn take_agreement(
    fit: &freexo_core::human::SphereFit,
    takes: &[(String, Vec<Vector3<f64>>)],
) -> Vec<TakeAgreement> {
    if takes.len() < 2 {
        return vec![];
    }
    let finite = |v: f64| v.is_finite().then_some(v);
    let about_others = |k: usize, active: &[usize]| -> f64 {
        let others: Vec<Vector3<f64>> = active
            .iter()
            .filter(|&&j| j != k)
            .flat_map(|&j| takes[j].1.iter().copied())
            .collect();
        freexo_core::human::fit_sphere(&others).map_or(f64::NAN, |o| o.rms_residual_of(&takes[k].1))
    };
    let mut loo = vec![f64::NAN; takes.len()];
    let mut disagrees = vec![false; takes.len()];
    let mut active: Vec<usize> = (0..takes.len()).collect();
    loop {
        for &k in &active {
            loo[k] = about_others(k, &active);
        }
        let worst = active
            .iter()
            .copied()
            .filter(|&k| loo[k] > TAKE_MAX_RMS_M)
            .max_by(|&a, &b| loo[a].total_cmp(&loo[b]));
        let Some(w) = worst else { break };
        if active.len() == 2 {
            active.iter().for_each(|&k| disagrees[k] = true);
            break;
        }
        disagrees[w] = true;
        active.retain(|&k| k != w);
    }
    takes
        .iter()
        .enumerate()
        .map(|(k, (trial, pts))| {
            let own = freexo_core::human::fit_sphere(pts).ok();
            TakeAgreement {
                trial: trial.clone(),
                n_points: pts.len(),
                rms_about_pooled_m: finite(fit.rms_residual_of(pts)),
                rms_about_others_m: finite(loo[k]),
                disagrees: disagrees[k],
                own_centre_offset_m: own.as_ref().map(|o| (o.centre() - fit.centre()).norm()),
                own_coverage: own.map(|o| o.coverage),
            }
        })
        .collect()
}

/// The takes of `agreement` marked as disagreeing ([`take_agreement`]) as a warning naming
/// them; `what` names the fit (`GH pivot`, `Oc`).
pub fn disagreeing_takes(what: &str, agreement: &[TakeAgreement]) -> Option<Warning> {
    let bad: Vec<String> = agreement
        .iter()
        .filter(|t| t.disagrees)
        .map(|t| {
            let mm = t.rms_about_others_m.map_or(f64::NAN, |v| v * 1e3);
            format!("{} ({mm:.1} mm)", t.trial)
        })
        .collect();
    (!bad.is_empty()).then(|| Warning::TakesDisagree {
        fit: what.to_string(),
        takes: bad,
        of: agreement.len(),
        max_rms_m: TAKE_MAX_RMS_M,
    })
}

impl GhPivot {
    /// One-line method description for the metadata's `methods.gh`.
    pub fn describe(&self) -> String {
        let seg = match self.method {
            GhMethod::PivotScapula => {
                "the ISB scapula frame (Wu et al. 2005: origin AA, Z = AA − TS, X ⟂ plane AI, AA, TS)"
            }
            _ => {
                "the thorax frame (no scapula markers: the centre is a mean GH, girdle motion ignored)"
            }
        };
        format!(
            "functional pivot (the sphere-fit method of the functional joint-centre literature, surveyed by Ehrig et al. 2006, J Biomech 39:2798–2809): {} expressed in {seg} moves on a sphere about GH; geometric least-squares sphere fit (the Oc fit), pooled over {} trial(s) of the session, {} samples: GH_local = [{:.4}, {:.4}, {:.4}] m, radius {:.4} m, RMS residual {:.2} mm, coverage {:.3}",
            self.point,
            self.trials.len(),
            self.fit.n_points,
            self.centre_local_m[0],
            self.centre_local_m[1],
            self.centre_local_m[2],
            self.fit.radius_m,
            self.fit.rms_residual_m * 1e3,
            self.fit.coverage
        )
    }
}

/// Fits the session's [`GhPivot`] on the pooled pivot samples of `trials` (all computed with
/// the same pivot method).
pub fn session_gh_pivot(trials: &[&TrialPoints]) -> Result<GhPivot> {
    let pts: Vec<Vector3<f64>> = trials
        .iter()
        .flat_map(|t| t.pivot_local.iter().flatten().copied())
        .collect();
    let first = trials.first();
    let path = first.map(|t| t.path.clone()).unwrap_or_default();
    let fit = freexo_core::human::fit_sphere(&pts).map_err(core_err(&path))?;
    let takes: Vec<(String, Vec<Vector3<f64>>)> = trials
        .iter()
        .map(|t| {
            let own = t.pivot_local.iter().flatten().copied().collect();
            (t.trial.clone(), own)
        })
        .collect();
    Ok(GhPivot {
        method: first.map_or(GhMethod::PivotThorax, |t| t.gh_method),
        point: first.map_or(String::new(), |t| t.pivot_point.clone()),
        centre_local_m: fit.centre_m,
        takes: take_agreement(&fit, &takes),
        fit,
        trials: trials.iter().map(|t| t.trial.clone()).collect(),
    })
}

/// Below this coverage of the [`GhPivot`] fit the angles metadata carries a warning
/// (dimensionless, see [`freexo_core::human::direction_coverage`]).
pub const GH_PIVOT_MIN_COVERAGE: f64 = 0.05;

/// The plausible radius of a [`GhPivot`] fit about the elbow centre, metres. The radius is the
/// humerus length, GH to the elbow centre. de Leva (1996, J Biomech 29:1223–1230) gives an
/// upper-arm mean of 0.282 m (men) and 0.275 m (women). Measured here: 0.238–0.282 m in the
/// four clean sessions of both bioptim_exo subjects. A pooled fit that mixed disagreeing takes
/// gave 0.174 m. Outside this range the session carries a warning.
pub const GH_PIVOT_RADIUS_RANGE_M: (f64, f64) = (0.20, 0.40);

/// The largest plausible RMS residual of a [`GhPivot`] fit, metres. Clean sessions of both
/// subjects: 2.6–5.4 mm; the mixed pooled fit: 16.8 mm. 10 mm is about twice the worst clean
/// value. Above it the session carries a warning.
pub const GH_PIVOT_MAX_RMS_M: f64 = 0.010;

/// Settings of the angles stage.
#[derive(Debug, Clone)]
pub struct AnglesOptions {
    /// Landmark labels.
    pub roles: MarkerRoles,
    /// Which arm.
    pub side: Side,
    /// User-given `Oc` (thorax frame of the chosen side, i.e. mirrored for a left arm), metres.
    pub oc_m: Option<[f64; 3]>,
    /// Acceptance rules of the `Oc` fit.
    pub oc_options: OcOptions,
    /// The exoskeleton model (before subject scaling) for θb3…θb7 and the wrist target pose.
    pub model: KinematicModel,
    /// How GH is obtained.
    pub gh_method: GhMethod,
    /// Fill interior marker gaps of at most this many frames ([`gapfill`]); `None` = no
    /// filling (the default).
    pub fill_gaps_max_frames: Option<usize>,
    /// Trial-name patterns → motion names, recorded per trial in [`AnglesMeta::motion`].
    pub motion_map: Option<crate::motion_map::MotionMap>,
    /// With [`GhMethod::Auto`]: the method a preset prefers and why ([`freexo_io::presets::Preset::gh`]),
    /// used for each recording that has the markers it needs (else the auto chain), the reason
    /// written to `methods.gh_choice`.
    pub gh_preferred: Option<(GhMethod, String)>,
}

impl Default for AnglesOptions {
    fn default() -> Self {
        Self {
            roles: MarkerRoles::isb(Side::Right),
            side: Side::Right,
            oc_m: None,
            oc_options: OcOptions::default(),
            model: KinematicModel::free_default(),
            gh_method: GhMethod::Auto,
            fill_gaps_max_frames: None,
            motion_map: None,
            gh_preferred: None,
        }
    }
}

/// Subject scaling of the kinematic model (recorded in the metadata): `Oc`, `r_cs` from the
/// session's `Oc` estimate, and the segment lengths as medians over the session's frames.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SubjectScaling {
    /// `Oc`, thorax frame, m.
    pub oc_m: [f64; 3],
    /// Girdle radius, m.
    pub r_cs_m: f64,
    /// Median |E − GH| over the session, m.
    pub upper_arm_m: f64,
    /// Median |W − E| over the session, m.
    pub forearm_m: f64,
}

/// Scales `model` to a session: `KinematicModel::with_subject(Oc, r_cs, median |E − GH|,
/// median |W − E|)` over every frame of the session's trials.
pub fn session_scaling(
    trials: &[&TrialPoints],
    oc: &OcEstimate,
    model: &KinematicModel,
) -> Result<(KinematicModel, SubjectScaling)> {
    let ua: Vec<f64> = trials
        .iter()
        .flat_map(|t| {
            t.gh.iter()
                .zip(&t.e)
                .filter_map(|(g, e)| Some((e.as_ref()? - g.as_ref()?).norm()))
        })
        .collect();
    let fa: Vec<f64> = trials
        .iter()
        .flat_map(|t| {
            t.e.iter()
                .zip(&t.w)
                .filter_map(|(e, w)| Some((w.as_ref()? - e.as_ref()?).norm()))
        })
        .collect();
    let path = trials.first().map(|t| t.path.clone()).unwrap_or_default();
    let sc = SubjectScaling {
        oc_m: oc.oc_m,
        r_cs_m: oc.r_cs_m,
        upper_arm_m: human::oc::median(&ua),
        forearm_m: human::oc::median(&fa),
    };
    let m = model
        .with_subject(oc.oc(), sc.r_cs_m, sc.upper_arm_m, sc.forearm_m)
        .map_err(core_err(&path))?;
    Ok((m, sc))
}

/// Thorax-frame (mirrored for a left arm) segment points of one trial, per frame; `None`
/// where a landmark is missing.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPoints {
    /// The source file (for messages and metadata).
    pub path: PathBuf,
    /// Subject (recording's subject or `"unknown"`).
    pub subject: String,
    /// Session (recording's `session` metadata, else the parent directory name).
    pub session: String,
    /// Trial name.
    pub trial: String,
    /// True for a girdle calibration trial.
    pub is_calibration: bool,
    /// Marker rate, Hz.
    pub rate_hz: f64,
    /// Source frame numbers.
    pub frame: Vec<u32>,
    /// Times from the first frame, s.
    pub time_s: Vec<f64>,
    /// GH centre.
    pub gh: Vec<Option<Vector3<f64>>>,
    /// Elbow centre.
    pub e: Vec<Option<Vector3<f64>>>,
    /// Wrist centre.
    pub w: Vec<Option<Vector3<f64>>>,
    /// SC marker (None throughout when the set has none).
    pub sc: Vec<Option<Vector3<f64>>>,
    /// Humerus frame (ISB option 1, or option 2 for single elbow markers).
    pub humerus: Vec<Option<Rotation3<f64>>>,
    /// Humerus frame used for the baseline θb3…θb5: ISB option 2 (Z ⟂ humerus and forearm)
    /// when the elbow is flexed by more than [`BASELINE_OPTION2_MIN_FLEXION_RAD`], so that
    /// the model's forearm plane contains the measured forearm and FK(θb) reaches W; option 1
    /// otherwise (option 2 is ill-defined near extension).
    pub humerus_baseline: Vec<Option<Rotation3<f64>>>,
    /// Forearm frame at W.
    pub forearm: Vec<Option<Rotation3<f64>>>,
    /// Frames where a substitute was geometrically weak.
    pub low_quality: Vec<bool>,
    /// How each point was obtained (key → description), for metadata.
    pub methods: BTreeMap<String, String>,
    /// Fallbacks and degraded methods of this trial so far ([`crate::warnings::Warning`]
    /// messages; the session's `Oc` and GH pivot ones are added by [`compute`]).
    pub warnings: Vec<String>,
    /// The GH method used (resolved from [`AnglesOptions::gh_method`]).
    pub gh_method: GhMethod,
    /// Pivot methods: the elbow point in the pivot segment's frame per frame (the samples of
    /// the session's [`GhPivot`] fit); empty otherwise.
    pub pivot_local: Vec<Option<Vector3<f64>>>,
    /// Pivot methods: which point pivots (`E = mid(EL, EM)` or `EL`).
    pub pivot_point: String,
    /// Frames where a marker the stage uses was gap-filled.
    pub gap_filled: Vec<bool>,
}

fn core_err(path: &Path) -> impl Fn(freexo_core::Error) -> Error + '_ {
    move |source| Error::Core {
        path: path.to_path_buf(),
        source,
    }
}

/// Extracts the thorax-frame segment points of one recording. With a pivot GH method the
/// GH centre needs the session's [`GhPivot`]: without one (`pivot` = `None`) GH stays
/// missing and only the pivot samples are collected (see [`compute`]).
///
/// Errors when a required role (IJ, PX, C7, T8; EL; RS; and what the GH method needs: GH,
/// AA/TS/AI or AC) is absent from the file, or when any role maps to a label the source
/// gave to several points.
pub fn trial_points(
    rec: &Recording,
    path: &Path,
    opts: &AnglesOptions,
    pivot: Option<&GhPivot>,
) -> Result<TrialPoints> {
    let r = &opts.roles;
    r.check_unambiguous(rec, path)?;
    let ij = r.require(rec, Role::IJ, path)?;
    let px = r.require(rec, Role::PX, path)?;
    let c7 = r.require(rec, Role::C7, path)?;
    let t8 = r.require(rec, Role::T8, path)?;
    let gh_found = r.find(rec, Role::GH);
    let ac_i = r.find(rec, Role::AC);
    let acc_i = r.find(rec, Role::ACContra);
    let scap = match (
        r.find(rec, Role::AA),
        r.find(rec, Role::TS),
        r.find(rec, Role::AI),
    ) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let allowed = |m: GhMethod| match m {
        GhMethod::Marker => gh_found.is_some(),
        GhMethod::PivotScapula => scap.is_some(),
        GhMethod::Acromion => ac_i.is_some(),
        GhMethod::PivotThorax => true,
        GhMethod::Auto => false,
    };
    let preferred = opts
        .gh_preferred
        .as_ref()
        .filter(|(m, _)| opts.gh_method == GhMethod::Auto && allowed(*m));
    let gh_method = match opts.gh_method {
        GhMethod::Auto if preferred.is_some() => preferred.map_or(GhMethod::Auto, |p| p.0),
        GhMethod::Auto if gh_found.is_some() => GhMethod::Marker,
        GhMethod::Auto if scap.is_some() => GhMethod::PivotScapula,
        GhMethod::Auto if ac_i.is_some() => GhMethod::Acromion,
        GhMethod::Auto => GhMethod::PivotThorax,
        m => m,
    };
    let missing = |roles: &[Role], what: &str| Error::MissingMarker {
        path: path.to_path_buf(),
        role: what.into(),
        candidates: roles
            .iter()
            .flat_map(|ro| r.labels.get(ro).cloned().unwrap_or_default())
            .collect(),
        available: label_list(rec),
    };
    match gh_method {
        GhMethod::Marker if gh_found.is_none() => {
            return Err(missing(&[Role::GH], "GH (--gh marker)"));
        }
        GhMethod::PivotScapula if scap.is_none() => {
            return Err(missing(
                &[Role::AA, Role::TS, Role::AI],
                "AA, TS, AI (--gh pivot-scapula)",
            ));
        }
        GhMethod::Acromion if ac_i.is_none() => {
            return Err(missing(&[Role::AC], "AC (--gh acromion)"));
        }
        _ => {}
    }
    // opt-in gap filling of the markers this method uses (labels unchanged, so the indices
    // found above stay valid)
    let filled;
    let (rec, gap_filled, fill_stats) = match opts.fill_gaps_max_frames {
        Some(max) => {
            let unused: &[Role] = match gh_method {
                GhMethod::Marker => &[Role::AA, Role::TS, Role::AI, Role::AC, Role::ACContra],
                GhMethod::PivotScapula => &[Role::GH, Role::AC, Role::ACContra],
                GhMethod::Acromion => &[Role::GH, Role::AA, Role::TS, Role::AI],
                _ => &[
                    Role::GH,
                    Role::AA,
                    Role::TS,
                    Role::AI,
                    Role::AC,
                    Role::ACContra,
                ],
            };
            let mut used: Vec<usize> = Role::ALL
                .iter()
                .filter(|ro| !unused.contains(ro))
                .filter_map(|&ro| r.find(rec, ro))
                .collect();
            used.sort_unstable();
            used.dedup();
            let (rf, flag, stats) = gapfill::fill_recording(rec, &used, max);
            filled = rf;
            (&filled, flag, Some((max, stats)))
        }
        None => (rec, vec![false; rec.n_frames], None),
    };
    let gh_i = gh_found.filter(|_| gh_method == GhMethod::Marker);
    let el_i = r.require(rec, Role::EL, path)?;
    let em_i = r.find(rec, Role::EM);
    let rs_i = r.require(rec, Role::RS, path)?;
    let us_i = r.find(rec, Role::US);
    let sc_i = r.find(rec, Role::SC);

    let mut methods = BTreeMap::new();
    // The reader's notes on the input come first: the derived file keeps them.
    let mut warnings = Vec::new();
    for message in &rec.warnings {
        warnings::push(
            &mut warnings,
            Warning::Source {
                message: message.clone(),
            },
        );
    }
    methods.insert(
        "thorax".into(),
        "ISB thorax frame (Wu et al. 2005) from IJ, PX, C7, T8".into(),
    );
    methods.insert(
        "side".into(),
        format!(
            "{} (left arm mirrored: z → −z in the thorax frame)",
            opts.side.as_str()
        ),
    );
    methods.insert("markers".into(), r.name.clone());
    methods.insert(
        "gh_choice".into(),
        match (opts.gh_method, preferred) {
            (_, Some((_, why))) => format!("{}: {why}", gh_method_name(gh_method)),
            (GhMethod::Auto, None) => format!(
                "{} (auto: a GH marker, else the scapula pivot fit with AA, TS, AI, else the acromion regression with AC, else the thorax pivot fit)",
                gh_method_name(gh_method)
            ),
            (_, None) => format!("{} (--gh)", gh_method_name(gh_method)),
        },
    );
    methods.insert(
        "gap_fill".into(),
        match fill_stats {
            Some((max, st)) => format!(
                "interior gaps of ≤ {max} frames of the stage's markers filled by cubic Lagrange interpolation in the lab frame through the two valid frames each side (lower order when a neighbour is missing): {} gaps, {} marker samples, {} frames flagged gap_filled; {} gaps left open (longer, or at an end)",
                st.gaps,
                st.samples,
                gap_filled.iter().filter(|g| **g).count(),
                st.gaps_left
            ),
            None => "none (missing landmarks stay missing)".into(),
        },
    );
    if let Some((max_frames, st)) = fill_stats.filter(|(_, st)| st.gaps > 0) {
        warnings::push(
            &mut warnings,
            Warning::GapsFilled {
                max_frames,
                gaps: st.gaps,
                samples: st.samples,
                frames: gap_filled.iter().filter(|g| **g).count(),
            },
        );
    }

    // bi-acromial distance (median over frames) for the GH regression
    let biacromial_m = if gh_method == GhMethod::Acromion {
        let d: Vec<f64> = match (ac_i, acc_i) {
            (Some(a), Some(b)) => (0..rec.n_frames)
                .filter_map(|f| {
                    Some(
                        (Vector3::from(rec.position(f, a)?) - Vector3::from(rec.position(f, b)?))
                            .norm(),
                    )
                })
                .collect(),
            _ => vec![],
        };
        warnings::push(&mut warnings, Warning::GhAcromion);
        let v = if d.is_empty() {
            warnings::push(
                &mut warnings,
                Warning::BiacromialDefault {
                    assumed_m: DEFAULT_BIACROMIAL_M,
                },
            );
            DEFAULT_BIACROMIAL_M
        } else {
            human::oc::median(&d)
        };
        methods.insert(
            "gh".into(),
            format!(
                "acromion-offset regression after Rab et al. 2002 (Gait Posture 15:113–119): GH = AC − {:.2}·{:.4} m·Y_t",
                human::RAB_2002_GH_FRACTION, v
            ),
        );
        v
    } else {
        methods.insert(
            "gh".into(),
            match (gh_method, pivot) {
                (GhMethod::Marker, _) => "virtual GH marker from the file".into(),
                (_, Some(p)) => p.describe(),
                _ => "functional pivot fit pending (no session fit yet)".into(),
            },
        );
        if gh_method == GhMethod::PivotThorax {
            warnings::push(&mut warnings, Warning::GhThoraxPivot);
        }
        0.0
    };
    methods.insert(
        "elbow".into(),
        if em_i.is_some() {
            "E = mid(EL, EM); humerus frame ISB option 1".into()
        } else {
            format!(
                "single elbow marker: E = EL − {PIG_ELBOW_OFFSET_M} m along the lateral normal of plane (GH, EL, W) (Plug-in Gait-style substitute; thorax Z when the elbow is near extension, flagged low_quality); humerus frame ISB option 2"
            )
        },
    );
    if em_i.is_none() {
        warnings::push(
            &mut warnings,
            Warning::SingleElbowMarker {
                offset_m: PIG_ELBOW_OFFSET_M,
            },
        );
    }
    if us_i.is_none() {
        warnings::push(&mut warnings, Warning::SingleWristMarker);
    }
    methods.insert(
        "wrist".into(),
        if us_i.is_some() {
            "W = mid(RS, US); forearm frame at W (Y = unit(E − W), X ⟂ plane RS, US, E)".into()
        } else {
            "single wrist marker: W = RS, no forearm frame".into()
        },
    );

    let n = rec.n_frames;
    let (subject, session) = session_key(rec, path);
    let mut tp = TrialPoints {
        path: path.to_path_buf(),
        subject,
        session,
        trial: rec.trial.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        is_calibration: false,
        rate_hz: rec.rate_hz,
        frame: (0..n).map(|f| rec.frame_number(f)).collect(),
        time_s: (0..n).map(|f| rec.time_s(f)).collect(),
        gh: vec![None; n],
        e: vec![None; n],
        w: vec![None; n],
        sc: vec![None; n],
        humerus: vec![None; n],
        humerus_baseline: vec![None; n],
        forearm: vec![None; n],
        low_quality: vec![false; n],
        methods,
        warnings,
        gh_method,
        pivot_local: if gh_method.is_pivot() {
            vec![None; n]
        } else {
            vec![]
        },
        pivot_point: if em_i.is_some() {
            "E = mid(EL, EM)".into()
        } else {
            "EL".into()
        },
        gap_filled,
    };
    tp.is_calibration = tp.trial.to_ascii_lowercase().contains("calib")
        || rec
            .extra
            .get("motion")
            .is_some_and(|m| m.contains("calibration"));
    let get = |f: usize, i: usize| rec.position(f, i).map(Vector3::from);
    for f in 0..n {
        let (Some(pij), Some(ppx), Some(pc7), Some(pt8)) =
            (get(f, ij), get(f, px), get(f, c7), get(f, t8))
        else {
            continue;
        };
        let Ok(th) = ThoraxFrame::from_landmarks(pij, ppx, pc7, pt8) else {
            continue;
        };
        let loc = |i: usize| get(f, i).map(|p| opts.side.mirror(th.to_thorax(p)));
        tp.sc[f] = sc_i.and_then(loc);
        let gh = match gh_method {
            GhMethod::Acromion => ac_i
                .and_then(loc)
                .map(|ac| gh_from_acromion(ac, biacromial_m, human::RAB_2002_GH_FRACTION)),
            GhMethod::PivotScapula | GhMethod::PivotThorax => {
                let seg = match scap {
                    Some([a, b, c]) if gh_method == GhMethod::PivotScapula => {
                        match (loc(a), loc(b), loc(c)) {
                            (Some(aa), Some(ts), Some(ai)) => {
                                human::scapula_frame_isb(aa, ts, ai).ok()
                            }
                            _ => None,
                        }
                    }
                    _ if gh_method == GhMethod::PivotThorax => Some(Isometry3::identity()),
                    _ => None,
                };
                let point = match em_i {
                    Some(em) => loc(el_i).zip(loc(em)).map(|(a, b)| elbow_centre(a, b)),
                    None => loc(el_i),
                };
                if let (Some(seg), Some(pt)) = (seg, point) {
                    tp.pivot_local[f] = Some(seg.inverse_transform_point(&pt.into()).coords);
                }
                seg.zip(pivot)
                    .map(|(seg, p)| seg.transform_point(&p.centre_local_m.into()).coords)
            }
            _ => gh_i.and_then(loc),
        };
        let rs = loc(rs_i);
        let us = us_i.and_then(loc);
        let w = match (rs, us) {
            (Some(a), Some(b)) => Some(wrist_centre(a, b)),
            (Some(a), None) if us_i.is_none() => Some(a),
            _ => None,
        };
        let el = loc(el_i);
        let (e, hum) = match (em_i, gh, el) {
            (Some(em_idx), Some(gh), Some(el)) => match loc(em_idx) {
                Some(em) => (
                    Some(elbow_centre(el, em)),
                    humerus_frame_isb1(gh, el, em).ok(),
                ),
                None => (None, None),
            },
            (None, Some(gh), Some(el)) => {
                // single elbow marker: offset medially along the lateral normal
                let n_lat = w.and_then(|w| {
                    let a = w - el;
                    let b = gh - el;
                    let c = a.cross(&b);
                    (c.norm() > (15f64.to_radians()).sin() * a.norm() * b.norm())
                        .then(|| c.normalize())
                });
                let n_lat = match n_lat {
                    Some(n) => n,
                    None => {
                        tp.low_quality[f] = true;
                        let arm = (gh - el).normalize();
                        let z = Vector3::z();
                        (z - arm * arm.dot(&z)).try_normalize(1e-9).unwrap_or(z)
                    }
                };
                let e = el - n_lat * PIG_ELBOW_OFFSET_M;
                let h = w.and_then(|w| humerus_frame_isb2(gh, e, w).ok());
                if h.is_none() {
                    tp.low_quality[f] = true;
                }
                (Some(e), h)
            }
            _ => (None, None),
        };
        tp.forearm[f] = match (e, rs, us) {
            (Some(e), Some(rs), Some(us)) => forearm_frame(e, rs, us).ok(),
            _ => None,
        };
        tp.gh[f] = gh;
        tp.e[f] = e;
        tp.w[f] = w;
        tp.humerus[f] = hum;
        tp.humerus_baseline[f] = match (gh, e, w) {
            (Some(gh), Some(e), Some(w)) => {
                let a = (gh - e).angle(&(w - e));
                if std::f64::consts::PI - a > BASELINE_OPTION2_MIN_FLEXION_RAD {
                    humerus_frame_isb2(gh, e, w).ok().or(hum)
                } else {
                    hum
                }
            }
            _ => hum,
        };
    }
    if tp.gh_method.is_pivot() && pivot.is_none() {
        if tp.pivot_local.iter().all(Option::is_none) {
            return Err(Error::NoUsableFrames {
                path: path.to_path_buf(),
                frames: n,
                reason: "no frame with the pivot segment's markers and the elbow (GH pivot fit)"
                    .into(),
            });
        }
        return Ok(tp);
    }
    if tp.gh.iter().all(Option::is_none) || tp.e.iter().all(Option::is_none) {
        return Err(Error::NoUsableFrames {
            path: path.to_path_buf(),
            frames: n,
            reason: "no frame with the thorax landmarks, GH and the elbow all present".into(),
        });
    }
    Ok(tp)
}

/// Per-frame output of the stage for one trial (the angles Parquet's columns), plus metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct AnglesTable {
    /// Source frame numbers.
    pub frame: Vec<u32>,
    /// Time from the first frame, s.
    pub time_s: Vec<f64>,
    /// Humerus polar angle φpo, rad.
    pub phi_po: Vec<Option<f64>>,
    /// Humerus azimuth φaz, rad.
    pub phi_az: Vec<Option<f64>>,
    /// Girdle elevation φed, rad.
    pub phi_ed: Vec<Option<f64>>,
    /// Girdle protraction φpr, rad.
    pub phi_pr: Vec<Option<f64>>,
    /// Baseline joint angles θb1…θb7, rad (θb1 = φed, θb2 = φpr).
    pub theta_b: [Vec<Option<f64>>; 7],
    /// Wrist target position (x, y, z), thorax frame, m.
    pub wrist_m: [Vec<Option<f64>>; 3],
    /// Wrist target orientation quaternion (w, x, y, z), thorax frame.
    pub wrist_q: [Vec<Option<f64>>; 4],
    /// A landmark needed for the angles is missing in this frame (angles null).
    pub missing_landmarks: Vec<bool>,
    /// φpo < 0.1 rad: the azimuth is computed but ill-defined.
    pub azimuth_ill_defined: Vec<bool>,
    /// A substitute (single elbow marker, degenerate frame) was geometrically weak.
    pub low_quality: Vec<bool>,
    /// A marker used by the stage was gap-filled in this frame (`--fill-gaps`).
    pub gap_filled: Vec<bool>,
    /// Metadata (written as JSON under the Parquet key `freexo.angles`).
    pub meta: AnglesMeta,
}

/// Metadata of one angles file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AnglesMeta {
    /// Source file.
    pub source: String,
    /// Subject.
    pub subject: String,
    /// Session.
    pub session: String,
    /// Trial.
    pub trial: String,
    /// Arm side.
    pub side: Side,
    /// Marker rate, Hz.
    pub rate_hz: f64,
    /// Methods used (key → description).
    pub methods: BTreeMap<String, String>,
    /// The session's `Oc` (thorax frame, m), with its fit, radius and SC distance.
    pub oc: OcEstimate,
    /// Trials whose GH samples the `Oc` fit used.
    pub oc_trials: Vec<String>,
    /// How each of those takes agrees with the session's `Oc` fit (GH about the pooled
    /// sphere, [`TakeAgreement`]); empty for one take, or when the fit was not used (rejected:
    /// SC or the model's default instead).
    #[serde(default)]
    pub oc_takes: Vec<TakeAgreement>,
    /// Subject scaling of the kinematic model (segment lengths, m), when θb3…θb7 were computed.
    pub scaling: Option<serde_json::Value>,
    /// The session's functional GH fit, when GH came from one.
    #[serde(default)]
    pub gh_pivot: Option<GhPivot>,
    /// Every fallback or degraded method taken for this trial ([`crate::warnings::Warning`]
    /// messages: the reader's notes on the input, GH, substitutes, gap filling, the session's
    /// `Oc`, scaling); also the file's top-level [`freexo_io::schema::keys::WARNINGS`].
    pub warnings: Vec<String>,
    /// The trial's motion, when a motion map named it (`--motion-map`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<String>,
    /// Which map and pattern named the motion (`--motion-map 'boire=…' (pattern boire)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion_source: Option<String>,
}

/// Trials of one subject and session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionGroup {
    /// Subject.
    pub subject: String,
    /// Session.
    pub session: String,
    /// Indices into the input slice.
    pub members: Vec<usize>,
}

/// The (subject, session) a recording read from `path` belongs to, by which `Oc` is fitted:
/// its subject (`unknown` when absent) and its `session` extra metadata, else the name of
/// its folder (`session` when it has none). A folder named after the trial it holds is a
/// trial folder, not a session: its name equals the file's stem or the recording's trial
/// (case-insensitive), or it is a Hive `trial=…` partition (`freexo convert --partition`);
/// the session is then the nearest folder above that is not one. So a session exported with
/// one folder per trial is one session, not one per trial (and `Oc` is fitted on its pooled
/// trials, as CONVENTIONS.md asks). The rule looks at one path only, so the command, the
/// Python binding and the Spark and Ray map steps (which see a batch of files, never the
/// whole set) agree.
pub fn session_key(rec: &Recording, path: &Path) -> (String, String) {
    let subject = rec.subject.clone().unwrap_or_else(|| "unknown".into());
    let session = rec
        .extra
        .get("session")
        .cloned()
        .or_else(|| session_folder(path, rec.trial.as_deref()))
        .unwrap_or_else(|| "session".into());
    (subject, session)
}

/// The name of the nearest folder of `path` that is not a trial folder (see
/// [`session_key`]); `None` when there is none.
fn session_folder(path: &Path, trial: Option<&str>) -> Option<String> {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let names: Vec<String> = [stem.clone(), trial.map(str::to_owned)]
        .into_iter()
        .flatten()
        .flat_map(|n| {
            // `trial.c3d.parquet` (convert kept the extension) names trial `trial` too.
            let bare = Path::new(&n)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned());
            [Some(n), bare]
        })
        .flatten()
        .collect();
    let is_trial_folder = |folder: &str| {
        folder.starts_with("trial=") || names.iter().any(|n| n.eq_ignore_ascii_case(folder))
    };
    path.parent()?
        .iter()
        .rev()
        .map(|c| c.to_string_lossy().into_owned())
        .take_while(|c| !matches!(c.as_str(), "/" | "." | ".." | ""))
        .find(|c| !is_trial_folder(c))
}

/// Groups trials by (subject, session), in first-appearance order.
pub fn group_sessions(trials: &[TrialPoints]) -> Vec<SessionGroup> {
    let mut groups: Vec<SessionGroup> = Vec::new();
    for (i, t) in trials.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| g.subject == t.subject && g.session == t.session)
        {
            Some(g) => g.members.push(i),
            None => groups.push(SessionGroup {
                subject: t.subject.clone(),
                session: t.session.clone(),
                members: vec![i],
            }),
        }
    }
    groups
}

/// The sessions of a run for its summary ([`freexo_io::batch::BatchReport::groups`]): per
/// (subject, session), in first-appearance order, the trials that formed it and how its `Oc`
/// was obtained (from the tables' metadata).
pub fn session_groups<'a>(
    tables: impl IntoIterator<Item = &'a AnglesTable>,
) -> Vec<freexo_io::batch::InputGroup> {
    let mut keys: Vec<(String, String)> = Vec::new();
    let mut groups: Vec<freexo_io::batch::InputGroup> = Vec::new();
    for t in tables {
        let m = &t.meta;
        let key = (m.subject.clone(), m.session.clone());
        if let Some(i) = keys.iter().position(|k| *k == key) {
            groups[i].members.push(m.trial.clone());
            continue;
        }
        let on = m.oc_trials.join(", ");
        let fit = m.oc.fit.as_ref().map_or(String::new(), |f| {
            format!(
                " (radius {:.3} m, RMS {:.2} mm, coverage {:.4})",
                f.radius_m,
                f.rms_residual_m * 1e3,
                f.coverage
            )
        });
        let note = match m.oc.source {
            human::OcSource::SphereFit | human::OcSource::SphereFitUnchecked => {
                format!("Oc: sphere fit on {on}{fit}")
            }
            human::OcSource::ScFallback => {
                format!("Oc: SC, the sphere fit on {on}{fit} rejected")
            }
            human::OcSource::ModelDefault => {
                format!("Oc: the model's default, the sphere fit on {on}{fit} rejected and no SC")
            }
            human::OcSource::Explicit => "Oc: given (--oc)".to_string(),
        };
        keys.push(key);
        groups.push(freexo_io::batch::InputGroup {
            name: format!("session {} / {}", m.subject, m.session),
            members: vec![m.trial.clone()],
            note,
        });
    }
    groups
}

/// Fits the session's `Oc` (once): on the calibration trials when any, else pooled.
/// Returns the estimate and the names of the trials used.
pub fn session_oc(
    trials: &[&TrialPoints],
    opts: &AnglesOptions,
) -> Result<(OcEstimate, Vec<String>)> {
    let calib: Vec<&&TrialPoints> = trials.iter().filter(|t| t.is_calibration).collect();
    let used: Vec<&TrialPoints> = if calib.is_empty() {
        trials.to_vec()
    } else {
        calib.into_iter().copied().collect()
    };
    let gh: Vec<Vector3<f64>> = used
        .iter()
        .flat_map(|t| t.gh.iter().flatten().copied())
        .collect();
    let sc: Vec<Vector3<f64>> = used
        .iter()
        .flat_map(|t| t.sc.iter().flatten().copied())
        .collect();
    let path = used.first().map(|t| t.path.clone()).unwrap_or_default();
    let sc_opt = (!sc.is_empty()).then_some(sc.as_slice());
    let est = estimate_oc(&gh, sc_opt, opts.oc_m.map(Vector3::from), &opts.oc_options);
    // No SC and no acceptable fit (e.g. Plug-in Gait, walking): the model's default Oc.
    let est = match est {
        Ok(e) if e.source != human::OcSource::SphereFitUnchecked => e,
        other => {
            let why = match &other {
                Ok(e) => e.warnings.join("; "),
                Err(err) => err.to_string(),
            };
            let mut e = estimate_oc(
                &gh,
                sc_opt,
                Some(opts.model.oc_thorax_m()),
                &opts.oc_options,
            )
            .map_err(core_err(&path))?;
            e.source = human::OcSource::ModelDefault;
            e.warnings = match other {
                Ok(u) => {
                    e.fit = u.fit;
                    u.warnings
                }
                Err(_) => vec![why],
            };
            e
        }
    };
    Ok((est, used.iter().map(|t| t.trial.clone()).collect()))
}

/// Computes one trial's table given the session's `Oc`.
///
/// With `model` (scaled to the subject, see [`session_scaling`]) the baseline θb3…θb7 are
/// solved and the wrist target pose is FK(θb); without it θb3…θb7 are null and the wrist pose
/// is the measured W and forearm frame.
pub fn trial_angles(
    tp: &TrialPoints,
    oc: &OcEstimate,
    oc_trials: &[String],
    side: Side,
    model: Option<(&KinematicModel, &SubjectScaling)>,
) -> AnglesTable {
    let n = tp.frame.len();
    let none = || vec![None; n];
    let mut t = AnglesTable {
        frame: tp.frame.clone(),
        time_s: tp.time_s.clone(),
        phi_po: none(),
        phi_az: none(),
        phi_ed: none(),
        phi_pr: none(),
        theta_b: std::array::from_fn(|_| none()),
        wrist_m: std::array::from_fn(|_| none()),
        wrist_q: std::array::from_fn(|_| none()),
        missing_landmarks: vec![false; n],
        azimuth_ill_defined: vec![false; n],
        low_quality: tp.low_quality.clone(),
        gap_filled: tp.gap_filled.clone(),
        meta: AnglesMeta {
            source: tp.path.display().to_string(),
            subject: tp.subject.clone(),
            session: tp.session.clone(),
            trial: tp.trial.clone(),
            side,
            rate_hz: tp.rate_hz,
            methods: tp.methods.clone(),
            oc: oc.clone(),
            oc_trials: oc_trials.to_vec(),
            oc_takes: vec![],
            scaling: None,
            gh_pivot: None,
            warnings: tp.warnings.clone(),
            motion: None,
            motion_source: None,
        },
    };
    t.meta.methods.insert(
        "oc".into(),
        format!(
            "{:?}: once per subject+session, geometric least-squares sphere fit of GH in the thorax frame started from the algebraic fit (CONVENTIONS.md)",
            oc.source
        ),
    );
    let mut solver = model.map(|(m, sc)| {
        t.meta.scaling = serde_json::to_value(sc).ok();
        BaselineSolver::new(m)
    });
    t.meta.methods.insert(
        "theta_b".into(),
        if solver.is_some() {
            "θb1 = φed, θb2 = φpr (girdle block, Eq. 16); θb3…θb5: Newton least-squares solve making the model's upper-arm frame (Y = GH − E, Z = elbow axis z6) equal the ISB humerus frame — option 2 (Z ⟂ humerus and forearm) when the elbow is flexed > 0.35 rad, option 1 otherwise (Eq. 17); θb6: signed angle about z6 onto unit(W − E); θb7: twist about z7 onto the forearm frame (Eq. 18); model scaled by KinematicModel::with_subject".into()
        } else {
            "θb1 = φed, θb2 = φpr; θb3…θb7 null (no kinematic model)".into()
        },
    );
    t.meta.methods.insert(
        "wrist_pose".into(),
        if solver.is_some() {
            "FK(θb) of the subject-scaled model: wrist centre frame (baseline trajectory, §3.3)"
                .into()
        } else {
            "measured W and the forearm frame at W".into()
        },
    );
    let mut worst_w = 0.0f64;
    let mut worst_f = 0.0f64;
    let ocv = oc.oc();
    for f in 0..n {
        let (Some(gh), Some(e)) = (tp.gh[f], tp.e[f]) else {
            t.missing_landmarks[f] = true;
            continue;
        };
        match humerus_angles(gh, e) {
            Ok(h) => {
                t.phi_po[f] = Some(h.phi_po_rad);
                t.phi_az[f] = Some(h.phi_az_rad);
                t.azimuth_ill_defined[f] = h.azimuth_ill_defined;
            }
            Err(_) => t.low_quality[f] = true,
        }
        if let Ok(g) = girdle_angles(gh, ocv) {
            t.phi_ed[f] = Some(g.phi_ed_rad);
            t.phi_pr[f] = Some(g.phi_pr_rad);
            t.theta_b[0][f] = Some(g.phi_ed_rad);
            t.theta_b[1][f] = Some(g.phi_pr_rad);
        }
        let Some(w) = tp.w[f] else {
            t.missing_landmarks[f] = true;
            continue;
        };
        let mut pose = (w, tp.forearm[f]);
        if let (Some(s), Some(hum), Some(ed), Some(pr)) = (
            solver.as_mut(),
            tp.humerus_baseline[f],
            t.phi_ed[f],
            t.phi_pr[f],
        ) {
            let inp = BaselineInput {
                phi_ed_rad: ed,
                phi_pr_rad: pr,
                humerus: hum,
                e_m: e,
                w_m: w,
                forearm: tp.forearm[f],
            };
            if let Ok(b) = s.solve(&inp) {
                let n_theta = if b.has_pronation { 7 } else { 6 };
                for k in 2..n_theta {
                    t.theta_b[k][f] = Some(b.theta_rad[k]);
                }
                worst_w = worst_w.max(b.wrist_residual_m);
                worst_f = worst_f.max(b.forearm_residual_rad);
                if !b.within_limits || b.wrist_residual_m > WRIST_RESIDUAL_FLAG_M {
                    t.low_quality[f] = true;
                }
                let mut d = freexo_core::kinematics::Data::new(s.model());
                freexo_core::kinematics::forward_kinematics(s.model(), &mut d, &b.theta_rad);
                pose = (
                    d.wrist_centre_m(),
                    b.has_pronation.then_some(d.wrist().rotation),
                );
            }
        }
        for k in 0..3 {
            t.wrist_m[k][f] = Some(pose.0[k]);
        }
        if let Some(r) = pose.1 {
            let q = UnitQuaternion::from_rotation_matrix(&r);
            for (k, v) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
                t.wrist_q[k][f] = Some(v);
            }
        }
    }
    if solver.is_some() {
        t.meta.methods.insert(
            "baseline_residual".into(),
            format!("max |W_FK(θb) − W| = {worst_w:.3e} m, max forearm orientation error = {worst_f:.3e} rad"),
        );
    }
    t
}

/// Elbow flexion above which the baseline uses the ISB option-2 humerus frame, rad (20°).
pub const BASELINE_OPTION2_MIN_FLEXION_RAD: f64 = 0.35;

/// Frames whose FK(θb) wrist misses the measured W by more than this are flagged
/// `low_quality`, metres.
pub const WRIST_RESIDUAL_FLAG_M: f64 = 0.02;

/// Runs the stage on in-memory recordings: points per trial, `Oc` once per subject+session,
/// then the tables. Returns one result per input, in input order (a bad trial does not stop
/// the others; a session whose `Oc` cannot be estimated fails all its trials).
pub fn compute(inputs: &[(PathBuf, Recording)], opts: &AnglesOptions) -> Vec<Result<AnglesTable>> {
    let points: Vec<Result<TrialPoints>> = inputs
        .iter()
        .map(|(p, r)| trial_points(r, p, opts, None))
        .collect();
    let ok: Vec<(usize, &TrialPoints)> = points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.as_ref().ok().map(|p| (i, p)))
        .collect();
    let mut ok_points: Vec<TrialPoints> = ok.iter().map(|(_, p)| (*p).clone()).collect();
    let mut out: Vec<Option<Result<AnglesTable>>> = (0..inputs.len()).map(|_| None).collect();
    for g in group_sessions(&ok_points) {
        // pivot GH: one fit per session (per pivot method), then the points again with GH
        let mut pivot = None;
        let mut failed: Option<String> = None;
        for method in [GhMethod::PivotScapula, GhMethod::PivotThorax] {
            let idx: Vec<usize> = g
                .members
                .iter()
                .copied()
                .filter(|&k| ok_points[k].gh_method == method)
                .collect();
            if idx.is_empty() {
                continue;
            }
            let members: Vec<&TrialPoints> = idx.iter().map(|&k| &ok_points[k]).collect();
            match session_gh_pivot(&members) {
                Ok(p) => {
                    for &k in &idx {
                        let (path, rec) = &inputs[ok[k].0];
                        match trial_points(rec, path, opts, Some(&p)) {
                            Ok(tp) => ok_points[k] = tp,
                            Err(e) => failed = Some(e.to_string()),
                        }
                    }
                    pivot = Some(p);
                }
                Err(e) => failed = Some(format!("GH pivot fit failed: {e}")),
            }
        }
        if let Some(msg) = failed {
            for &k in &g.members {
                out[ok[k].0] = Some(Err(Error::NoUsableFrames {
                    path: ok_points[k].path.clone(),
                    frames: ok_points[k].frame.len(),
                    reason: msg.clone(),
                }));
            }
            continue;
        }
        let members: Vec<&TrialPoints> = g.members.iter().map(|&k| &ok_points[k]).collect();
        match session_oc(&members, opts) {
            Ok((oc, used)) => {
                let oc_takes: Vec<(String, Vec<Vector3<f64>>)> = members
                    .iter()
                    .filter(|t| used.contains(&t.trial))
                    .map(|t| (t.trial.clone(), t.gh.iter().flatten().copied().collect()))
                    .collect();
                // Judged only when the fit is used: a rejected fit (SC or the model's default
                // instead) is ill-conditioned, so a take's residual about it says nothing.
                let oc_takes = match (&oc.fit, oc.source) {
                    (Some(f), human::OcSource::SphereFit) => take_agreement(f, &oc_takes),
                    _ => vec![],
                };
                let scaled = session_scaling(&members, &oc, &opts.model);
                for &k in &g.members {
                    let model = scaled.as_ref().ok().map(|(m, s)| (m, s));
                    let mut table = trial_angles(&ok_points[k], &oc, &used, opts.side, model);
                    if ok_points[k].gh_method.is_pivot() {
                        if let Some(p) = pivot
                            .as_ref()
                            .filter(|p| p.fit.coverage < GH_PIVOT_MIN_COVERAGE)
                        {
                            warnings::push(
                                &mut table.meta.warnings,
                                Warning::GhPivotLowCoverage {
                                    coverage: p.fit.coverage,
                                    min: GH_PIVOT_MIN_COVERAGE,
                                },
                            );
                        }
                        if let Some(p) = pivot.as_ref() {
                            let (lo, hi) = GH_PIVOT_RADIUS_RANGE_M;
                            let r = p.fit.radius_m;
                            let rms = p.fit.rms_residual_m;
                            if !(lo..=hi).contains(&r) || rms.is_nan() || rms > GH_PIVOT_MAX_RMS_M {
                                warnings::push(
                                    &mut table.meta.warnings,
                                    Warning::GhPivotImplausible {
                                        radius_m: r,
                                        rms_m: rms,
                                        radius_range_m: GH_PIVOT_RADIUS_RANGE_M,
                                        max_rms_m: GH_PIVOT_MAX_RMS_M,
                                    },
                                );
                            }
                        }
                        if let Some(w) = pivot
                            .as_ref()
                            .and_then(|p| disagreeing_takes("GH pivot", &p.takes))
                        {
                            warnings::push(&mut table.meta.warnings, w);
                        }
                        table.meta.gh_pivot = pivot.clone();
                    }
                    if let Some(w) = disagreeing_takes("Oc", &oc_takes) {
                        warnings::push(&mut table.meta.warnings, w);
                    }
                    table.meta.oc_takes = oc_takes.clone();
                    if let Some(w) = Warning::from_oc(&oc) {
                        warnings::push(&mut table.meta.warnings, w);
                    }
                    if let Err(e) = &scaled {
                        // The core's reason, without the session's first file.
                        let reason = match e {
                            Error::Core { source, .. } => source.to_string(),
                            other => other.to_string(),
                        };
                        warnings::push(
                            &mut table.meta.warnings,
                            Warning::ModelScalingFailed { reason },
                        );
                    }
                    if let Some(map) = &opts.motion_map
                        && let Some((pat, m)) = map.rule_for(&table.meta.trial)
                    {
                        table.meta.motion = Some(m.to_string());
                        table.meta.motion_source = Some(format!("{} (pattern {pat})", map.origin));
                    }
                    out[ok[k].0] = Some(Ok(table));
                }
            }
            Err(e) => {
                let msg = e.to_string();
                for &k in &g.members {
                    out[ok[k].0] = Some(Err(Error::NoUsableFrames {
                        path: ok_points[k].path.clone(),
                        frames: ok_points[k].frame.len(),
                        reason: format!("session Oc failed: {msg}"),
                    }));
                }
            }
        }
    }
    points
        .into_iter()
        .zip(out)
        .map(|(p, o)| match (p, o) {
            (Err(e), _) => Err(e),
            (Ok(_), Some(r)) => r,
            (Ok(tp), None) => Err(Error::NoUsableFrames {
                path: tp.path,
                frames: tp.frame.len(),
                reason: "not grouped".into(),
            }),
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Presets and Parquet I/O
// ---------------------------------------------------------------------------------------

impl MarkerRoles {
    /// Builds the stage's role map from a marker preset ([`freexo_io::presets::Preset`]). Presets
    /// whose roles are ISB landmark names (`isb`, user files with `IJ`, `EL`, …, `AC_CONTRA`)
    /// map one to one; the Plug-in Gait preset (roles `CLAV`, `STRN`, `T10`, `RSHO`, …) is
    /// translated: IJ ≈ CLAV, PX ≈ STRN, T8 ≈ T10, AC = (R|L)SHO, AC_CONTRA = the other SHO,
    /// EL = (R|L)ELB, RS = (R|L)WRA, US = (R|L)WRB.
    pub fn from_preset(p: &freexo_io::presets::Preset, side: Side) -> Self {
        let (s, o) = if side == Side::Right {
            ("R", "L")
        } else {
            ("L", "R")
        };
        let pig: [(Role, String); 9] = [
            (Role::IJ, "CLAV".into()),
            (Role::PX, "STRN".into()),
            (Role::C7, "C7".into()),
            (Role::T8, "T10".into()),
            (Role::AC, format!("{s}SHO")),
            (Role::ACContra, format!("{o}SHO")),
            (Role::EL, format!("{s}ELB")),
            (Role::RS, format!("{s}WRA")),
            (Role::US, format!("{s}WRB")),
        ];
        let mut labels = BTreeMap::new();
        if p.roles.contains_key("CLAV") && !p.roles.contains_key("IJ") {
            for (role, key) in pig {
                if let Some(l) = p.roles.get(&key) {
                    labels.insert(role, l.clone());
                }
            }
        } else {
            for (k, l) in &p.roles {
                if let Some(role) = Role::from_name(k) {
                    labels.insert(role, l.clone());
                }
            }
        }
        Self {
            name: p.name.clone(),
            labels,
        }
    }
}

/// The two key-value metadata entries of the files [`write_batch_atomic`] writes: `key` =
/// `value` and [`freexo_io::schema::keys::READER_VERSION`].
fn file_key_values(key: &str, value: String) -> Vec<parquet::file::metadata::KeyValue> {
    parquet_io::key_values([
        (key, value),
        (
            freexo_io::schema::keys::READER_VERSION,
            parquet_io::READER_VERSION.to_string(),
        ),
    ])
}

/// Writes one Arrow batch as a Parquet file atomically through the crate's one writer
/// ([`freexo_io::parquet_io`]: zstd level 3, temp file + rename), a dictionary only on
/// `dictionary_columns`, and two key-value metadata entries: `key` = `value` and
/// [`freexo_io::schema::keys::READER_VERSION`].
pub fn write_batch_atomic(
    path: &Path,
    batch: &arrow_array::RecordBatch,
    key: &str,
    value: String,
    dictionary_columns: &[&str],
) -> Result<()> {
    let table = parquet_io::TableSpec {
        schema: batch.schema(),
        key_values: file_key_values(key, value),
        dictionary_columns,
    };
    let opts = parquet_io::WriteOptions::new();
    parquet_io::write_batches(path, table, [Ok(batch.clone())], &opts)
}

impl AnglesTable {
    /// The table as one Arrow batch of [`freexo_io::schema::angles`].
    pub fn to_record_batch(&self) -> Result<arrow_array::RecordBatch> {
        use arrow_array::{ArrayRef, BooleanArray, Float64Array, UInt32Array};
        use std::sync::Arc;
        let mut cols: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from(self.frame.clone())),
            Arc::new(Float64Array::from(self.time_s.clone())),
        ];
        let f = |v: &Vec<Option<f64>>| -> ArrayRef { Arc::new(Float64Array::from(v.clone())) };
        for v in [&self.phi_po, &self.phi_az, &self.phi_ed, &self.phi_pr] {
            cols.push(f(v));
        }
        for v in self
            .theta_b
            .iter()
            .chain(&self.wrist_m)
            .chain(&self.wrist_q)
        {
            cols.push(f(v));
        }
        for v in [
            &self.missing_landmarks,
            &self.azimuth_ill_defined,
            &self.low_quality,
            &self.gap_filled,
        ] {
            cols.push(Arc::new(BooleanArray::from(v.clone())));
        }
        arrow_array::RecordBatch::try_new(freexo_io::schema::angles(), cols)
            .map_err(|e| pq_err(Path::new(&self.meta.source), e))
    }

    /// The metadata JSON recorded under [`freexo_io::schema::ANGLES_METADATA_KEY`].
    fn meta_json(&self) -> String {
        serde_json::to_string(&self.meta).unwrap_or_else(|_| "null".into())
    }

    /// The file's key-value metadata: the metadata JSON under
    /// [`freexo_io::schema::ANGLES_METADATA_KEY`], the warnings ([`AnglesMeta::warnings`]) as a
    /// JSON array under [`freexo_io::schema::keys::WARNINGS`] (the key of every freexo table) and
    /// the reader version.
    fn key_values(&self) -> Vec<parquet::file::metadata::KeyValue> {
        let mut kv = file_key_values(freexo_io::schema::ANGLES_METADATA_KEY, self.meta_json());
        kv.extend(parquet_io::key_values([(
            freexo_io::schema::keys::WARNINGS,
            serde_json::to_string(&self.meta.warnings).unwrap_or_else(|_| "[]".into()),
        )]));
        kv
    }

    /// Writes the angles Parquet file atomically, metadata as JSON under
    /// [`freexo_io::schema::ANGLES_METADATA_KEY`] and the warnings under
    /// [`freexo_io::schema::keys::WARNINGS`].
    pub fn write_parquet(&self, path: &Path) -> Result<()> {
        let batch = self.to_record_batch()?;
        let table = parquet_io::TableSpec {
            schema: batch.schema(),
            key_values: self.key_values(),
            dictionary_columns: &parquet_io::ANGLES_DICTIONARY_COLUMNS,
        };
        parquet_io::write_batches(path, table, [Ok(batch)], &parquet_io::WriteOptions::new())
    }

    /// The table as [`AnglesTable::write_parquet`] writes it, in memory: one batch of
    /// [`freexo_io::schema::angles`] whose schema metadata is the file's key-value metadata.
    pub fn to_arrow(&self) -> Result<arrow_array::RecordBatch> {
        let batch = self.to_record_batch()?;
        let meta = freexo_io::parquet_io::kv_map(&self.key_values());
        let schema = arrow_schema::Schema::clone(&freexo_io::schema::angles()).with_metadata(meta);
        batch
            .with_schema(std::sync::Arc::new(schema))
            .map_err(|e| pq_err(Path::new(&self.meta.source), e))
    }

    /// Reads an angles Parquet file written by [`AnglesTable::write_parquet`].
    pub fn read_parquet(path: &Path) -> Result<Self> {
        use arrow_array::{Array, BooleanArray, Float64Array, UInt32Array};
        let (builder, kv) = freexo_io::parquet_io::open(path)?;
        let meta_json = kv
            .get(freexo_io::schema::ANGLES_METADATA_KEY)
            .cloned()
            .ok_or_else(|| Error::Malformed {
                path: path.to_path_buf(),
                field: freexo_io::schema::ANGLES_METADATA_KEY.into(),
                value: "absent".into(),
                reason: "not an angles file written by `freexo angles`".into(),
            })?;
        let meta: AnglesMeta = serde_json::from_str(&meta_json).map_err(|e| Error::Malformed {
            path: path.to_path_buf(),
            field: freexo_io::schema::ANGLES_METADATA_KEY.into(),
            value: meta_json.chars().take(60).collect(),
            reason: e.to_string(),
        })?;
        let reader = builder.build().map_err(|e| pq_err(path, e))?;
        let mut frame = Vec::new();
        let mut time_s = Vec::new();
        let mut fcols: Vec<Vec<Option<f64>>> = vec![Vec::new(); 18];
        let mut flags: Vec<Vec<bool>> = vec![Vec::new(); 4];
        let missing_col = |name: &str| Error::Malformed {
            path: path.to_path_buf(),
            field: name.into(),
            value: "absent or wrong type".into(),
            reason: "angles schema column".into(),
        };
        let names: Vec<&str> = freexo_io::schema::ANGLE_COLUMNS
            .iter()
            .chain(&freexo_io::schema::WRIST_COLUMNS)
            .copied()
            .collect();
        for b in reader {
            let b = b.map_err(|e| pq_err(path, e))?;
            let fr = b
                .column_by_name("frame")
                .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
                .ok_or_else(|| missing_col("frame"))?;
            frame.extend(fr.values().iter().copied());
            let t = b
                .column_by_name("time_s")
                .and_then(|c| c.as_any().downcast_ref::<Float64Array>())
                .ok_or_else(|| missing_col("time_s"))?;
            time_s.extend(t.values().iter().copied());
            for (k, name) in names.iter().enumerate() {
                let c = b
                    .column_by_name(name)
                    .and_then(|c| c.as_any().downcast_ref::<Float64Array>())
                    .ok_or_else(|| missing_col(name))?;
                fcols[k].extend(c.iter());
            }
            for (k, name) in freexo_io::schema::FLAG_COLUMNS.iter().enumerate() {
                let c = b
                    .column_by_name(name)
                    .and_then(|c| c.as_any().downcast_ref::<BooleanArray>())
                    .ok_or_else(|| missing_col(name))?;
                flags[k].extend((0..c.len()).map(|i| c.value(i)));
            }
        }
        let mut it = fcols.into_iter();
        let mut next = || it.next().unwrap_or_default();
        let phi_po = next();
        let phi_az = next();
        let phi_ed = next();
        let phi_pr = next();
        let theta_b = std::array::from_fn(|_| next());
        let wrist_m = std::array::from_fn(|_| next());
        let wrist_q = std::array::from_fn(|_| next());
        let mut fl = flags.into_iter();
        Ok(Self {
            frame,
            time_s,
            phi_po,
            phi_az,
            phi_ed,
            phi_pr,
            theta_b,
            wrist_m,
            wrist_q,
            missing_landmarks: fl.next().unwrap_or_default(),
            azimuth_ill_defined: fl.next().unwrap_or_default(),
            low_quality: fl.next().unwrap_or_default(),
            gap_filled: fl.next().unwrap_or_default(),
            meta,
        })
    }
}
