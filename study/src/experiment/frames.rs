//! Typed in-memory forms of the experiment tables and their JSON summaries.
//!
//! [`PredictionFrames`] ↔ [`schema::predictions_schema`], [`IkFrames`] ↔ [`schema::ik_schema`];
//! [`EvaluateSummary`] and [`IkSummary`] are the JSON files (`evaluate.json`, `ik.json`) that
//! hold the paper-style tables. Angles in rad, lengths in m, time in s; a missing value is NaN
//! in memory and null in Parquet.

use super::io::{Table, nullable_f64};
use crate::{Error, Result};
use arrow_array::UInt32Array;
use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
use freexo_io::schema::{self, ik as ikc, predictions as pc};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// JSON for `f64` fields that may be NaN (no finite sample): NaN ↔ `null`.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes NaN/inf as `null`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    /// Reads `null` as NaN.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Version of the JSON summaries written by evaluate and ik.
pub const SUMMARY_VERSION: u32 = 1;

fn check_kind(t: &Table, kind: &str) -> Result<()> {
    match t.metadata(schema::KIND_KEY) {
        Some(k) if k == kind => Ok(()),
        other => Err(Error::Malformed {
            path: t.path.clone(),
            field: schema::KIND_KEY.into(),
            value: other.unwrap_or("(absent)").into(),
            reason: format!("expected a freexo `{kind}` table"),
        }),
    }
}

fn strings(v: &[String]) -> ArrayRef {
    Arc::new(StringArray::from_iter_values(v.iter()))
}

/// Per-frame measured and predicted girdle angles of one trial (evaluate's output).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PredictionFrames {
    /// Trial name.
    pub trial: String,
    /// Motion name.
    pub motion: String,
    /// Source frame numbers.
    pub frame: Vec<i64>,
    /// Time from the trial start, s.
    pub time_s: Vec<f64>,
    /// Measured φpo, rad.
    pub phi_po: Vec<f64>,
    /// Measured φaz, rad.
    pub phi_az: Vec<f64>,
    /// Measured φed, rad (NaN = missing).
    pub phi_ed: Vec<f64>,
    /// Measured φpr, rad.
    pub phi_pr: Vec<f64>,
    /// MLS-SVR predicted φed, rad.
    pub mls_ed: Vec<f64>,
    /// MLS-SVR predicted φpr, rad.
    pub mls_pr: Vec<f64>,
    /// Polynomial predicted φed, rad.
    pub poly_ed: Vec<f64>,
    /// Polynomial predicted φpr, rad.
    pub poly_pr: Vec<f64>,
    /// The trial's [`crate::warnings::Warning`] messages (extrapolation); the file's
    /// [`schema::keys::WARNINGS`].
    pub warnings: Vec<String>,
}

impl PredictionFrames {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frame.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frame.is_empty()
    }

    /// The Arrow batch in [`schema::predictions_schema`].
    pub fn to_batch(&self) -> RecordBatch {
        let n = self.len();
        let cols: Vec<ArrayRef> = vec![
            Arc::new(Int64Array::from(self.frame.clone())),
            Arc::new(Float64Array::from(self.time_s.clone())),
            strings(&vec![self.trial.clone(); n]),
            strings(&vec![self.motion.clone(); n]),
            nullable_f64(&self.phi_po),
            nullable_f64(&self.phi_az),
            nullable_f64(&self.phi_ed),
            nullable_f64(&self.phi_pr),
            nullable_f64(&self.mls_ed),
            nullable_f64(&self.mls_pr),
            nullable_f64(&self.poly_ed),
            nullable_f64(&self.poly_pr),
        ];
        RecordBatch::try_new(
            with_warnings(&schema::predictions_schema(), &self.warnings),
            cols,
        )
        .expect("schema matches")
    }

    /// Reads a predictions Parquet file (checks its kind).
    pub fn read(path: &Path) -> Result<PredictionFrames> {
        Self::from_table(&Table::read(path)?)
    }

    /// Builds from a read table (checks its kind).
    pub fn from_table(t: &Table) -> Result<PredictionFrames> {
        check_kind(t, schema::KIND_PREDICTIONS)?;
        let first = |c: &str| -> Result<String> {
            Ok(t.strings(c)?.into_iter().next().unwrap_or_default())
        };
        Ok(PredictionFrames {
            trial: first("trial")?,
            motion: first("motion")?,
            frame: t.i64("frame")?,
            time_s: t.f64("time_s")?,
            phi_po: t.f64(pc::PHI_PO)?,
            phi_az: t.f64(pc::PHI_AZ)?,
            phi_ed: t.f64(pc::PHI_ED)?,
            phi_pr: t.f64(pc::PHI_PR)?,
            mls_ed: t.f64(pc::MLS_ED)?,
            mls_pr: t.f64(pc::MLS_PR)?,
            poly_ed: t.f64(pc::POLY_ED)?,
            poly_pr: t.f64(pc::POLY_PR)?,
            warnings: table_warnings(t),
        })
    }
}

