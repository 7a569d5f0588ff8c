//! The in-memory form of one motion-capture trial, shared by every reader and writer.
//!
//! Whatever the source format, a [`Recording`] holds positions in **metres** in the source's
//! lab frame (Z up for C3D/Nexus/TRC; Motive's Y-up data are turned to Z-up by its reader),
//! times in **seconds**, and a missing sample as NaN coordinates (never zeros). Rigid-body
//! poses (Motive exports), when the source has any, sit beside the markers in
//! [`RigidBodies`], on the same frames and in the same lab frame.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The format a recording was read from, detected by content sniffing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SourceFormat {
    /// C3D binary file (any processor type, int or float storage).
    C3d,
    /// Vicon Nexus CSV export (Trajectories section).
    NexusCsv,
    /// OpenSim / Motion Analysis TRC text file.
    Trc,
    /// OptiTrack Motive CSV export.
    MotiveCsv,
    /// Qualisys Track Manager TSV export.
    QualisysTsv,
    /// Produced in memory by `freexo synth`.
    Synthetic,
}

/// One event (foot strike, motion start, …) of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Event label, e.g. `"Foot Strike"` or `"RHS"`.
    pub label: String,
    /// Context, e.g. `"Left"`; empty when the source has none.
    pub context: String,
    /// Time from the start of the recording's clock, seconds (C3D: 60·minutes + seconds).
    pub time_s: f64,
}

/// Analog channels sampled at their own rate (force plates, EMG).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Analog {
    /// Analog sample rate, Hz.
    pub rate_hz: f64,
    /// Channel labels, in storage order.
    pub labels: Vec<String>,
    /// Channel units as stated by the source (e.g. `"N"`, `"V"`), one per channel.
    pub units: Vec<String>,
    /// Scaled values, row-major: `samples[s * labels.len() + c]`, in the channel's unit.
    pub samples: Vec<f64>,
}

impl Analog {
    /// Number of samples per channel.
    pub fn n_samples(&self) -> usize {
        self.samples
            .len()
            .checked_div(self.labels.len())
            .unwrap_or(0)
    }
}

/// The pose of one rigid body at one frame, in the recording's lab frame (Z up); NaN marks
/// a missing part (the body was not tracked, or the source has no such value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyPose {
    /// Orientation as a unit quaternion `[w, x, y, z]` (scalar first) rotating body-frame
    /// vectors into the lab frame: `p_lab = R(q) · p_body + position_m`.
    pub q_wxyz: [f64; 4],
    /// Position of the body's origin (its pivot), metres, lab frame.
    pub position_m: [f64; 3],
    /// Mean distance between the body's measured markers and their solved positions, metres
    /// (Motive's "Mean Marker Error" / "Error Per Marker").
    pub mean_error_m: f64,
}

impl BodyPose {
    /// A pose with every value missing.
    pub const MISSING: BodyPose = BodyPose {
        q_wxyz: [f64::NAN; 4],
        position_m: [f64::NAN; 3],
        mean_error_m: f64::NAN,
    };
}

/// Rigid-body poses of a recording, on the same frames as its markers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidBodies {
    /// Body names in storage order (unique: [`Recording::make_labels_unique`]).
    pub names: Vec<String>,
    /// Poses, frame-major: `poses[f * names.len() + b]`, `n_frames × names.len()` of them.
    pub poses: Vec<BodyPose>,
}

impl RigidBodies {
    /// Number of bodies.
    pub fn n_bodies(&self) -> usize {
        self.names.len()
    }

    /// Pose of body `b` at frame index `f` (0-based).
    ///
    /// Precondition: `f < n_frames` and `b < n_bodies()` (panics otherwise).
    pub fn pose(&self, f: usize, b: usize) -> BodyPose {
        self.poses[f * self.names.len() + b]
    }
}

/// The label given to an unnamed trajectory at position `index` (0-based, storage order):
/// `*index`, the name Vicon gives unlabelled points. The C3D reader (empty or missing
/// `POINT:LABELS` entries) and the QTM reader (empty `MARKER_NAMES` entries) both use it.
pub fn unnamed_label(index: usize) -> String {
    format!("*{index}")
}

