//! Every fallback and degraded method of the pipeline, in one place: the inventory of
//! [`Warning`]s, each with its message format (its [`Display`](std::fmt::Display)).
//!
//! A warning is never printed where it arises: the stages return it as data, rendered to its
//! message (a `String` beginning with the tag of its kind, `Oc:`, `GH:`, `training:`,
//! `IK ctppg:`, …), and every consumer shows the same text:
//!
//! | stage | file (top-level metadata) | command line | Python |
//! |---|---|---|---|
//! | `convert` (reader notes, [`freexo_io::Recording::warnings`]) | `freexo.warnings` of each table | the file's status line and the run summary, `convert-report.json` | `read*`: schema metadata `freexo.warnings`, one `freexo.FreexoWarning` each |
//! | `angles` | `freexo.warnings` (and `warnings` inside `freexo.angles`) | status line, summary, `angles-report.json` | `angles`: the same metadata, one `FreexoWarning` each |
//! | `train` | `warnings` of the model document | printed after the fit | `GirdleModel.warnings` |
//! | `evaluate` | `freexo.warnings` of `<trial>.predictions.parquet`, `warnings` of `evaluate.json` | printed after the tables | — (no Python evaluate) |
//! | `ik` | `freexo.warnings` of `<trial>.ik.parquet`, `warnings` of `ik.json` | printed after the table | `ik`: metadata and `FreexoWarning`s |
//!
//! The core (`freexo-core`) decides some of these and returns the decision as data, never
//! text on a stream: [`freexo_core::human::OcEstimate`] (`source`, and the reasons a fit was
//! rejected in its `warnings`), [`freexo_core::controller::RhythmExtension::contains`] (the
//! training box), [`freexo_core::ik::IkSolution::saturated_mask`] (joints held on a limit).

use freexo_core::human::{OcEstimate, OcSource};
use freexo_io::batch::plural;
use std::fmt;

