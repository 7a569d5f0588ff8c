//! `freexo tracking`: how closely a closed-loop run's exoskeleton follows its targets, and the
//! tracking-error figure (docs/closed-loop.md).
//!
//! A run is the CSV that `scripts/closed_loop.py simulate -o RUN.csv` writes, one row per 1 ms
//! communication point `t`: `time` (s), the wrist target `target_px … target_qz` (m, unit
//! quaternion, thorax frame), the plant's `measured_theta_1 … 7` (rad) and the controller's
//! girdle targets `phi_ed`, `phi_pr` (rad), all as they stand at `t`. Per row:
//!
//! - the **wrist position error** `|p_target − p(FK(measured θ))|` (m) and the **wrist
//!   orientation error** `|rotation vector of R_target · R(FK(measured θ))ᵀ|` (rad), with the
//!   kinematic model's forward kinematics ([`freexo_core::kinematics`]): where the hand is
//!   against where it should be now, so every delay of the loop is in it;
//! - the **girdle error** `max(|φed − measured θ1|, |φpr − measured θ2|)` (rad): the girdle
//!   joints against the controller's predicted rhythm.

use crate::report::{Figure, Panel, Rgb, Series, colors};
use crate::{Error, Result};
use freexo_core::KinematicModel;
use freexo_core::kinematics::{Data, forward_kinematics, orientation_error};
use freexo_study::experiment::tables::TextTable;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The columns a run must have.
const TARGET: [&str; 7] = freexo_core::controller::TARGET_COLUMNS;
const MEASURED: [&str; 7] = [
    "measured_theta_1",
    "measured_theta_2",
    "measured_theta_3",
    "measured_theta_4",
    "measured_theta_5",
    "measured_theta_6",
    "measured_theta_7",
];
const GIRDLE: [&str; 2] = ["phi_ed", "phi_pr"];

/// The per-row tracking errors of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRun {
    /// The run's name (the file stem).
    pub name: String,
    /// The file read.
    pub path: PathBuf,
    /// Communication points, s.
    pub time_s: Vec<f64>,
    /// Wrist position error of FK(measured θ) against the target, m.
    pub position_error_m: Vec<f64>,
    /// Wrist orientation error of FK(measured θ) against the target, rad.
    pub orientation_error_rad: Vec<f64>,
    /// `max(|φed − measured θ1|, |φpr − measured θ2|)`, rad.
    pub girdle_error_rad: Vec<f64>,
}

/// Max, 99th percentile and RMS of one error series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Largest value.
    pub max: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// Root mean square.
    pub rms: f64,
}

impl Stats {
    fn of(v: &[f64]) -> Stats {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len().max(1);
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n) - 1;
        Stats {
            max: s.last().copied().unwrap_or(f64::NAN),
            p99: s.get(rank).copied().unwrap_or(f64::NAN),
            rms: (s.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt(),
        }
    }
}

/// One run's summary over its rows after the first (`tracking.json` holds one per run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingSummary {
    /// The run's name.
    pub run: String,
    /// The file read.
    pub file: String,
    /// Rows summarised (all but the first).
    pub rows: usize,
    /// Time span `[first, last]` of those rows, s.
    pub time_s: [f64; 2],
    /// Wrist position error, m.
    pub position_error_m: Stats,
    /// Wrist orientation error, rad.
    pub orientation_error_rad: Stats,
    /// Girdle error, rad.
    pub girdle_error_rad: Stats,
}