/// One trial's marker trajectories, in metres and seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// Detected source format.
    pub format: SourceFormat,
    /// Point (marker) sample rate, Hz; > 0.
    pub rate_hz: f64,
    /// The source's own number of the first frame (C3D header's first frame; TRC's first
    /// `Frame#`). `time_s = (frame − first_frame) / rate_hz`.
    pub first_frame: u32,
    /// The unit the source stored lengths in (`"mm"`, `"m"`, …) before conversion to metres.
    pub original_units: String,
    /// Subject name (C3D `SUBJECTS:NAMES` or the label prefix before `:`), when known.
    pub subject: Option<String>,
    /// Trial name (usually the file stem), when known.
    pub trial: Option<String>,
    /// Marker labels in storage order, without subject prefixes.
    pub labels: Vec<String>,
    /// Number of frames.
    pub n_frames: usize,
    /// Positions, metres, row-major: `positions_m[f * labels.len() + m]`; NaN = missing.
    pub positions_m: Vec<[f64; 3]>,
    /// Residuals (source units, usually mm), same indexing as `positions_m`; NaN where the
    /// sample is missing or the source has no residual. `None` when the format has none.
    pub residuals: Option<Vec<f32>>,
    /// Analog channels, when the source has any.
    pub analog: Option<Analog>,
    /// Rigid-body poses on the marker frames, when the source has any (Motive CSV).
    #[serde(default)]
    pub rigid_bodies: Option<RigidBodies>,
    /// Events of the trial.
    pub events: Vec<Event>,
    /// Non-fatal problems met while reading (e.g. "POINT:UNITS missing, assumed mm").
    pub warnings: Vec<String>,
    /// Format-specific metadata worth keeping (manufacturer, software, …).
    pub extra: BTreeMap<String, String>,
}

impl Recording {
    /// Number of markers.
    pub fn n_markers(&self) -> usize {
        self.labels.len()
    }

    /// Index of a marker by exact label.
    pub fn marker_index(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    /// Position of marker `m` at frame index `f` (0-based), metres; `None` when missing.
    ///
    /// Precondition: `f < n_frames` and `m < n_markers()` (panics otherwise).
    pub fn position(&self, f: usize, m: usize) -> Option<[f64; 3]> {
        let p = self.positions_m[f * self.labels.len() + m];
        p.iter().all(|c| c.is_finite()).then_some(p)
    }

    /// Time of frame index `f` (0-based) in seconds, starting at 0.
    pub fn time_s(&self, f: usize) -> f64 {
        f as f64 / self.rate_hz
    }

    /// The source frame number of frame index `f` (0-based).
    pub fn frame_number(&self, f: usize) -> u32 {
        self.first_frame + f as u32
    }
}

/// Suffix separator of a renamed duplicate label: the second `RKNE` becomes `RKNE~2`.
pub const DUPLICATE_SUFFIX: char = '~';

/// A label the reader renamed because an earlier marker of the same recording already had it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LabelRename {
    /// Position of the marker in storage order (0-based).
    pub index: usize,
    /// The label as the source stored it.
    pub from: String,
    /// The unique label it was given.
    pub to: String,
}

/// Makes `labels` unique in place, the one rule every reader applies (markers and rigid
/// bodies alike): the first occurrence keeps its label; the k-th later one (k = 2, 3, …)
/// becomes `label~k`, skipping any suffix that is itself a label of the list. Deterministic:
/// the result depends only on the list. Returns the renames in storage order (empty when
/// the labels were already unique).
pub fn make_unique(labels: &mut [String]) -> Vec<LabelRename> {
    use std::collections::{HashMap, HashSet};
    let mut taken: HashSet<String> = labels.iter().cloned().collect();
    if taken.len() == labels.len() {
        return Vec::new();
    }
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut renames = Vec::new();
    for (index, label) in labels.iter_mut().enumerate() {
        let count = seen.entry(label.clone()).or_insert(0);
        *count += 1;
        if *count == 1 {
            continue;
        }
        let mut k = *count;
        let unique = loop {
            let candidate = format!("{label}{DUPLICATE_SUFFIX}{k}");
            if !taken.contains(&candidate) {
                break candidate;
            }
            k += 1;
        };
        *count = k;
        taken.insert(unique.clone());
        renames.push(LabelRename {
            index,
            from: std::mem::replace(label, unique.clone()),
            to: unique,
        });
    }
    renames
}

