//! `freexo ik` logic: the paper's §4.3 comparison of CTPPG-IK and J-IK on a trial.
//!
//! **Wrist targets** per 60 Hz frame: the baseline wrist pose FK(θb) when θb3…θb7 are finite
//! (θb1, θb2 from the file when finite, else the measured girdle angles φed, φpr of the frame;
//! the paper's reference trajectory), else the measured wrist pose of the angles file
//! (`wrist_*`), else none (NaN row). Quaternion signs are made continuous along the trial
//! (q and −q are the same rotation; interpolation needs one hemisphere). The source is recorded
//! in the summary's `stepping` ([`target_source`]).
//!
//! **CTPPG-IK** runs through the FMU's own per-tick [`Controller`] (ONE code path): 1 ms ticks
//! from the first frame time, each tick's target the frames' poses interpolated as fmpy feeds
//! an FMU input table ([`interpolate_at`]: `w0 = (t1 − t)/(t1 − t0)`, `w1 = 1 − w0`,
//! `v = w0·v0 + w1·v1` per component, position and quaternion alike), the quaternion then
//! normalised as the FMU does (`UnitQuaternion::from_quaternion`; the FMU refuses
//! `| |q| − 1 | >` 1e-3, so does this). Each tick: humerus angles from FK of the last θ,
//! MLS-SVR prediction, causal Butterworth (the model's cutoff and order), one CTPPG solve.
//! A tick without a target (a frame gap) is skipped and the state held, as the FMU holds its
//! outputs on an invalid input. Frame i reports tick `round((t_i − t_0) / 1 ms)`; the FMU
//! outputs that tick's θ one step later (at `t_k + 1 ms`: output row k+1 is `run()[k]`).
//!
//! **J-IK** stays a per-frame baseline (one solve per 60 Hz frame, warm start from the previous
//! frame; first frame from θb when finite, else home), girdle targets θ̂ = the MLS-SVR prediction
//! from the measured humerus angles, zero-phase low-passed offline; J-IK ignores θ̂ (only for Eθ).
//!
//! Eθk = |θ̂k − θk|, Eω = |orientation error|, Δp = |position error|, as in Table 2.

use super::angles::AnglesTrial;
use super::evaluation::filtfilt_runs;
use super::frames::IkFrames;
use super::model_file::GirdleModel;
use crate::warnings::{self, Warning};
use crate::{Error, Result};
use freexo_core::controller::{Controller, ControllerConfig, TickInput};
use freexo_core::ik::{IkSolution, JikParams, JikSolver};
use freexo_core::model::Joints;
use freexo_core::{Butterworth, Data, GirdlePredictor, KinematicModel, forward_kinematics};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// Which solvers to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum SolverChoice {
    /// CTPPG-IK only.
    Ctppg,
    /// J-IK only.
    Jik,
    /// Both (the paper's comparison).
    Both,
}

impl std::str::FromStr for SolverChoice {
    type Err = String;

    /// `ctppg`, `jik` or `both`, as `freexo ik --solver` takes them.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "ctppg" => Ok(SolverChoice::Ctppg),
            "jik" => Ok(SolverChoice::Jik),
            "both" => Ok(SolverChoice::Both),
            _ => Err(format!(
                "solver = {s:?}: expected \"ctppg\", \"jik\" or \"both\""
            )),
        }
    }
}

/// The controller tick, s (the FMU's 1 ms).
pub const TICK_S: f64 = 1e-3;

/// The FMU's default `quaternion_tolerance` on | |q| − 1 |.
pub const QUATERNION_TOLERANCE: f64 = 1e-3;

/// How the frames are stepped (recorded in the summary).
pub const STEPPING: &str = "ctppg: the FMU's Controller at 1 ms ticks, wrist targets linearly \
                            interpolated between frames (fmpy's rule) then normalised, humerus \
                            angles from FK of the last θ, causal low-pass; jik: one solve per \
                            60 Hz frame, warm start from the previous frame, girdle targets = \
                            zero-phase low-passed MLS-SVR predictions";

fn pose(p: [f64; 3], q: [f64; 4]) -> Option<Isometry3<f64>> {
    if !p.iter().chain(&q).all(|v| v.is_finite()) {
        return None;
    }
    let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
    if quat.norm() < 0.5 {
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(quat),
    ))
}

/// A wrist pose as the 7 FMU input components `[px, py, pz (m), qw, qx, qy, qz]`.
pub fn pose_row(t: &Isometry3<f64>) -> [f64; 7] {
    let p = t.translation.vector;
    let q = t.rotation.quaternion();
    [p.x, p.y, p.z, q.w, q.i, q.j, q.k]
}