impl TrackingRun {
    /// Reads a run CSV (header row, comma-separated numbers) and computes its errors with
    /// `model`'s forward kinematics.
    ///
    /// # Errors
    /// The file cannot be read, a column is missing, a value is not a number, a row is short,
    /// or a target quaternion is not unit within 1e-3: each error names the file, the line
    /// and the column.
    pub fn read(path: &Path, model: &KinematicModel) -> Result<TrackingRun> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let bad = |field: String, value: String, reason: &str| Error::Malformed {
            path: path.to_path_buf(),
            field,
            value,
            reason: reason.into(),
        };
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .collect();
        let col = |name: &str| {
            header.iter().position(|h| *h == name).ok_or_else(|| {
                bad(
                    format!("column {name}"),
                    format!("header {header:?}"),
                    "missing (write the run with `scripts/closed_loop.py simulate -o`)",
                )
            })
        };
        let time = col("time")?;
        let target: Vec<usize> = TARGET.iter().map(|n| col(n)).collect::<Result<_>>()?;
        let measured: Vec<usize> = MEASURED.iter().map(|n| col(n)).collect::<Result<_>>()?;
        let girdle: Vec<usize> = GIRDLE.iter().map(|n| col(n)).collect::<Result<_>>()?;
        let mut data = Data::new(model);
        let mut run = TrackingRun {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            path: path.to_path_buf(),
            time_s: Vec::new(),
            position_error_m: Vec::new(),
            orientation_error_rad: Vec::new(),
            girdle_error_rad: Vec::new(),
        };
        for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let line_no = i + 2;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |c: usize| -> Result<f64> {
                let cell = cells.get(c).ok_or_else(|| {
                    bad(
                        format!("line {line_no}"),
                        format!("{} cells", cells.len()),
                        &format!("the header has {}", header.len()),
                    )
                })?;
                cell.parse::<f64>().map_err(|_| {
                    bad(
                        format!("line {line_no}, column {}", header[c]),
                        format!("{cell:?}"),
                        "not a number",
                    )
                })
            };
            let t: Vec<f64> = target.iter().map(|&c| num(c)).collect::<Result<_>>()?;
            let q: Vec<f64> = measured.iter().map(|&c| num(c)).collect::<Result<_>>()?;
            let g: Vec<f64> = girdle.iter().map(|&c| num(c)).collect::<Result<_>>()?;
            let quat = Quaternion::new(t[3], t[4], t[5], t[6]);
            if (quat.norm() - 1.0).abs() > 1e-3 || !quat.norm().is_finite() {
                return Err(bad(
                    format!("line {line_no}, columns target_qw..target_qz"),
                    format!("{:?}", &t[3..]),
                    "not a unit quaternion within 1e-3",
                ));
            }
            let theta = freexo_core::Joints::from_column_slice(&q);
            forward_kinematics(model, &mut data, &theta);
            let pose = data.wrist_pose();
            let target_p = Vector3::new(t[0], t[1], t[2]);
            let target_r = UnitQuaternion::from_quaternion(quat).to_rotation_matrix();
            run.time_s.push(num(time)?);
            run.position_error_m
                .push((target_p - pose.translation.vector).norm());
            run.orientation_error_rad
                .push(orientation_error(&target_r, &pose.rotation.to_rotation_matrix()).norm());
            run.girdle_error_rad
                .push((g[0] - q[0]).abs().max((g[1] - q[1]).abs()));
        }
        if run.time_s.is_empty() {
            return Err(bad("rows".into(), "0".into(), "the run has no data row"));
        }
        Ok(run)
    }

    /// The per-row errors as CSV: `time,position_error_m,orientation_error_rad,girdle_error_rad`.
    pub fn rows_csv(&self) -> String {
        let mut s = String::from("time,position_error_m,orientation_error_rad,girdle_error_rad\n");
        for i in 0..self.time_s.len() {
            s.push_str(&format!(
                "{:?},{:?},{:?},{:?}\n",
                self.time_s[i],
                self.position_error_m[i],
                self.orientation_error_rad[i],
                self.girdle_error_rad[i]
            ));
        }
        s
    }

    /// Index of the first tracked row: 1 (the first row is the state before any command, the
    /// plant's initial pose), or 0 for a one-row run.
    fn first_tracked(&self) -> usize {
        usize::from(self.time_s.len() > 1)
    }

    /// The run's summary over its tracked rows (all but the first).
    pub fn summary(&self) -> TrackingSummary {
        let from = self.first_tracked();
        TrackingSummary {
            run: self.name.clone(),
            file: self.path.display().to_string(),
            rows: self.time_s.len() - from,
            time_s: [
                self.time_s[from],
                self.time_s.last().copied().unwrap_or(f64::NAN),
            ],
            position_error_m: Stats::of(&self.position_error_m[from..]),
            orientation_error_rad: Stats::of(&self.orientation_error_rad[from..]),
            girdle_error_rad: Stats::of(&self.girdle_error_rad[from..]),
        }
    }
}

/// The summaries as a table (mm and mrad, 3 decimals): the terminal's and `tracking.md`.
pub fn table(summaries: &[TrackingSummary]) -> TextTable {
    let milli = |x: f64| format!("{:.3}", 1e3 * x);
    TextTable {
        caption: "Closed-loop tracking: FK(measured θ) against the wrist target, girdle joints \
                  against the predicted rhythm"
            .into(),
        headers: [
            "run",
            "rows",
            "wrist position max (mm)",
            "p99 (mm)",
            "RMS (mm)",
            "wrist orientation max (mrad)",
            "p99 (mrad)",
            "girdle max (mrad)",
            "p99 (mrad)",
        ]
        .map(String::from)
        .to_vec(),
        rows: summaries
            .iter()
            .map(|s| {
                vec![
                    s.run.clone(),
                    s.rows.to_string(),
                    milli(s.position_error_m.max),
                    milli(s.position_error_m.p99),
                    milli(s.position_error_m.rms),
                    milli(s.orientation_error_rad.max),
                    milli(s.orientation_error_rad.p99),
                    milli(s.girdle_error_rad.max),
                    milli(s.girdle_error_rad.p99),
                ]
            })
            .collect(),
    }
}

const PALETTE: [Rgb; 6] = [
    colors::DARK_BLUE,
    colors::ORANGE,
    colors::RED,
    colors::GREEN,
    colors::SKY_BLUE,
    colors::GREY,
];

