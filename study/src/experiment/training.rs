//! `freexo train` logic: pool the training trials, subsample, select hyper-parameters (grid
//! search with time-respecting CV by default, or fixed values), fit the MLS-SVR and the
//! polynomial baseline, and record everything in a [`GirdleModel`].

use super::angles::AnglesTrial;
use super::model_file::{GirdleModel, TrainingRecord};
use crate::warnings::{self, Warning};
use crate::{Error, Result};
use freexo_core::mlssvr::{FoldScheme, Grid, GridSearch, GridSearchResult, MlsSvrParams};
use freexo_core::{GirdlePredictor, PolyBaseline};
use std::path::Path;

/// How cross-validation folds are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum CvKind {
    /// Leave one trial out (contiguous time blocks when there is a single trial). Default.
    Grouped,
    /// The toolbox's shuffled k-fold (leaks at 60 Hz; for fidelity only).
    Kfold,
}

/// Validated training settings.
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// Fixed hyper-parameters; `None` = grid search.
    pub fixed: Option<MlsSvrParams>,
    /// The grid (toolbox grid by default).
    pub grid: Grid,
    /// Fold scheme kind.
    pub cv: CvKind,
    /// Folds for k-fold / time blocks.
    pub folds: usize,
    /// Seed of the shuffled k-fold.
    pub seed: u64,
    /// Cap on training samples (uniform stride); `None` = all.
    pub max_samples: Option<usize>,
    /// Zero-phase low-pass cutoff recorded for offline predictions, Hz; `None` = off.
    pub filter_hz: Option<f64>,
    /// Motions the MLS-SVR trains on; empty = all given.
    pub motions: Vec<String>,
    /// Motions the polynomial is fitted on; empty = the MLS-SVR's.
    pub poly_motions: Vec<String>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            fixed: None,
            grid: Grid::toolbox(),
            cv: CvKind::Grouped,
            folds: 5,
            seed: 0,
            max_samples: Some(2000),
            filter_hz: Some(15.0),
            motions: Vec::new(),
            poly_motions: Vec::new(),
        }
    }
}

/// Butterworth order of the offline zero-phase filter (applied forward and backward, so the
/// magnitude response is that of a 4th-order filter, with no phase lag).
pub const FILTER_ORDER: usize = 2;

/// Training samples pooled from trials: finite rows only, with one group id per trial.
#[derive(Debug, Clone, Default)]
pub struct Samples {
    /// Inputs [φpo, φaz], rad.
    pub x: Vec<[f64; 2]>,
    /// Targets [φed, φpr], rad.
    pub y: Vec<[f64; 2]>,
    /// Trial index of each sample.
    pub group: Vec<u32>,
}

/// Pools the finite samples of the trials whose motion is in `motions` (all when empty).
pub fn pool(trials: &[AnglesTrial], motions: &[String]) -> Samples {
    let mut s = Samples::default();
    for (g, t) in trials.iter().enumerate() {
        if !motions.is_empty() && !motions.contains(&t.motion) {
            continue;
        }
        for (x, y) in t.humerus.iter().zip(&t.girdle) {
            if x.iter().chain(y).all(|v| v.is_finite()) {
                s.x.push(*x);
                s.y.push(*y);
                s.group.push(g as u32);
            }
        }
    }
    s
}

impl Samples {
    /// Every `stride`-th sample (uniform across the concatenated trials).
    pub fn strided(&self, stride: usize) -> Samples {
        let pick = |v: &[_]| -> Vec<_> { v.iter().step_by(stride.max(1)).cloned().collect() };
        Samples {
            x: pick(&self.x),
            y: pick(&self.y),
            group: self.group.iter().step_by(stride.max(1)).copied().collect(),
        }
    }

    fn n_groups(&self) -> usize {
        let mut g = self.group.clone();
        g.sort_unstable();
        g.dedup();
        g.len()
    }
}

fn r2_of(p: &dyn GirdlePredictor, s: &Samples) -> Result<[f64; 2]> {
    let pred = p.predict_girdle_batch(&s.x).map_err(|source| Error::Core {
        path: "training data".into(),
        source,
    })?;
    let sc = freexo_core::score_outputs(&s.y, &pred).map_err(|source| Error::Core {
        path: "training data".into(),
        source,
    })?;
    Ok([sc[0].r2, sc[1].r2])
}

/// What training did, for printing.
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The model (write it with [`GirdleModel::to_json`]).
    pub model: GirdleModel,
    /// The chosen hyper-parameters.
    pub params: MlsSvrParams,
    /// The grid search (every point, folds, Cholesky fallbacks), when it chose them.
    pub search: Option<GridSearchResult>,
}