/// One fallback or degraded method taken for a file (see the module docs for where it
/// surfaces). Angles in rad, lengths in m unless the field says otherwise.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    // --- angles: Oc (decided by `freexo_core::human::estimate_oc`) ---
    /// The session's Oc sphere fit was rejected (`reasons`: the core's, e.g. `coverage
    /// 0.0002 < 0.0100`) and SC's mean thorax-frame position is Oc instead.
    OcScFallback {
        /// Why the fit was rejected ([`OcEstimate::warnings`]).
        reasons: Vec<String>,
    },
    /// The Oc fit was rejected (or failed) and the recording has no SC marker: Oc is the
    /// kinematic model's default (thorax frame).
    OcModelDefault {
        /// Why the fit was rejected ([`OcEstimate::warnings`]).
        reasons: Vec<String>,
    },
    // --- angles: GH ---
    /// GH from the thorax-frame pivot fit, the last resort of `--gh auto`: the elbow's pivot
    /// centre in the thorax frame is a mean GH position; the girdle's motion is ignored.
    GhThoraxPivot,
    /// The session's GH pivot fit has a coverage below the threshold: the elbow samples span
    /// a thin arc, so GH is poorly determined along the arc's normal.
    GhPivotLowCoverage {
        /// The fit's coverage (dimensionless).
        coverage: f64,
        /// The threshold ([`crate::angles::GH_PIVOT_MIN_COVERAGE`]).
        min: f64,
    },
    /// The session's GH pivot fit fails a plausibility gate: its radius (the humerus length)
    /// outside [`crate::angles::GH_PIVOT_RADIUS_RANGE_M`], or its RMS residual above
    /// [`crate::angles::GH_PIVOT_MAX_RMS_M`] (e.g. takes pooled that disagree).
    GhPivotImplausible {
        /// The fit's radius, m.
        radius_m: f64,
        /// The fit's RMS residual, m.
        rms_m: f64,
        /// The plausible radii, m ([`crate::angles::GH_PIVOT_RADIUS_RANGE_M`]).
        radius_range_m: (f64, f64),
        /// The largest plausible RMS residual, m ([`crate::angles::GH_PIVOT_MAX_RMS_M`]).
        max_rms_m: f64,
    },
    /// Takes pooled into a session disagree with the others' sphere fit (GH pivot or `Oc`):
    /// their own samples miss the sphere fitted to the other takes by more than
    /// [`crate::angles::TAKE_MAX_RMS_M`] RMS ([`crate::angles::TakeAgreement`]).
    TakesDisagree {
        /// `GH pivot` or `Oc`.
        fit: String,
        /// The disagreeing takes, each with its RMS about the other takes' sphere.
        takes: Vec<String>,
        /// Takes pooled.
        of: usize,
        /// The bound, m.
        max_rms_m: f64,
    },
    /// GH from the acromion-offset regression (Rab et al. 2002): an estimate from the
    /// acromion marker, not a measured or fitted centre.
    GhAcromion,
    /// The acromion regression's bi-acromial distance is the default: the other side's
    /// acromion marker is missing.
    BiacromialDefault {
        /// The distance assumed, m ([`crate::angles::DEFAULT_BIACROMIAL_M`]).
        assumed_m: f64,
    },
    // --- angles: segment substitutes, filling, scaling ---
    /// One elbow marker: the elbow centre is the marker moved medially by a fixed offset.
    SingleElbowMarker {
        /// The offset, m ([`crate::angles::PIG_ELBOW_OFFSET_M`]).
        offset_m: f64,
    },
    /// One wrist marker: W is that marker and there is no forearm frame.
    SingleWristMarker,
    /// Interior marker gaps were filled by interpolation (`--fill-gaps`).
    GapsFilled {
        /// The `--fill-gaps` limit, frames.
        max_frames: usize,
        /// Gaps filled.
        gaps: usize,
        /// Marker samples interpolated.
        samples: usize,
        /// Frames flagged `gap_filled`.
        frames: usize,
    },
    /// Scaling the kinematic model to the session failed, so θb3…θb7 are null.
    ModelScalingFailed {
        /// The core's error.
        reason: String,
    },
    /// A note of the reader on the input recording (units assumed, frames dropped, labels
    /// renamed, …: [`freexo_io::Recording::warnings`], listed in docs/convert.md), carried into
    /// the derived file.
    Source {
        /// The reader's message.
        message: String,
    },
    // --- train ---
    /// Training used a uniform stride over the samples (the `--max-samples` cap).
    TrainingSubsampled {
        /// Samples used.
        used: usize,
        /// Finite samples available.
        available: usize,
        /// The stride.
        stride: usize,
        /// The cap.
        cap: usize,
    },
    /// The grid search ran on fewer points than the toolbox's GridMLSSVR grid.
    ReducedGrid {
        /// Points searched.
        points: usize,
        /// Points of [`freexo_core::mlssvr::Grid::toolbox`].
        toolbox_points: usize,
    },
    /// The grid search's optimum lies on the edge of the grid in at least one
    /// hyper-parameter (an axis of ≥ 2 values): the cross-validation optimum may lie outside.
    GridEdge {
        /// The hyper-parameters at an edge, e.g. `γ = 2^15 (largest)`.
        edges: Vec<String>,
    },
    /// Grouped cross-validation was asked for but the training set is one trial: contiguous
    /// time blocks are the folds instead.
    CvTimeBlocks {
        /// Folds.
        folds: usize,
    },
    /// The toolbox's shuffled k-fold cross-validation (`--cv kfold`): neighbouring 60 Hz
    /// frames land in training and validation folds (CONVENTIONS: it picks an over-sharp
    /// kernel).
    CvShuffled {
        /// Folds.
        folds: usize,
    },
    // --- ik ---
    /// CTPPG-IK: the humerus angles left the model's training box in some ticks; the girdle
    /// target there is the controller's rhythm extension, not the model's prediction.
    IkRhythmExtension {
        /// Ticks outside the box.
        ticks: usize,
        /// Ticks run.
        total: usize,
        /// The box's lower corner [φpo, φaz], rad.
        lo_rad: [f64; 2],
        /// The box's upper corner [φpo, φaz], rad.
        hi_rad: [f64; 2],
    },
    /// J-IK: the measured humerus angles left the model's training box in some frames; the
    /// girdle targets there are the MLS-SVR's extrapolation.
    IkExtrapolation {
        /// Frames outside the box.
        frames: usize,
        /// Frames with humerus angles.
        total: usize,
        /// The box's lower corner [φpo, φaz], rad.
        lo_rad: [f64; 2],
        /// The box's upper corner [φpo, φaz], rad.
        hi_rad: [f64; 2],
    },
    // --- evaluate ---
    /// The trial's humerus angles left the MLS-SVR's training box (its support vectors'
    /// bounding box) in some frames: both models' predictions there are extrapolations.
    EvalExtrapolation {
        /// Frames outside the box.
        frames: usize,
        /// Frames with humerus angles.
        total: usize,
        /// The box's lower corner [φpo, φaz], rad.
        lo_rad: [f64; 2],
        /// The box's upper corner [φpo, φaz], rad.
        hi_rad: [f64; 2],
    },
    // --- ik (continued) ---
    /// A joint ended a solve on its position (or velocity) limit: the solution was clamped.
    IkJointLimits {
        /// `ctppg` or `jik`.
        solver: String,
        /// Solves with at least one joint on a limit.
        solves: usize,
        /// Solves run.
        total: usize,
        /// Per joint θ1…θ7, the solves that ended with it on a limit.
        per_joint: [usize; 7],
    },
    /// Solves that stopped without meeting the tolerances (stalled, iteration cap).
    IkNotConverged {
        /// `ctppg` or `jik`.
        solver: String,
        /// Solves that did not converge.
        solves: usize,
        /// Solves run.
        total: usize,
    },
    /// CTPPG-IK ticks that failed: the controller held its last solution (as the FMU holds
    /// its outputs) and the frame has no result.
    IkTicksFailed {
        /// Ticks that failed.
        ticks: usize,
        /// The first failure's message.
        first: String,
    },
    /// J-IK: frames with a wrist target but no girdle target: the humerus angles are missing
    /// there, or the model's prediction is not finite; no solution there.
    IkNoGirdleTarget {
        /// Frames with a wrist target and no girdle target.
        frames: usize,
        /// Frames with a wrist target.
        total: usize,
        /// Of `frames`, those whose humerus angles are missing.
        humerus_missing: usize,
    },
    /// Frames without a wrist target (gaps in θb and in the measured wrist): no solution.
    IkNoTarget {
        /// Frames without a target.
        frames: usize,
        /// Frames of the trial.
        total: usize,
    },
    /// The wrist target is the measured wrist pose, not FK(θb), on some frames (θb3…θb7
    /// missing there).
    IkTargetFromWrist {
        /// Frames whose target is the measured wrist.
        frames: usize,
        /// Frames of the trial.
        total: usize,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OcScFallback { reasons } => {
                write!(f, "Oc: sphere fit rejected ({}), SC used", reasons.join("; "))
            }
            Self::OcModelDefault { reasons } => write!(
                f,
                "Oc: sphere fit rejected ({}) and no SC marker: the kinematic model's default Oc used",
                reasons.join("; ")
            ),
            Self::GhThoraxPivot => f.write_str(
                "GH: thorax-frame pivot fit (no GH marker, scapula markers or acromion): a mean GH position, the girdle's own motion ignored",
            ),
            Self::GhPivotLowCoverage { coverage, min } => write!(
                f,
                "GH: pivot fit coverage {coverage:.3} < {min} (the elbow samples span a thin arc): GH poorly determined along the arc's normal; pool a range-of-motion trial into the session"
            ),
            Self::GhPivotImplausible {
                radius_m,
                rms_m,
                radius_range_m: (lo, hi),
                max_rms_m,
            } => {
                write!(
                    f,
                    "GH: pivot fit implausible (radius {:.0} mm, humerus length {:.0}–{:.0} mm; RMS {:.1} mm, at most {:.0} mm): the session's takes may disagree or a marker moved; GH is used as fitted",
                    radius_m * 1e3,
                    lo * 1e3,
                    hi * 1e3,
                    rms_m * 1e3,
                    max_rms_m * 1e3
                )
            }
            Self::TakesDisagree {
                fit,
                takes,
                of,
                max_rms_m,
            } => write!(
                f,
                "{fit}: {} of the {of} takes pooled into the session disagree with the others: {} (RMS about the sphere fitted to the other takes, at most {:.0} mm): a marker moved or the takes are not one placement; fit them as separate sessions (one folder each) or drop the take",
                takes.len(),
                takes.join(", "),
                max_rms_m * 1e3
            ),
            Self::GhAcromion => f.write_str(
                "GH: acromion-offset regression (Rab et al. 2002; no GH marker or scapula markers): an estimate, not a fitted centre",
            ),
            Self::BiacromialDefault { assumed_m } => write!(
                f,
                "GH: other-side acromion missing, bi-acromial distance {assumed_m} m assumed"
            ),
            Self::SingleElbowMarker { offset_m } => write!(
                f,
                "elbow: one elbow marker, E = EL moved {:.0} mm medially (Plug-in Gait-style substitute)",
                offset_m * 1e3
            ),
            Self::SingleWristMarker => f.write_str(
                "wrist: one wrist marker, W = RS and no forearm frame (θb7 and the wrist orientation are null)",
            ),
            Self::GapsFilled {
                max_frames,
                gaps,
                samples,
                frames,
            } => write!(
                f,
                "gaps filled: {} of ≤ {max_frames} frames, {} interpolated; {} flagged gap_filled",
                plural(*gaps, "gap", "gaps"),
                plural(*samples, "marker sample", "marker samples"),
                plural(*frames, "frame", "frames")
            ),
            Self::ModelScalingFailed { reason } => {
                write!(f, "model scaling failed, θb3…θb7 null: {reason}")
            }
            Self::Source { message } => write!(f, "source: {message}"),
            Self::TrainingSubsampled {
                used,
                available,
                stride,
                cap,
            } => write!(
                f,
                "training: subsampled to {used} of {available} samples (stride {stride}, --max-samples {cap})"
            ),
            Self::ReducedGrid {
                points,
                toolbox_points,
            } => write!(
                f,
                "training: reduced grid of {points} points (the toolbox grid has {toolbox_points})"
            ),
            Self::GridEdge { edges } => write!(
                f,
                "training: grid optimum on the grid's edge ({}): the cross-validation optimum may lie outside the grid",
                edges.join(", ")
            ),
            Self::CvTimeBlocks { folds } => write!(
                f,
                "training: grouped cross-validation with one trial: {folds} contiguous time blocks are the folds"
            ),
            Self::CvShuffled { folds } => write!(
                f,
                "training: shuffled {folds}-fold cross-validation (--cv kfold): neighbouring frames leak between folds"
            ),
            Self::IkRhythmExtension {
                ticks,
                total,
                lo_rad,
                hi_rad,
            } => write!(
                f,
                "IK ctppg: humerus outside the model's training box (φpo {:.3}–{:.3}, φaz {:.3}–{:.3} rad) in {ticks} of {total} ticks: girdle target from the rhythm extension there",
                lo_rad[0], hi_rad[0], lo_rad[1], hi_rad[1]
            ),
            Self::IkExtrapolation {
                frames,
                total,
                lo_rad,
                hi_rad,
            } => write!(
                f,
                "IK jik: humerus outside the model's training box (φpo {:.3}–{:.3}, φaz {:.3}–{:.3} rad) in {frames} of {total} frames: girdle targets extrapolated by the MLS-SVR there",
                lo_rad[0], hi_rad[0], lo_rad[1], hi_rad[1]
            ),
            Self::EvalExtrapolation {
                frames,
                total,
                lo_rad,
                hi_rad,
            } => write!(
                f,
                "evaluate: humerus outside the model's training box (φpo {:.3}–{:.3}, φaz {:.3}–{:.3} rad) in {frames} of {total} frames: both models' predictions extrapolated there",
                lo_rad[0], hi_rad[0], lo_rad[1], hi_rad[1]
            ),
            Self::IkJointLimits {
                solver,
                solves,
                total,
                per_joint,
            } => {
                let joints: Vec<String> = per_joint
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| **n > 0)
                    .map(|(j, n)| format!("θ{} {n}", j + 1))
                    .collect();
                write!(
                    f,
                    "IK {solver}: a joint ended on its limit in {solves} of {total} solves ({}): solution clamped",
                    joints.join(", ")
                )
            }
            Self::IkNotConverged {
                solver,
                solves,
                total,
            } => write!(
                f,
                "IK {solver}: {solves} of {total} solves stopped without meeting the tolerances (stalled or iteration cap)"
            ),
            Self::IkTicksFailed { ticks, first } => write!(
                f,
                "IK ctppg: {} failed and held the last solution (first: {first})",
                plural(*ticks, "tick", "ticks")
            ),
            Self::IkNoGirdleTarget {
                frames,
                total,
                humerus_missing,
            } => write!(
                f,
                "IK jik: no girdle target on {frames} of {total} frames with a wrist target (humerus angles missing on {humerus_missing}, prediction not finite on {}): no solution there",
                frames - humerus_missing
            ),
            Self::IkNoTarget { frames, total } => write!(
                f,
                "IK: {frames} of {total} frames have no wrist target (gaps): no solution there"
            ),
            Self::IkTargetFromWrist { frames, total } => write!(
                f,
                "IK: wrist target from the measured wrist on {frames} of {total} frames (θb3…θb7 missing there)"
            ),
        }
    }
}