/// Per-frame wrist targets ([`pose_row`], `None` = unavailable), baseline θb, target source.
pub type Targets = (Vec<Option<[f64; 7]>>, Vec<[f64; 7]>, String);

/// Per-frame targets of a trial: `(wrist target as [`pose_row`], baseline θb, source)`;
/// `None` where unavailable. Quaternion signs are continuous over consecutive targets.
pub fn targets(kin: &KinematicModel, trial: &AnglesTrial) -> Targets {
    let mut data = Data::new(kin);
    let n = trial.len();
    let tb: Vec<[f64; 7]> = trial
        .theta_b
        .clone()
        .unwrap_or_else(|| vec![[f64::NAN; 7]; n]);
    let (mut n_fk, mut n_wrist) = (0usize, 0usize);
    let mut prev_q: Option<[f64; 4]> = None;
    let t = (0..n)
        .map(|i| {
            let mut q = tb[i];
            for (v, g) in q.iter_mut().zip(trial.girdle[i]) {
                if !v.is_finite() {
                    *v = g;
                }
            }
            let row = if q.iter().all(|v| v.is_finite()) {
                forward_kinematics(kin, &mut data, &Joints::from_row_slice(&q));
                n_fk += 1;
                Some(pose_row(&data.wrist_pose()))
            } else {
                let r = trial
                    .wrist
                    .as_ref()
                    .and_then(|w| pose(w[i].0, w[i].1))
                    .map(|p| pose_row(&p));
                n_wrist += usize::from(r.is_some());
                r
            };
            row.map(|mut r| {
                if let Some(pq) = prev_q
                    && (0..4).map(|k| pq[k] * r[3 + k]).sum::<f64>() < 0.0
                {
                    for v in &mut r[3..] {
                        *v = -*v;
                    }
                }
                prev_q = Some([r[3], r[4], r[5], r[6]]);
                r
            })
        })
        .collect();
    (t, tb, source_name(n_fk, n_wrist))
}

/// The FMU input table of a trial's wrist targets, CSV: header
/// `time,target_px,target_py,target_pz,target_qw,target_qx,target_qy,target_qz`, one row per
/// frame (`NaN` where the frame has no target), values printed round-trip exact. Fed to fmpy
/// (`simulate_fmu(input=…, step_size=0.001)`) the FMU sees exactly the ticks of the CTPPG path.
pub fn fmu_inputs_csv(kin: &KinematicModel, trial: &AnglesTrial) -> String {
    let (tg, _, _) = targets(kin, trial);
    let mut s = format!(
        "time,{}\n",
        freexo_core::controller::TARGET_COLUMNS.join(",")
    );
    for (t, r) in trial.time_s.iter().zip(&tg) {
        let r = r.unwrap_or([f64::NAN; 7]);
        s.push_str(&t.to_string());
        for v in r {
            s.push(',');
            s.push_str(&v.to_string());
        }
        s.push('\n');
    }
    s
}

/// The tick times `t_0 + k · 1 ms`, k = 0 … while ≤ the last frame time (+1e-9 s).
pub fn tick_times(time_s: &[f64]) -> Vec<f64> {
    let (Some(&t0), Some(&t1)) = (time_s.first(), time_s.last()) else {
        return Vec::new();
    };
    if !(t0.is_finite() && t1.is_finite()) || t1 < t0 {
        return Vec::new();
    }
    let n = ((t1 - t0) / TICK_S + 1e-6).floor() as usize + 1;
    (0..n).map(|k| t0 + k as f64 * TICK_S).collect()
}

/// The input at time `t_s` from the table `(time_s, rows)` as fmpy's `Input.interpolate`
/// computes it for a continuous input: hold the first / last row outside the table, the row
/// itself at a sample time, else `w0 = (t1 − t)/(t1 − t0)`, `w1 = 1 − w0`, `w0·v0 + w1·v1`.
/// `None` when a needed row is `None`. `time_s` must be increasing.
pub fn interpolate_at(time_s: &[f64], rows: &[Option<[f64; 7]>], t_s: f64) -> Option<[f64; 7]> {
    let n = time_s.len();
    if n == 0 {
        return None;
    }
    if n == 1 {
        return rows[0];
    }
    // numpy searchsorted (left): first index with time_s[i] >= t_s.
    let i0 = time_s.partition_point(|&x| x < t_s);
    if i0 == 0 {
        return rows[0];
    }
    if i0 == n {
        return rows[n - 1];
    }
    let (t0, t1) = (time_s[i0 - 1], time_s[i0]);
    let (v0, v1) = (rows[i0 - 1]?, rows[i0]?);
    let w0 = (t1 - t_s) / (t1 - t0);
    let w1 = 1.0 - w0;
    Some(std::array::from_fn(|k| w0 * v0[k] + w1 * v1[k]))
}