/// Trains on the given trials. `progress(done, total)` reports the grid search.
pub fn train(
    trials: &[AnglesTrial],
    files: &[String],
    cfg: &TrainConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<TrainOutcome> {
    let where_ = files.join(", ");
    let motions_used: Vec<String> = {
        let mut m: Vec<String> = trials
            .iter()
            .map(|t| t.motion.clone())
            .filter(|m| cfg.motions.is_empty() || cfg.motions.contains(m))
            .collect();
        m.dedup();
        m
    };
    let all = pool(trials, &cfg.motions);
    if all.x.len() < 10 {
        return Err(Error::Malformed {
            path: where_.clone().into(),
            field: "--motions".into(),
            value: format!("{:?}", cfg.motions),
            reason: format!(
                "only {} finite training samples for these motions (trials have: {})",
                all.x.len(),
                trials
                    .iter()
                    .map(|t| t.motion.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let stride = cfg
        .max_samples
        .map_or(1, |cap| all.x.len().div_ceil(cap.max(1)));
    let s = all.strided(stride);
    let mut warned = Vec::new();
    if let Some(cap) = cfg.max_samples.filter(|_| stride > 1) {
        warnings::push(
            &mut warned,
            Warning::TrainingSubsampled {
                used: s.x.len(),
                available: all.x.len(),
                stride,
                cap,
            },
        );
    }
    let core = |source| Error::Core {
        path: where_.clone().into(),
        source,
    };
    let (mut mls, selection, cv) = match cfg.fixed {
        Some(p) => (p.fit(&s.x, &s.y).map_err(core)?, "fixed", None),
        None => {
            let scheme = match cfg.cv {
                CvKind::Kfold => FoldScheme::Shuffled {
                    folds: cfg.folds,
                    seed: cfg.seed,
                },
                CvKind::Grouped if s.n_groups() >= 2 => FoldScheme::LeaveOneGroupOut,
                CvKind::Grouped => FoldScheme::TimeBlocks { folds: cfg.folds },
            };
            match &scheme {
                FoldScheme::Shuffled { folds, .. } => {
                    warnings::push(&mut warned, Warning::CvShuffled { folds: *folds });
                }
                FoldScheme::TimeBlocks { folds } => {
                    warnings::push(&mut warned, Warning::CvTimeBlocks { folds: *folds });
                }
                FoldScheme::LeaveOneGroupOut => {}
            }
            let toolbox_points = Grid::toolbox().len();
            if cfg.grid.len() < toolbox_points {
                warnings::push(
                    &mut warned,
                    Warning::ReducedGrid {
                        points: cfg.grid.len(),
                        toolbox_points,
                    },
                );
            }
            let gs = GridSearch::new().grid(cfg.grid.clone()).scheme(scheme);
            let (m, r) = gs.fit(&s.x, &s.y, Some(&s.group), progress).map_err(core)?;
            let edges = grid_edges(&cfg.grid, &r.best);
            if !edges.is_empty() {
                warnings::push(&mut warned, Warning::GridEdge { edges });
            }
            (m, "grid", Some(r))
        }
    };
    let params = mls.params();
    mls.provenance.training_files = files.to_vec();
    mls.provenance.date = now_utc();
    mls.provenance.subsample_cap = cfg.max_samples;
    let poly_motions = if cfg.poly_motions.is_empty() {
        cfg.motions.clone()
    } else {
        cfg.poly_motions.clone()
    };
    let ps = pool(trials, &poly_motions);
    let poly = PolyBaseline::fit(&ps.x, &ps.y).map_err(core)?;
    let record = TrainingRecord {
        files: files.to_vec(),
        motions: motions_used,
        poly_motions: if poly_motions.is_empty() {
            trials.iter().map(|t| t.motion.clone()).collect()
        } else {
            poly_motions
        },
        n_available: all.x.len(),
        n_used: s.x.len(),
        stride,
        max_samples: cfg.max_samples,
        selection: selection.into(),
        cv_scheme: cv.as_ref().map(|r| r.scheme.to_string()),
        cv_mse_rad2: cv.as_ref().map(|r| r.best_mse),
        grid_points: cv.as_ref().map(|r| r.points.len()),
        training_r2_mlssvr: r2_of(&mls, &s)?,
        training_r2_poly: r2_of(&poly, &ps)?,
        date: now_utc(),
    };
    let mut model = GirdleModel::new(mls, poly, cfg.filter_hz, FILTER_ORDER, record)?;
    model.doc.warnings = warned;
    Ok(TrainOutcome {
        model,
        params,
        search: cv,
    })
}

/// The hyper-parameters of `best` that lie on an edge of `grid` (an axis with at least two
/// values): `γ = 2^15 (largest)`, `p = 2^-15 (smallest)`, … (powers of two as such).
pub fn grid_edges(grid: &Grid, best: &MlsSvrParams) -> Vec<String> {
    let show = |v: f64| {
        let e = v.log2().round();
        if (2f64.powf(e) - v).abs() <= 1e-12 * v {
            format!("2^{e}")
        } else {
            format!("{v}")
        }
    };
    [
        ("γ", &grid.gamma, best.gamma),
        ("λ", &grid.lambda, best.lambda),
        ("p", &grid.p, best.p),
    ]
    .into_iter()
    .filter(|(_, axis, _)| axis.len() >= 2)
    .filter_map(|(name, axis, v)| {
        let lo = axis.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = axis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let side = if v == hi {
            "largest"
        } else if v == lo {
            "smallest"
        } else {
            return None;
        };
        Some(format!("{name} = {} ({side})", show(v)))
    })
    .collect()
}

/// Current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, no time-zone database).
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Reads angles files, reporting the first bad one with its name.
pub fn read_trials(paths: &[impl AsRef<Path>]) -> Result<Vec<AnglesTrial>> {
    paths
        .iter()
        .map(|p| AnglesTrial::read(p.as_ref()))
        .collect()
}

/// Reads angles files and names their motions with `map` when given (trials no pattern
/// matches keep the motion their file gives).
pub fn read_trials_mapped(
    paths: &[impl AsRef<Path>],
    map: Option<&crate::motion_map::MotionMap>,
) -> Result<Vec<AnglesTrial>> {
    let mut trials = read_trials(paths)?;
    if let Some(m) = map {
        m.apply(&mut trials);
    }
    Ok(trials)
}