impl Warning {
    /// The warning an `Oc` estimate carries: the SC fallback or the model's default after a
    /// rejected fit; `None` for an accepted fit or a user-given Oc.
    pub fn from_oc(oc: &OcEstimate) -> Option<Warning> {
        let reasons = oc.warnings.clone();
        match oc.source {
            OcSource::ScFallback => Some(Warning::OcScFallback { reasons }),
            OcSource::ModelDefault => Some(Warning::OcModelDefault { reasons }),
            _ => None,
        }
    }
}

/// Appends `w`'s message to `list` unless it is there already (one message per kind and
/// numbers, whatever the number of paths that found it).
pub fn push(list: &mut Vec<String>, w: Warning) {
    let s = w.to_string();
    if !list.contains(&s) {
        list.push(s);
    }
}

/// A file's warnings as its status line and summary show them (defined beside the batch
/// engine that prints them: [`freexo_io::batch::warnings_summary`]).
pub use freexo_io::batch::warnings_summary as summary;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_carry_their_tag_and_numbers() {
        let w = Warning::OcScFallback {
            reasons: vec!["coverage 0.0002 < 0.0100".into()],
        };
        assert_eq!(
            w.to_string(),
            "Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used"
        );
        assert_eq!(
            summary(&[w.to_string()]),
            "1 warning: Oc: sphere fit rejected (coverage 0.0002 < 0.0100), SC used"
        );
        assert_eq!(summary(&["a".into(), "b".into()]), "2 warnings: a; b");
        assert_eq!(summary(&[]), "");
        let j = Warning::IkJointLimits {
            solver: "ctppg".into(),
            solves: 3,
            total: 10,
            per_joint: [2, 0, 0, 1, 0, 0, 0],
        };
        assert!(j.to_string().contains("(θ1 2, θ4 1)"), "{j}");
        let mut list = Vec::new();
        push(&mut list, Warning::GhThoraxPivot);
        push(&mut list, Warning::GhThoraxPivot);
        assert_eq!(list.len(), 1);
    }
}