/// The tracking-error figure: wrist position error (mm), wrist orientation error (mrad) and
/// girdle error (mrad) over time, one line per run, its tracked rows (all but the first).
pub fn figure(runs: &[TrackingRun], name: &str) -> Figure {
    let panel =
        |title: &str, y_label: &str, pick: &dyn Fn(&TrackingRun) -> Vec<f64>| Panel::Lines {
            title: title.into(),
            x_label: "time (s)".into(),
            y_label: y_label.into(),
            series: runs
                .iter()
                .enumerate()
                .map(|(i, r)| Series {
                    label: r.name.clone(),
                    color: PALETTE[i % PALETTE.len()],
                    dashed: i >= PALETTE.len(),
                    x: r.time_s[r.first_tracked()..].to_vec(),
                    y: pick(r)[r.first_tracked()..].to_vec(),
                })
                .collect(),
        };
    let scaled = |v: &[f64]| v.iter().map(|x| 1e3 * x).collect::<Vec<f64>>();
    let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    Figure {
        name: name.into(),
        title: "Closed loop: tracking error of the measured joint angles".into(),
        caption: format!(
            "Wrist position and orientation error of FK(measured θ) against the wrist target, \
             and the girdle joints against the predicted rhythm, over time: {}.",
            names.join(", ")
        ),
        grid: (3, 1),
        size: (1100, 900),
        panels: vec![
            panel("wrist position error", "|Δp| (mm)", &|r| {
                scaled(&r.position_error_m)
            }),
            panel("wrist orientation error", "|Δφ| (mrad)", &|r| {
                scaled(&r.orientation_error_rad)
            }),
            panel(
                "girdle error max(|φed − θ1|, |φpr − θ2|)",
                "error (mrad)",
                &|r| scaled(&r.girdle_error_rad),
            ),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use freexo_core::Joints;

    /// A run whose measured θ is a known pose with the target at FK of another: the errors are
    /// FK's, the girdle error the difference, and a missing column is named.
    #[test]
    fn errors_are_those_of_forward_kinematics_and_bad_files_are_named() {
        let model = KinematicModel::free_default();
        let mut data = Data::new(&model);
        let target_q = Joints::from_column_slice(&[0.1, 0.05, 0.3, 0.2, -0.1, 1.0, 0.2]);
        let mut meas = target_q;
        meas[5] += 0.01; // 10 mrad on the elbow
        forward_kinematics(&model, &mut data, &target_q);
        let tp = data.wrist_pose();
        forward_kinematics(&model, &mut data, &meas);
        let mp = data.wrist_pose();
        let want_p = (tp.translation.vector - mp.translation.vector).norm();
        let want_r = tp.rotation.angle_to(&mp.rotation);
        let q = tp.rotation.quaternion();
        let p = tp.translation.vector;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.csv");
        let header = format!(
            "time,{},{},{}\n",
            TARGET.join(","),
            MEASURED.join(","),
            GIRDLE.join(",")
        );
        let row = |t: f64| {
            let mut cells = vec![t, p.x, p.y, p.z, q.w, q.i, q.j, q.k];
            cells.extend(meas.iter());
            cells.extend([meas[0] + 0.002, meas[1] - 0.003]);
            cells
                .iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(",")
        };
        std::fs::write(&path, format!("{header}{}\n{}\n", row(0.0), row(0.001))).unwrap();
        let run = TrackingRun::read(&path, &model).unwrap();
        assert_eq!(run.time_s, vec![0.0, 0.001]);
        assert!(want_p > 1e-3, "{want_p}");
        assert!((run.position_error_m[1] - want_p).abs() < 1e-12);
        assert!((run.orientation_error_rad[1] - want_r).abs() < 1e-9);
        assert!((run.girdle_error_rad[0] - 0.003).abs() < 1e-12);
        let s = run.summary();
        assert_eq!(s.rows, 1); // the first row is the initial state
        assert_eq!(s.time_s, [0.001, 0.001]);
        let md = table(std::slice::from_ref(&s)).to_markdown();
        assert!(
            md.contains("| run | rows |") && md.contains("| run | 1 |"),
            "{md}"
        );
        let csv = run.rows_csv();
        assert_eq!(csv.lines().count(), 3);
        assert!(csv.starts_with("time,position_error_m,"), "{csv}");
        assert!((s.position_error_m.max - want_p).abs() < 1e-12);

        std::fs::write(&path, "time,target_px\n0,1\n").unwrap();
        let e = TrackingRun::read(&path, &model).unwrap_err().to_string();
        assert!(e.contains("run.csv") && e.contains("target_py"), "{e}");
        std::fs::write(
            &path,
            format!("{header}{}\n", row(0.0).replace("0.0,", "x,")),
        )
        .unwrap();
        let e = TrackingRun::read(&path, &model).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("not a number"), "{e}");
    }
}