/// The controller settings `freexo ik` uses: [`ControllerConfig::for_model`] (the FMU's
/// defaults) with the model file's filter cutoff (`None` → off) and order.
pub fn controller_config(model: &GirdleModel, kin: &KinematicModel) -> ControllerConfig {
    let mut c = ControllerConfig::for_model(kin);
    c.filter_cutoff_hz = model.doc.filter_hz.unwrap_or(0.0);
    c.filter_order = model.doc.filter_order;
    c.tick_s = TICK_S;
    c
}

/// The CTPPG path: per-tick controller outputs over [`tick_times`] of the trial: `None` where
/// the tick had no valid target, `Some(Err)` where the tick failed (the state is then held in
/// both cases, as in the FMU).
pub fn run_ticks(
    controller: &mut Controller,
    time_s: &[f64],
    rows: &[Option<[f64; 7]>],
) -> Vec<Option<freexo_core::Result<freexo_core::controller::TickOutput>>> {
    tick_times(time_s)
        .into_iter()
        .map(|t| {
            let r = interpolate_at(time_s, rows, t)?;
            let norm = r[3..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if !r.iter().all(|v| v.is_finite()) || (norm - 1.0).abs() > QUATERNION_TOLERANCE {
                return None;
            }
            let target = Isometry3::from_parts(
                Translation3::new(r[0], r[1], r[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6])),
            );
            Some(controller.tick(&TickInput {
                target,
                warm_start_rad: None,
                humerus_rad: None,
            }))
        })
        .collect()
}

/// What the solves of one run did that the user must know ([`Warning`]s): joints held on a
/// limit, solves that did not converge.
#[derive(Debug, Default)]
struct SolveCounts {
    total: usize,
    saturated: usize,
    per_joint: [usize; 7],
    not_converged: usize,
}

impl SolveCounts {
    fn add(&mut self, s: &IkSolution) {
        self.total += 1;
        if s.saturated_mask != 0 {
            self.saturated += 1;
            for (j, n) in self.per_joint.iter_mut().enumerate() {
                *n += usize::from(s.saturated_mask & (1 << j) != 0);
            }
        }
        self.not_converged += usize::from(!s.termination.is_success());
    }

    fn warnings(&self, solver: &str, out: &mut Vec<String>) {
        if self.saturated > 0 {
            warnings::push(
                out,
                Warning::IkJointLimits {
                    solver: solver.into(),
                    solves: self.saturated,
                    total: self.total,
                    per_joint: self.per_joint,
                },
            );
        }
        if self.not_converged > 0 {
            warnings::push(
                out,
                Warning::IkNotConverged {
                    solver: solver.into(),
                    solves: self.not_converged,
                    total: self.total,
                },
            );
        }
    }
}

/// The trial-level warnings of an IK run: frames without a target, targets from the
/// measured wrist.
fn target_warnings(tg: &[Option<[f64; 7]>], tb: &[[f64; 7]]) -> Vec<String> {
    let mut out = Vec::new();
    let total = tg.len();
    let none = tg.iter().filter(|t| t.is_none()).count();
    if none > 0 {
        warnings::push(
            &mut out,
            Warning::IkNoTarget {
                frames: none,
                total,
            },
        );
    }
    let wrist = tg
        .iter()
        .zip(tb)
        .filter(|(t, q)| t.is_some() && !q[2..].iter().all(|v| v.is_finite()))
        .count();
    if wrist > 0 {
        warnings::push(
            &mut out,
            Warning::IkTargetFromWrist {
                frames: wrist,
                total,
            },
        );
    }
    out
}

