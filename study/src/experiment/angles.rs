//! Reading `freexo angles` output (one trial per file): `frame`, `time_s`, `phi_po`, `phi_az`,
//! `phi_ed`, `phi_pr` (rad), and when present `theta_b1`…`theta_b7` (rad) and the wrist target
//! pose `wrist_x_m`…`wrist_z_m` (m), `wrist_qw`…`wrist_qz` (unit quaternion), thorax frame.

use super::io::Table;
use crate::{Error, Result};
use freexo_io::schema;
use std::path::{Path, PathBuf};

pub use crate::motion_map::MOTIONS;

/// One trial's angles (NaN = missing sample).
#[derive(Debug, Clone, PartialEq)]
pub struct AnglesTrial {
    /// The file read.
    pub path: PathBuf,
    /// Trial name (file stem without `.angles`).
    pub trial: String,
    /// Motion name (see [`motion_of`]).
    pub motion: String,
    /// Source frame numbers.
    pub frame: Vec<i64>,
    /// Time from the trial start, s.
    pub time_s: Vec<f64>,
    /// Humerus angles [φpo, φaz] per frame, rad.
    pub humerus: Vec<[f64; 2]>,
    /// Girdle angles [φed, φpr] per frame, rad.
    pub girdle: Vec<[f64; 2]>,
    /// Baseline joint angles θb1…θb7 per frame, rad, when the file has them.
    pub theta_b: Option<Vec<[f64; 7]>>,
    /// Wrist target position (m) and orientation quaternion [w, x, y, z] per frame.
    pub wrist: Option<Vec<([f64; 3], [f64; 4])>>,
}

/// The motion of a trial: a `motion` column or a `motion` / `freexo.motion` metadata key when
/// present, else the `motion` of the angles metadata (`freexo angles --motion-map`), else
/// `calibration` or the first of [`MOTIONS`] found in the file stem (also `drink`/`reach` →
/// reach_to_mouth, `clean` → clean_table, `head` → touch_head, `cycl` → arm_cycling), else the
/// stem itself.
pub fn motion_of(t: &Table, stem: &str) -> String {
    if let Ok(v) = t.strings("motion")
        && let Some(m) = v.into_iter().find(|m| !m.is_empty())
    {
        return m;
    }
    for key in ["motion", "freexo.motion"] {
        if let Some(m) = t.metadata(key) {
            return m.to_string();
        }
    }
    // `freexo angles --motion-map` records the motion in the angles metadata
    if let Some(json) = t.metadata(schema::ANGLES_METADATA_KEY)
        && let Ok(v) = serde_json::from_str::<serde_json::Value>(json)
        && let Some(m) = v.get("motion").and_then(|m| m.as_str())
    {
        return m.to_string();
    }
    motion_from_name(stem)
}

/// The motion named in a file stem (see [`motion_of`]).
pub fn motion_from_name(stem: &str) -> String {
    let s = stem.to_ascii_lowercase();
    if s.contains("calibration") {
        return "calibration".into();
    }
    if let Some(m) = MOTIONS.iter().find(|m| s.contains(*m)) {
        return m.to_string();
    }
    let alias = [
        ("drink", "reach_to_mouth"),
        ("mouth", "reach_to_mouth"),
        ("reach", "reach_to_mouth"),
        ("clean", "clean_table"),
        ("head", "touch_head"),
        ("cycl", "arm_cycling"),
    ];
    alias
        .iter()
        .find(|(a, _)| s.contains(a))
        .map_or_else(|| stem.to_string(), |(_, m)| m.to_string())
}

/// The trial name of a path: the file stem without `.angles` / `.predictions` / `.ik`.
pub fn trial_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for suffix in [".angles", ".predictions", ".ik", ".markers"] {
        if let Some(s) = stem.strip_suffix(suffix) {
            return s.to_string();
        }
    }
    stem
}

impl AnglesTrial {
    /// Reads an angles Parquet file. Errors name the file and the missing column; a trial
    /// without rows is an error.
    pub fn read(path: &Path) -> Result<AnglesTrial> {
        let t = Table::read(path)?;
        Self::from_table(&t)
    }