impl Recording {
    /// Applies [`make_unique`] to the marker labels. When anything was renamed, the source's
    /// label list goes to `extra["source_labels"]` and the renames to `extra["label_renames"]`
    /// (both JSON), with one warning per renamed label. Every reader's output passes through
    /// here ([`crate::sniff::parse_bytes_with`]), so `(frame, marker)` is a key of every table.
    ///
    /// Rigid-body names get the same rule (bodies among themselves), recorded under
    /// `extra["source_body_names"]` and `extra["body_renames"]`.
    pub fn make_labels_unique(&mut self) {
        self.unique_names(Names::Markers);
        self.unique_names(Names::Bodies);
    }

    /// [`make_unique`] on one list of names, with its warnings and `extra` entries.
    fn unique_names(&mut self, which: Names) {
        let (list, what, noun, source_key, renames_key) = match which {
            Names::Markers => (
                &mut self.labels,
                "marker label",
                "marker",
                "source_labels",
                "label_renames",
            ),
            Names::Bodies => match self.rigid_bodies.as_mut() {
                Some(b) => (
                    &mut b.names,
                    "rigid-body name",
                    "body",
                    "source_body_names",
                    "body_renames",
                ),
                None => return,
            },
        };
        let source = list.clone();
        let renames = make_unique(list);
        if renames.is_empty() {
            return;
        }
        for r in &renames {
            self.warnings.push(format!(
                "{what} `{}` repeats an earlier {noun}'s; {noun} {} renamed `{}`",
                r.from,
                r.index + 1,
                r.to
            ));
        }
        self.extra.insert(
            source_key.into(),
            serde_json::to_string(&source).expect("strings serialise"),
        );
        self.extra.insert(
            renames_key.into(),
            serde_json::to_string(&renames).expect("strings serialise"),
        );
    }
}

impl Recording {
    /// The renames [`Recording::make_labels_unique`] recorded in `extra["label_renames"]`
    /// (empty when no label was renamed or the entry does not parse).
    pub fn label_renames(&self) -> Vec<LabelRename> {
        self.extra
            .get("label_renames")
            .and_then(|s| serde_json::from_str(s).ok())
            .unwrap_or_default()
    }

    /// The points (0-based storage index, current label) that the source stored under
    /// `label` when it stored more than one: the first keeps `label`, the others carry the
    /// `label~k` names given by [`make_unique`]. Empty when `label` names at most one point
    /// of the source, so a role mapped to `label` is unambiguous exactly when this is empty.
    pub fn duplicated_points(&self, label: &str) -> Vec<(usize, String)> {
        let renamed: Vec<(usize, String)> = self
            .label_renames()
            .into_iter()
            .filter(|r| r.from == label)
            .map(|r| (r.index, r.to))
            .collect();
        if renamed.is_empty() {
            return renamed;
        }
        let first = self.marker_index(label).map(|i| (i, label.to_string()));
        first.into_iter().chain(renamed).collect()
    }

    /// [`Error::AmbiguousMarker`](crate::Error::AmbiguousMarker) when the marker `label`
    /// that `role` resolved to was duplicated in the source ([`Self::duplicated_points`]);
    /// `path` names the file.
    pub fn check_unambiguous(
        &self,
        role: &str,
        label: &str,
        path: &std::path::Path,
    ) -> crate::Result<()> {
        let points = self.duplicated_points(label);
        if points.is_empty() {
            return Ok(());
        }
        Err(crate::Error::AmbiguousMarker {
            path: path.to_path_buf(),
            role: role.into(),
            label: label.into(),
            points: points
                .iter()
                .map(|(i, l)| format!("marker {} (`{l}`)", i + 1))
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// Which name list [`Recording::unique_names`] works on.
#[derive(Clone, Copy)]
enum Names {
    Markers,
    Bodies,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn duplicates_get_deterministic_suffixes() {
        let mut l = strings(&["RKNE", "RANK", "RKNE", "RKNE~2", "RKNE", "100000", "100000"]);
        let r = make_unique(&mut l);
        assert_eq!(
            l,
            strings(&[
                "RKNE", "RANK", "RKNE~3", "RKNE~2", "RKNE~4", "100000", "100000~2"
            ])
        );
        assert_eq!(r.len(), 3);
        assert_eq!((r[0].index, r[0].from.as_str()), (2, "RKNE"));
        let set: std::collections::HashSet<_> = l.iter().collect();
        assert_eq!(set.len(), l.len(), "all labels unique");
    }

    #[test]
    fn unique_labels_are_untouched() {
        let mut l = strings(&["A", "B"]);
        assert!(make_unique(&mut l).is_empty());
        assert_eq!(l, strings(&["A", "B"]));
    }
}