fn push(r: &mut IkFrames, target: [f64; 2], sol: Option<&IkSolution>) {
    r.target.push(target);
    match sol {
        Some(s) => {
            let th: [f64; 7] = std::array::from_fn(|k| s.q[k]);
            r.e_theta
                .push([(target[0] - th[0]).abs(), (target[1] - th[1]).abs()]);
            r.theta.push(th);
            r.e_omega_rad.push(s.orientation_error_rad);
            r.e_pos_m.push(s.position_error_m);
            r.iterations.push(s.iterations);
            r.converged.push(s.termination.is_success());
        }
        None => {
            r.theta.push([f64::NAN; 7]);
            r.e_theta.push([f64::NAN; 2]);
            r.e_omega_rad.push(f64::NAN);
            r.e_pos_m.push(f64::NAN);
            r.iterations.push(0);
            r.converged.push(false);
        }
    }
}

/// Runs the chosen solvers on one trial.
pub fn run_trial(
    model: &GirdleModel,
    kin: &KinematicModel,
    trial: &AnglesTrial,
    which: SolverChoice,
) -> Result<Vec<IkFrames>> {
    let core = |source| Error::Core {
        path: trial.path.clone(),
        source,
    };
    let (tg, tb, _) = targets(kin, trial);
    if tg.iter().all(Option::is_none) {
        return Err(Error::Malformed {
            path: trial.path.clone(),
            field: "theta_b1..theta_b7 / wrist_*".into(),
            value: "no finite frame".into(),
            reason: "ik needs the baseline joint angles or the wrist target pose".into(),
        });
    }
    if trial
        .time_s
        .windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::Malformed {
            path: trial.path.clone(),
            field: "time_s".into(),
            value: "not strictly increasing".into(),
            reason: "ik interpolates the targets in time".into(),
        });
    }
    let trial_warnings = target_warnings(&tg, &tb);
    let blank = |name: &str| IkFrames {
        trial: trial.trial.clone(),
        motion: trial.motion.clone(),
        solver: name.into(),
        frame: trial.frame.clone(),
        time_s: trial.time_s.clone(),
        theta_b: tb.clone(),
        warnings: trial_warnings.clone(),
        ..Default::default()
    };
    let mut out = Vec::new();
    if matches!(which, SolverChoice::Ctppg | SolverChoice::Both) {
        let mut c = Controller::new(kin, model.mlssvr.clone(), controller_config(model, kin))
            .map_err(core)?;
        let ticks = run_ticks(&mut c, &trial.time_s, &tg);
        let mut r = blank("ctppg");
        let (mut counts, mut outside, mut failed) = (SolveCounts::default(), 0usize, 0usize);
        let mut first_failure = None;
        for t in ticks.iter().flatten() {
            match t {
                Ok(o) => {
                    counts.add(&o.solution);
                    outside += usize::from(!c.rhythm().contains(o.humerus_rad));
                }
                Err(e) => {
                    failed += 1;
                    first_failure.get_or_insert_with(|| e.to_string());
                }
            }
        }
        if outside > 0 {
            let ext = c.rhythm();
            warnings::push(
                &mut r.warnings,
                Warning::IkRhythmExtension {
                    ticks: outside,
                    total: counts.total,
                    lo_rad: ext.lo_rad,
                    hi_rad: ext.hi_rad,
                },
            );
        }
        counts.warnings("ctppg", &mut r.warnings);
        if let Some(first) = first_failure {
            warnings::push(
                &mut r.warnings,
                Warning::IkTicksFailed {
                    ticks: failed,
                    first,
                },
            );
        }
        let t0 = trial.time_s[0];
        for t in &trial.time_s {
            let k = ((t - t0) / TICK_S).round() as usize;
            match ticks
                .get(k)
                .and_then(Option::as_ref)
                .and_then(|t| t.as_ref().ok())
            {
                Some(o) => push(&mut r, o.girdle_target_rad, Some(&o.solution)),
                None => push(&mut r, [f64::NAN; 2], None),
            }
        }
        out.push(r);
    }
    if matches!(which, SolverChoice::Jik | SolverChoice::Both) {
        let pred = model
            .mlssvr
            .predict_girdle_batch(&trial.humerus)
            .map_err(core)?;
        let mut g: [Vec<f64>; 2] = [0, 1].map(|k| pred.iter().map(|p| p[k]).collect());
        if let Some(hz) = model.doc.filter_hz {
            let f =
                Butterworth::low_pass(model.doc.filter_order, hz, trial.rate_hz()).map_err(core)?;
            for v in g.iter_mut() {
                *v = filtfilt_runs(&f, v);
            }
        }
        let jik = JikSolver::new(JikParams::default().check().map_err(core)?);
        let home = kin.clamp_to_limits(&Joints::zeros());
        let mut data = Data::new(kin);
        let mut r = blank("jik");
        if let Some(b) = super::evaluation::outside_training_box(model, &trial.humerus) {
            warnings::push(
                &mut r.warnings,
                Warning::IkExtrapolation {
                    frames: b.frames,
                    total: b.total,
                    lo_rad: b.lo_rad,
                    hi_rad: b.hi_rad,
                },
            );
        }
        let mut counts = SolveCounts::default();
        let mut q: Option<Joints> = None;
        let (mut no_girdle, mut humerus_missing) = (0usize, 0usize);
        for i in 0..trial.len() {
            let target = [g[0][i], g[1][i]];
            let sol = match (tg[i], target.iter().all(|v| v.is_finite())) {
                (Some(row), true) => {
                    let t = pose([row[0], row[1], row[2]], [row[3], row[4], row[5], row[6]])
                        .expect("finite unit row");
                    let start = q.unwrap_or_else(|| {
                        if tb[i].iter().all(|v| v.is_finite()) {
                            Joints::from_row_slice(&tb[i])
                        } else {
                            home
                        }
                    });
                    let s = jik
                        .solve(kin, &mut data, &t, target, &start)
                        .map_err(core)?;
                    q = Some(s.q);
                    counts.add(&s);
                    Some(s)
                }
                (Some(_), false) => {
                    no_girdle += 1;
                    humerus_missing += usize::from(!trial.humerus[i].iter().all(|v| v.is_finite()));
                    None
                }
                (None, _) => None,
            };
            push(&mut r, target, sol.as_ref());
        }
        if no_girdle > 0 {
            warnings::push(
                &mut r.warnings,
                Warning::IkNoGirdleTarget {
                    frames: no_girdle,
                    total: tg.iter().filter(|t| t.is_some()).count(),
                    humerus_missing,
                },
            );
        }
        counts.warnings("jik", &mut r.warnings);
        out.push(r);
    }
    Ok(out)
}