    /// Builds from an angles table in memory (one batch, e.g. [`crate::angles::AnglesTable::to_arrow`]'s,
    /// or the concatenation of a table's batches). The trial is named as `freexo angles`
    /// names its file: `<stem>.angles.parquet` beside the source recorded in the
    /// [`schema::ANGLES_METADATA_KEY`] metadata (`table.angles.parquet` without it).
    pub fn from_batch(batch: arrow_array::RecordBatch) -> Result<AnglesTrial> {
        let source = batch
            .schema_ref()
            .metadata()
            .get(schema::ANGLES_METADATA_KEY)
            .and_then(|j| serde_json::from_str::<serde_json::Value>(j).ok())
            .and_then(|v| v.get("source")?.as_str().map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from("table"));
        let stem = crate::angles::inputs::output_stem(&source);
        let path = source.with_file_name(format!("{stem}.angles.parquet"));
        Self::from_table(&Table {
            path,
            schema: batch.schema(),
            batch,
        })
    }

    /// Builds from a read table.
    pub fn from_table(t: &Table) -> Result<AnglesTrial> {
        let path = &t.path;
        if t.n_rows() == 0 {
            return Err(Error::Malformed {
                path: path.clone(),
                field: "rows".into(),
                value: "0".into(),
                reason: "the trial has no frames".into(),
            });
        }
        let trial = trial_name(path);
        let motion = motion_of(t, &trial);
        let zip2 = |a: Vec<f64>, b: Vec<f64>| a.into_iter().zip(b).map(|(a, b)| [a, b]).collect();
        let humerus = zip2(t.f64("phi_po")?, t.f64("phi_az")?);
        let girdle = zip2(t.f64("phi_ed")?, t.f64("phi_pr")?);
        let theta_b = if t.has("theta_b1") {
            let cols: Vec<Vec<f64>> = schema::ANGLE_COLUMNS[4..]
                .iter()
                .map(|c| t.f64(c))
                .collect::<Result<_>>()?;
            Some(
                (0..t.n_rows())
                    .map(|i| std::array::from_fn(|k| cols[k][i]))
                    .collect(),
            )
        } else {
            None
        };
        let wrist = if t.has("wrist_x_m") {
            let w: Vec<Vec<f64>> = schema::WRIST_COLUMNS
                .iter()
                .map(|c| t.f64(c))
                .collect::<Result<_>>()?;
            Some(
                (0..t.n_rows())
                    .map(|i| {
                        (
                            std::array::from_fn(|k| w[k][i]),
                            std::array::from_fn(|k| w[3 + k][i]),
                        )
                    })
                    .collect(),
            )
        } else {
            None
        };
        Ok(AnglesTrial {
            path: path.clone(),
            trial,
            motion,
            frame: t.i64("frame")?,
            time_s: t.f64("time_s")?,
            humerus,
            girdle,
            theta_b,
            wrist,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frame.len()
    }

    /// Whether the trial has no frames.
    pub fn is_empty(&self) -> bool {
        self.frame.is_empty()
    }

    /// Sample rate from the median frame interval, Hz (60 when it cannot be told).
    pub fn rate_hz(&self) -> f64 {
        let mut d: Vec<f64> = self
            .time_s
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| d.is_finite() && *d > 0.0)
            .collect();
        if d.is_empty() {
            return 60.0;
        }
        d.sort_by(f64::total_cmp);
        1.0 / d[d.len() / 2]
    }
}

// Defined here, not in `motion_map`, which stays below the experiment's types.
impl crate::motion_map::MotionMap {
    /// Sets the motion of each trial a pattern matches; returns the names of the trials no
    /// pattern matched (they keep the motion they had).
    pub fn apply(&self, trials: &mut [AnglesTrial]) -> Vec<String> {
        let mut unmatched = Vec::new();
        for t in trials {
            match self.motion_for(&t.trial) {
                Some(m) => t.motion = m.to_string(),
                None => unmatched.push(t.trial.clone()),
            }
        }
        unmatched
    }
}
