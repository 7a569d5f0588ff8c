//! `freexo evaluate` logic: predict each trial with both models, low-pass the predictions
//! (zero-phase, cutoff from the model) as in the paper, and score per trial and per motion.

use super::angles::AnglesTrial;
use super::frames::{EvaluateSummary, PredictionFrames, SUMMARY_VERSION, Score, ScoreRow};
use super::model_file::{GirdleModel, Predictor};
use crate::{Error, Result};
use freexo_core::Butterworth;

/// Zero-phase low-pass of a series with gaps: each contiguous run of finite samples longer
/// than the filter's padding is filtered on its own; shorter runs and NaNs are left as they are.
pub fn filtfilt_runs(filter: &Butterworth, x: &[f64]) -> Vec<f64> {
    let pad = 3 * filter.a.len().max(filter.b.len());
    let mut out = x.to_vec();
    let mut i = 0;
    while i < x.len() {
        if !x[i].is_finite() {
            i += 1;
            continue;
        }
        let j = (i..x.len()).find(|&j| !x[j].is_finite()).unwrap_or(x.len());
        if j - i > pad
            && let Ok(y) = filter.filtfilt(&x[i..j])
        {
            out[i..j].copy_from_slice(&y);
        }
        i = j;
    }
    out
}

/// The frames of `humerus` ([φpo, φaz], rad) outside the model's training box (the MLS-SVR's
/// support vectors' box, [`freexo_core::controller::RhythmExtension::contains`]).
pub struct BoxExit {
    /// Frames outside the box.
    pub frames: usize,
    /// Frames with finite humerus angles.
    pub total: usize,
    /// The box's lower corner [φpo, φaz], rad.
    pub lo_rad: [f64; 2],
    /// The box's upper corner [φpo, φaz], rad.
    pub hi_rad: [f64; 2],
}

/// [`BoxExit`] of `humerus` for `model`, when at least one frame is outside (`None` when none
/// is, or the model has no support box).
pub fn outside_training_box(model: &GirdleModel, humerus: &[[f64; 2]]) -> Option<BoxExit> {
    let (lo_rad, hi_rad) = freexo_core::mlssvr::surrogate::support_box(&model.mlssvr)?;
    let training_box = freexo_core::controller::RhythmExtension {
        lo_rad,
        hi_rad,
        pole_rad: [f64::NAN; 2],
    };
    let finite = humerus.iter().filter(|x| x.iter().all(|v| v.is_finite()));
    let (total, frames) = finite.fold((0, 0), |(n, out), x| {
        (n + 1, out + usize::from(!training_box.contains(*x)))
    });
    (frames > 0).then_some(BoxExit {
        frames,
        total,
        lo_rad,
        hi_rad,
    })
}

/// Predicts one trial with both models; `filter_hz` (None = off) low-passes the predictions.
pub fn predict_trial(
    model: &GirdleModel,
    trial: &AnglesTrial,
    filter_hz: Option<f64>,
) -> Result<PredictionFrames> {
    let core = |source| Error::Core {
        path: trial.path.clone(),
        source,
    };
    let mls = model.predict(Predictor::MlsSvr, &trial.humerus, &trial.path)?;
    let poly = model.predict(Predictor::Polynomial, &trial.humerus, &trial.path)?;
    let col = |v: &[[f64; 2]], k: usize| -> Vec<f64> { v.iter().map(|r| r[k]).collect() };
    let mut p = PredictionFrames {
        trial: trial.trial.clone(),
        motion: trial.motion.clone(),
        frame: trial.frame.clone(),
        time_s: trial.time_s.clone(),
        phi_po: col(&trial.humerus, 0),
        phi_az: col(&trial.humerus, 1),
        phi_ed: col(&trial.girdle, 0),
        phi_pr: col(&trial.girdle, 1),
        mls_ed: col(&mls, 0),
        mls_pr: col(&mls, 1),
        poly_ed: col(&poly, 0),
        poly_pr: col(&poly, 1),
        warnings: Vec::new(),
    };
    if let Some(b) = outside_training_box(model, &trial.humerus) {
        crate::warnings::push(
            &mut p.warnings,
            crate::warnings::Warning::EvalExtrapolation {
                frames: b.frames,
                total: b.total,
                lo_rad: b.lo_rad,
                hi_rad: b.hi_rad,
            },
        );
    }
    if let Some(hz) = filter_hz {
        let f = Butterworth::low_pass(model.doc.filter_order, hz, trial.rate_hz()).map_err(core)?;
        for v in [&mut p.mls_ed, &mut p.mls_pr, &mut p.poly_ed, &mut p.poly_pr] {
            *v = filtfilt_runs(&f, v);
        }
    }
    Ok(p)
}

/// Scores one output (core metrics: R² = 1 − SSE/SST, RMSE, max abs; NaN-aware).
pub fn score(truth: &[f64], pred: &[f64]) -> Score {
    match freexo_core::score(truth, pred) {
        Ok(s) => Score {
            n: s.n_used,
            dropped: s.n_dropped,
            r2: s.r2,
            rmse_rad: s.rmse,
            max_abs_rad: s.max_abs_error,
        },
        Err(_) => Score {
            n: 0,
            dropped: truth.len(),
            r2: f64::NAN,
            rmse_rad: f64::NAN,
            max_abs_rad: f64::NAN,
        },
    }
}

fn rows_for(trial: Option<String>, motion: &str, frames: &[&PredictionFrames]) -> Vec<ScoreRow> {
    let cat = |f: &dyn Fn(&PredictionFrames) -> &Vec<f64>| -> Vec<f64> {
        frames.iter().flat_map(|p| f(p).iter().copied()).collect()
    };
    let (ed, pr) = (cat(&|p| &p.phi_ed), cat(&|p| &p.phi_pr));
    vec![
        ScoreRow {
            trial: trial.clone(),
            motion: motion.into(),
            model: "mls_svr".into(),
            phi_ed: score(&ed, &cat(&|p| &p.mls_ed)),
            phi_pr: score(&pr, &cat(&|p| &p.mls_pr)),
        },
        ScoreRow {
            trial,
            motion: motion.into(),
            model: "polynomial".into(),
            phi_ed: score(&ed, &cat(&|p| &p.poly_ed)),
            phi_pr: score(&pr, &cat(&|p| &p.poly_pr)),
        },
    ]
}

/// The summary of evaluated trials: per trial and per motion (trials of a motion pooled).
pub fn summarise(
    frames: &[PredictionFrames],
    model_path: &str,
    filter_hz: Option<f64>,
    prediction_files: Vec<String>,
) -> EvaluateSummary {
    let trials = frames
        .iter()
        .flat_map(|p| rows_for(Some(p.trial.clone()), &p.motion, &[p]))
        .collect();
    let mut motions: Vec<String> = Vec::new();
    for p in frames {
        if !motions.contains(&p.motion) {
            motions.push(p.motion.clone());
        }
    }
    let motions = motions
        .iter()
        .flat_map(|m| {
            let of: Vec<&PredictionFrames> = frames.iter().filter(|p| &p.motion == m).collect();
            rows_for(None, m, &of)
        })
        .collect();
    EvaluateSummary {
        kind: "evaluate".into(),
        version: SUMMARY_VERSION,
        model: model_path.into(),
        filter_hz,
        trials,
        motions,
        prediction_files,
        warnings: frames
            .iter()
            .flat_map(|p| p.warnings.iter().map(move |w| format!("{}: {w}", p.trial)))
            .collect(),
    }
}