/// One solver's per-frame results on one trial (ik's output; a file holds one or two solvers).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IkFrames {
    /// Trial name.
    pub trial: String,
    /// Motion name.
    pub motion: String,
    /// `ctppg` or `jik`.
    pub solver: String,
    /// Source frame numbers.
    pub frame: Vec<i64>,
    /// Time from the trial start, s.
    pub time_s: Vec<f64>,
    /// Solver joint angles θ1…θ7, rad.
    pub theta: Vec<[f64; 7]>,
    /// Baseline joint angles θb1…θb7, rad.
    pub theta_b: Vec<[f64; 7]>,
    /// Girdle targets θ̂1, θ̂2 given to the solver, rad.
    pub target: Vec<[f64; 2]>,
    /// |θ̂1 − θ1|, |θ̂2 − θ2|, rad.
    pub e_theta: Vec<[f64; 2]>,
    /// Orientation error norm, rad.
    pub e_omega_rad: Vec<f64>,
    /// Position error norm, m.
    pub e_pos_m: Vec<f64>,
    /// Iterations per frame.
    pub iterations: Vec<u32>,
    /// Tolerances met per frame.
    pub converged: Vec<bool>,
    /// The run's fallbacks and degraded methods ([`crate::warnings::Warning`] messages, each
    /// beginning `IK <solver>:` or, for the trial's targets, `IK:`); the file's
    /// [`schema::keys::WARNINGS`] holds every run's.
    pub warnings: Vec<String>,
}

impl IkFrames {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frame.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frame.is_empty()
    }

    /// The Arrow batch in [`schema::ik_schema`] of several solvers' frames, stacked.
    pub fn to_batch(runs: &[IkFrames]) -> RecordBatch {
        let cat = |f: &dyn Fn(&IkFrames) -> Vec<f64>| -> ArrayRef {
            nullable_f64(&runs.iter().flat_map(f).collect::<Vec<_>>())
        };
        let rep = |f: &dyn Fn(&IkFrames) -> String| -> ArrayRef {
            strings(
                &runs
                    .iter()
                    .flat_map(|r| vec![f(r); r.len()])
                    .collect::<Vec<_>>(),
            )
        };
        let mut cols: Vec<ArrayRef> = vec![
            Arc::new(Int64Array::from(
                runs.iter()
                    .flat_map(|r| r.frame.clone())
                    .collect::<Vec<_>>(),
            )),
            Arc::new(Float64Array::from(
                runs.iter()
                    .flat_map(|r| r.time_s.clone())
                    .collect::<Vec<_>>(),
            )),
            rep(&|r| r.trial.clone()),
            rep(&|r| r.motion.clone()),
            rep(&|r| r.solver.clone()),
        ];
        for k in 0..7 {
            cols.push(cat(&|r| r.theta.iter().map(|t| t[k]).collect()));
        }
        for k in 0..7 {
            cols.push(cat(&|r| r.theta_b.iter().map(|t| t[k]).collect()));
        }
        for k in 0..2 {
            cols.push(cat(&|r| r.target.iter().map(|t| t[k]).collect()));
        }
        for k in 0..2 {
            cols.push(cat(&|r| r.e_theta.iter().map(|t| t[k]).collect()));
        }
        cols.push(cat(&|r| r.e_omega_rad.clone()));
        cols.push(cat(&|r| r.e_pos_m.clone()));
        cols.push(Arc::new(UInt32Array::from(
            runs.iter()
                .flat_map(|r| r.iterations.clone())
                .collect::<Vec<_>>(),
        )));
        cols.push(Arc::new(BooleanArray::from(
            runs.iter()
                .flat_map(|r| r.converged.clone())
                .collect::<Vec<_>>(),
        )));
        let mut warnings: Vec<String> = Vec::new();
        for w in runs.iter().flat_map(|r| &r.warnings) {
            if !warnings.contains(w) {
                warnings.push(w.clone());
            }
        }
        RecordBatch::try_new(with_warnings(&schema::ik_schema(), &warnings), cols)
            .expect("schema matches")
    }

    /// Reads an ik Parquet file: one [`IkFrames`] per solver, in order of first appearance.
    pub fn read(path: &Path) -> Result<Vec<IkFrames>> {
        Self::from_table(&Table::read(path)?)
    }

    /// Builds from a read table (checks its kind).
    pub fn from_table(t: &Table) -> Result<Vec<IkFrames>> {
        check_kind(t, schema::KIND_IK)?;
        let solver = t.strings(ikc::SOLVER)?;
        let trial = t.strings("trial")?;
        let motion = t.strings("motion")?;
        let frame = t.i64("frame")?;
        let time_s = t.f64("time_s")?;
        let cols = |f: &dyn Fn(usize) -> String, n: usize| -> Result<Vec<Vec<f64>>> {
            (1..=n).map(|k| t.f64(&f(k))).collect()
        };
        let th = cols(&schema::theta_col, 7)?;
        let tb = cols(&schema::theta_b_col, 7)?;
        let tg = [t.f64(ikc::TARGET_1)?, t.f64(ikc::TARGET_2)?];
        let et = [t.f64(ikc::E_THETA1)?, t.f64(ikc::E_THETA2)?];
        let eo = t.f64(ikc::E_OMEGA)?;
        let ep = t.f64(ikc::E_POS)?;
        let it = t.i64(ikc::ITERATIONS)?;
        let cv = t.bools(ikc::CONVERGED)?;
        let warnings = table_warnings(t);
        let mut out: Vec<IkFrames> = Vec::new();
        for i in 0..t.n_rows() {
            let pos = match out.iter().position(|r| r.solver == solver[i]) {
                Some(p) => p,
                None => {
                    let mine = format!("IK {}:", solver[i]);
                    out.push(IkFrames {
                        trial: trial[i].clone(),
                        motion: motion[i].clone(),
                        solver: solver[i].clone(),
                        warnings: warnings
                            .iter()
                            .filter(|w| w.starts_with(&mine) || w.starts_with("IK:"))
                            .cloned()
                            .collect(),
                        ..Default::default()
                    });
                    out.len() - 1
                }
            };
            let r = &mut out[pos];
            r.frame.push(frame[i]);
            r.time_s.push(time_s[i]);
            r.theta.push(std::array::from_fn(|k| th[k][i]));
            r.theta_b.push(std::array::from_fn(|k| tb[k][i]));
            r.target.push([tg[0][i], tg[1][i]]);
            r.e_theta.push([et[0][i], et[1][i]]);
            r.e_omega_rad.push(eo[i]);
            r.e_pos_m.push(ep[i]);
            r.iterations.push(it[i].clamp(0, u32::MAX as i64) as u32);
            r.converged.push(cv[i]);
        }
        Ok(out)
    }
}