/// Where a run's wrist targets came from, from its θb rows (as [`targets`] decides):
/// `FK(theta_b)`, `measured wrist`, or both with frame counts.
pub fn target_source(r: &IkFrames) -> String {
    let n_fk = r
        .theta_b
        .iter()
        .filter(|q| q[2..].iter().all(|v| v.is_finite()))
        .count();
    source_name(n_fk, r.theta_b.len() - n_fk)
}

fn source_name(n_fk: usize, n_wrist: usize) -> String {
    match (n_fk, n_wrist) {
        (_, 0) => "FK(theta_b)".to_string(),
        (0, _) => "measured wrist".to_string(),
        (a, b) => format!("FK(theta_b) on {a} frames, measured wrist on {b}"),
    }
}

/// The Table 2-like summary: one row per (motion, solver), trials of a motion pooled.
pub fn summarise(
    runs: &[IkFrames],
    model_path: &str,
    ik_files: Vec<String>,
) -> super::frames::IkSummary {
    use super::frames::{IkSummary, IkSummaryRow, SUMMARY_VERSION};
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in runs {
        let k = (r.motion.clone(), r.solver.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    IkSummary {
        kind: "ik".into(),
        version: SUMMARY_VERSION,
        model: model_path.into(),
        stepping: {
            let mut src: Vec<String> = runs.iter().map(target_source).collect();
            src.sort_unstable();
            src.dedup();
            if src.is_empty() {
                STEPPING.into()
            } else {
                format!("{STEPPING}; wrist targets: {}", src.join(" / "))
            }
        },
        rows: keys
            .iter()
            .map(|(m, s)| {
                let of: Vec<&IkFrames> = runs
                    .iter()
                    .filter(|r| &r.motion == m && &r.solver == s)
                    .collect();
                IkSummaryRow::from_runs(m, s, &of)
            })
            .collect(),
        ik_files,
        warnings: {
            let mut all: Vec<String> = Vec::new();
            for r in runs {
                for w in &r.warnings {
                    let w = format!("{}: {w}", r.trial);
                    if !all.contains(&w) {
                        all.push(w);
                    }
                }
            }
            all
        },
    }
}

/// Loads the kinematic model: a TOML model file, or the default FREE model.
pub fn kinematic_model(path: Option<&std::path::Path>) -> Result<KinematicModel> {
    match path {
        None => Ok(KinematicModel::free_default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|source| Error::Io {
                path: p.to_path_buf(),
                source,
            })?;
            KinematicModel::from_toml_str(&text).map_err(|source| Error::Core {
                path: p.to_path_buf(),
                source,
            })
        }
    }
}