/// R², RMSE and max abs error of one output on one set of samples (CONVENTIONS: R² = 1 −
/// SSE/SST on the test samples; errors in rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Samples scored (both measured and predicted finite).
    pub n: usize,
    /// Samples dropped because one side was NaN.
    pub dropped: usize,
    /// Coefficient of determination 1 − SSE/SST.
    #[serde(with = "nan_as_null")]
    pub r2: f64,
    /// Root-mean-square error, rad.
    #[serde(with = "nan_as_null")]
    pub rmse_rad: f64,
    /// Maximum absolute error, rad.
    #[serde(with = "nan_as_null")]
    pub max_abs_rad: f64,
}

/// The scores of one model on one group (a trial or a motion), for both outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreRow {
    /// Trial name, or `None` for a per-motion row (all trials of that motion pooled).
    pub trial: Option<String>,
    /// Motion name.
    pub motion: String,
    /// `mls_svr` or `polynomial`.
    pub model: String,
    /// Scores of φed (θ1).
    pub phi_ed: Score,
    /// Scores of φpr (θ2).
    pub phi_pr: Score,
}

/// `freexo evaluate`'s JSON summary (`evaluate.json`): Fig. 9 and Fig. 10 as tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluateSummary {
    /// Always `"evaluate"`.
    pub kind: String,
    /// [`SUMMARY_VERSION`].
    pub version: u32,
    /// The model file used.
    pub model: String,
    /// Zero-phase low-pass cutoff applied to the predictions before scoring, Hz; `None` = off.
    pub filter_hz: Option<f64>,
    /// One row per (trial, model).
    pub trials: Vec<ScoreRow>,
    /// One row per (motion, model), trials of a motion pooled.
    pub motions: Vec<ScoreRow>,
    /// Per-frame prediction files written, relative to the summary's directory.
    pub prediction_files: Vec<String>,
    /// Every trial's warnings ([`PredictionFrames::warnings`]), each prefixed with its trial.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// One line of the Table 2-like IK summary: one solver on one motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSummaryRow {
    /// Motion name.
    pub motion: String,
    /// `ctppg` or `jik`.
    pub solver: String,
    /// Frames solved.
    pub n_frames: usize,
    /// max Eθ1, rad.
    #[serde(with = "nan_as_null")]
    pub max_e_theta1_rad: f64,
    /// max Eθ2, rad.
    #[serde(with = "nan_as_null")]
    pub max_e_theta2_rad: f64,
    /// max Eω, rad.
    #[serde(with = "nan_as_null")]
    pub max_e_omega_rad: f64,
    /// Median position error, m.
    #[serde(with = "nan_as_null")]
    pub median_e_pos_m: f64,
    /// Max position error, m.
    #[serde(with = "nan_as_null")]
    pub max_e_pos_m: f64,
    /// Max |θb − θ| over joints 3…7, rad (how far the arm joints are from the baseline).
    #[serde(with = "nan_as_null")]
    pub max_e_arm_baseline_rad: f64,
    /// Median iterations per frame.
    #[serde(with = "nan_as_null")]
    pub iterations_median: f64,
    /// 99th percentile of iterations per frame.
    #[serde(with = "nan_as_null")]
    pub iterations_p99: f64,
    /// Fraction of frames that met the tolerances.
    #[serde(with = "nan_as_null")]
    pub converged_fraction: f64,
}

/// `freexo ik`'s JSON summary (`ik.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSummary {
    /// Always `"ik"`.
    pub kind: String,
    /// [`SUMMARY_VERSION`].
    pub version: u32,
    /// The model file used.
    pub model: String,
    /// How the 60 Hz frames were stepped (e.g. `"1 ms ticks, targets linearly interpolated"`).
    pub stepping: String,
    /// One row per (motion, solver).
    pub rows: Vec<IkSummaryRow>,
    /// Per-frame IK files written, relative to the summary's directory.
    pub ik_files: Vec<String>,
    /// Every run's warnings, each prefixed with its trial (`<trial>: IK ctppg: …`).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Percentile `q` ∈ [0, 1] of finite values by linear interpolation (NaN when none).
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Max of finite values (NaN when none).
pub fn max_finite(values: impl IntoIterator<Item = f64>) -> f64 {
    values
        .into_iter()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max)
}

impl IkSummaryRow {
    /// Summarises runs of one solver on one motion (pooled over trials).
    pub fn from_runs(motion: &str, solver: &str, runs: &[&IkFrames]) -> IkSummaryRow {
        let all = |f: &dyn Fn(&IkFrames) -> Vec<f64>| -> Vec<f64> {
            runs.iter().flat_map(|r| f(r)).collect()
        };
        let it = all(&|r| r.iterations.iter().map(|&i| i as f64).collect());
        let n: usize = runs.iter().map(|r| r.len()).sum();
        let conv = runs
            .iter()
            .flat_map(|r| r.converged.iter())
            .filter(|&&c| c)
            .count();
        let e_pos = all(&|r| r.e_pos_m.clone());
        IkSummaryRow {
            motion: motion.into(),
            solver: solver.into(),
            n_frames: n,
            max_e_theta1_rad: max_finite(all(&|r| r.e_theta.iter().map(|e| e[0]).collect())),
            max_e_theta2_rad: max_finite(all(&|r| r.e_theta.iter().map(|e| e[1]).collect())),
            max_e_omega_rad: max_finite(all(&|r| r.e_omega_rad.clone())),
            median_e_pos_m: percentile(&e_pos, 0.5),
            max_e_pos_m: max_finite(e_pos),
            max_e_arm_baseline_rad: max_finite(all(&|r| {
                r.theta
                    .iter()
                    .zip(&r.theta_b)
                    .flat_map(|(t, b)| (2..7).map(move |k| (b[k] - t[k]).abs()))
                    .collect()
            })),
            iterations_median: percentile(&it, 0.5),
            iterations_p99: percentile(&it, 0.99),
            converged_fraction: if n == 0 {
                f64::NAN
            } else {
                conv as f64 / n as f64
            },
        }
    }
}

/// `schema` with `warnings` as its [`schema::keys::WARNINGS`] metadata (a JSON array).
fn with_warnings(schema: &arrow_schema::SchemaRef, warnings: &[String]) -> arrow_schema::SchemaRef {
    let mut meta = schema.metadata().clone();
    meta.insert(
        schema::keys::WARNINGS.to_string(),
        serde_json::to_string(warnings).unwrap_or_else(|_| "[]".into()),
    );
    Arc::new(arrow_schema::Schema::clone(schema).with_metadata(meta))
}

/// A table's [`schema::keys::WARNINGS`] (none when absent or not a JSON array of strings).
fn table_warnings(t: &Table) -> Vec<String> {
    t.metadata(schema::keys::WARNINGS)
        .and_then(|w| serde_json::from_str(w).ok())
        .unwrap_or_default()
}
