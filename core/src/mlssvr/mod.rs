//! MLS-SVR: multi-output least-squares support vector regression (Xu, An, Qiao, Zhu, Li 2013,
//! Pattern Recognition Letters 34(9):1078–1084), with the semantics of the author's MATLAB
//! toolbox (`MLSSVRTrain`, `MLSSVRPredict`, `GridMLSSVR`) and the paper's §3.1 (Eq. 1–6, read
//! with CONVENTIONS erratum 3).
//!
//! The girdle predictor maps x = [φpo, φaz] (humerus polar and azimuth angles, rad) to
//! y = [φed, φpr] (girdle elevation and protraction, rad) — CONVENTIONS erratum 2.
//!
//! ```
//! use freexo_core::mlssvr::{MlsSvr, GirdlePredictor};
//! let x: Vec<[f64; 2]> = (0..40).map(|i| [0.05 * i as f64, 0.5]).collect();
//! let y: Vec<[f64; 2]> = x.iter().map(|v| [0.1 * v[0].sin(), -0.05 * v[0]]).collect();
//! let model = MlsSvr::params().gamma(64.0).lambda(1.0).p(2.0).fit(&x, &y)?;
//! let [ed, pr] = model.predict_girdle([1.0, 0.5])?;
//! assert!((ed - 0.1 * 1f64.sin()).abs() < 1e-2 && (pr + 0.05).abs() < 1e-2);
//! # Ok::<(), freexo_core::Error>(())
//! ```
//!
//! Submodules: [`params`] (checked hyper-parameters), [`kernel`] (RBF and the vectorisable
//! exponential), [`solver`] (dense, Cholesky and eigen routes), [`grid`] (grid search with
//! cross-validation), [`persist`] (versioned JSON), [`predict`] (the allocation-free path),
//! [`surrogate`] (the certified Chebyshev table of the 1 ms tick), [`synthetic`] (a
//! deterministic girdle-rhythm generator for tests and benches).

pub mod grid;
pub mod kernel;
pub mod params;
pub mod persist;
pub mod predict;
pub mod solver;
pub mod surrogate;
pub mod synthetic;

use std::sync::{Arc, OnceLock};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

#[cfg(feature = "training")]
use crate::metrics;
use crate::{Error, Result};
#[cfg(feature = "training")]
pub use grid::GridSearch;
pub use grid::{CvRecord, FoldScheme, Grid, GridPoint, GridSearchResult};
pub use params::MlsSvrParams;
use predict::FastPredictor;
pub use solver::{SolveDiagnostics, SolverRoute};
pub use surrogate::{Certificate, CertifiedSurrogate, HUMERUS_BOX_RAD, SurrogateSettings};

/// Entry point of the MLS-SVR builder: `MlsSvr::params().gamma(..).lambda(..).p(..).fit(..)`.
#[derive(Debug, Clone, Copy)]
pub struct MlsSvr;

impl MlsSvr {
    /// Default hyper-parameters (γ = λ = p = 1), to be set with the builder methods.
    #[must_use]
    pub fn params() -> MlsSvrParams {
        MlsSvrParams::default()
    }
}

/// Predicts the shoulder-girdle angles from the humerus angles; implemented by
/// [`MlsSvrModel`] and the polynomial baseline [`PolyBaseline`](crate::poly::PolyBaseline).
pub trait GirdlePredictor {
    /// [φpo, φaz] (rad, CONVENTIONS "Humerus angles") → [φed, φpr] (rad). A non-finite input
    /// gives NaN outputs (a missing sample stays missing).
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when the model is not a 2-input, 2-output model.
    fn predict_girdle(&self, humerus_rad: [f64; 2]) -> Result<[f64; 2]>;

    /// [`predict_girdle`](Self::predict_girdle) over a slice of samples.
    ///
    /// # Errors
    /// As [`predict_girdle`](Self::predict_girdle).
    fn predict_girdle_batch(&self, humerus_rad: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
        humerus_rad
            .iter()
            .map(|x| self.predict_girdle(*x))
            .collect()
    }
}

/// A named channel (model input or output) with its unit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Channel {
    /// Name, e.g. `phi_po`.
    pub name: String,
    /// Unit, e.g. `rad`.
    pub unit: String,
}

impl Channel {
    /// A channel from name and unit.
    #[must_use]
    pub fn new(name: &str, unit: &str) -> Self {
        Self {
            name: name.to_owned(),
            unit: unit.to_owned(),
        }
    }

    /// The girdle predictor's inputs [φpo, φaz] in rad.
    #[must_use]
    pub fn girdle_inputs() -> Vec<Self> {
        vec![Self::new("phi_po", "rad"), Self::new("phi_az", "rad")]
    }

    /// The girdle predictor's outputs [φed, φpr] in rad.
    #[must_use]
    pub fn girdle_outputs() -> Vec<Self> {
        vec![Self::new("phi_ed", "rad"), Self::new("phi_pr", "rad")]
    }

    #[cfg(feature = "training")]
    fn generic(prefix: &str, count: usize) -> Vec<Self> {
        (0..count)
            .map(|i| Self::new(&format!("{prefix}{i}"), "1"))
            .collect()
    }
}

/// Input standardisation applied before the kernel: `x' = (x − mean) / scale`, per input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalisation {
    /// Per-input mean (input units).
    pub mean: Vec<f64>,
    /// Per-input scale (standard deviation, input units; 1 where the input is constant).
    pub scale: Vec<f64>,
}

/// Where a model came from. The caller fills files, date and the subsample cap; `fit` fills
/// the sample count and the training scores; the grid search fills `cv`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Provenance {
    /// Training files (as the caller names them).
    pub training_files: Vec<String>,
    /// Training date, a string given by the caller (core has no clock).
    pub date: String,
    /// Number of training samples (= support vectors).
    pub n_training_samples: usize,
    /// Cap on the training samples (uniform stride subsampling), if one was applied.
    pub subsample_cap: Option<usize>,
    /// Training R² (1 − SSE/SST) per output.
    pub training_r2: Vec<f64>,
    /// The cross-validation that chose the hyper-parameters, if any.
    pub cv: Option<CvRecord>,
}

/// A fitted MLS-SVR model: support vectors, α (n×m), b (m), hyper-parameters, channel names and
/// provenance. Immutable after fit; predictions never allocate on the single-sample path.
#[derive(Debug, Clone)]
pub struct MlsSvrModel {
    params: MlsSvrParams,
    support_vectors: DMatrix<f64>,
    alpha: DMatrix<f64>,
    b: DVector<f64>,
    normalisation: Option<Normalisation>,
    inputs: Vec<Channel>,
    outputs: Vec<Channel>,
    diagnostics: SolveDiagnostics,
    /// Caller-facing provenance record (files, date, scores, CV).
    pub provenance: Provenance,
    fast: FastPredictor,
    /// The certified surrogate, built on first use and shared by clones.
    surrogate: Arc<OnceLock<Option<CertifiedSurrogate>>>,
}

#[cfg(feature = "training")]
fn check_finite(field: &str, m: &DMatrix<f64>) -> Result<()> {
    if let Some((idx, v)) = m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        let (row, col) = (idx % m.nrows(), idx / m.nrows());
        return Err(Error::InvalidInput {
            field: format!("{field}[{row}][{col}]"),
            value: format!("{v}"),
            reason: "training data must be finite (drop missing samples first)".into(),
        });
    }
    Ok(())
}

#[cfg(feature = "training")]
pub(crate) fn check_dims(field: &str, x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<()> {
    if x.nrows() != y.nrows() {
        return Err(Error::ShapeMismatch {
            field: format!("{field} rows"),
            expected: format!("{} rows of y", y.nrows()),
            found: format!("{} rows of x", x.nrows()),
        });
    }
    if x.nrows() < 2 {
        return Err(Error::InvalidInput {
            field: format!("{field} rows"),
            value: x.nrows().to_string(),
            reason: "need at least 2 training samples".into(),
        });
    }
    if x.ncols() == 0 || x.ncols() > predict::MAX_INPUTS {
        return Err(Error::ShapeMismatch {
            field: format!("{field} input columns"),
            expected: format!("1..={}", predict::MAX_INPUTS),
            found: x.ncols().to_string(),
        });
    }
    if y.ncols() == 0 || y.ncols() > predict::MAX_OUTPUTS {
        return Err(Error::ShapeMismatch {
            field: format!("{field} output columns"),
            expected: format!("1..={}", predict::MAX_OUTPUTS),
            found: y.ncols().to_string(),
        });
    }
    check_finite("x", x)?;
    check_finite("y", y)
}

/// Rows of `[f64; N]` as an n×N matrix.
#[cfg(feature = "training")]
pub(crate) fn rows_to_matrix<const N: usize>(rows: &[[f64; N]]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), N, |i, j| rows[i][j])
}

#[cfg(feature = "training")]
impl Normalisation {
    fn fit(x: &DMatrix<f64>) -> Self {
        let n = x.nrows() as f64;
        let mean: Vec<f64> = x.column_iter().map(|c| c.sum() / n).collect();
        let scale = x
            .column_iter()
            .zip(&mean)
            .map(|(c, mu)| {
                let sd = (c.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n).sqrt();
                if sd > 0.0 { sd } else { 1.0 }
            })
            .collect();
        Self { mean, scale }
    }

    fn apply(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(x.nrows(), x.ncols(), |i, j| {
            (x[(i, j)] - self.mean[j]) / self.scale[j]
        })
    }
}

/// Fitting (training builds only: the `training` feature, on by default, off in the FMU).
#[cfg(feature = "training")]
impl MlsSvrParams {
    /// Fits the girdle predictor: `x` rows [φpo, φaz] (rad), `y` rows [φed, φpr] (rad). Uses
    /// the structured Cholesky route ([`SolverRoute::Cholesky`]).
    ///
    /// # Errors
    /// Invalid hyper-parameters, mismatched lengths, fewer than 2 samples, non-finite values
    /// ([`Error::InvalidInput`] naming the row and column), or a failed solve.
    pub fn fit(&self, x: &[[f64; 2]], y: &[[f64; 2]]) -> Result<MlsSvrModel> {
        let mut model = self.fit_matrix(
            &rows_to_matrix(x),
            &rows_to_matrix(y),
            SolverRoute::Cholesky,
        )?;
        model.inputs = Channel::girdle_inputs();
        model.outputs = Channel::girdle_outputs();
        Ok(model)
    }

    /// Fits a general model: `x` n×d (d ≤ [`predict::MAX_INPUTS`]), `y` n×m
    /// (m ≤ [`predict::MAX_OUTPUTS`]), on the given solver route. Channels are named `x0…`,
    /// `y0…` with unit `1` until [`MlsSvrModel::with_channels`] renames them.
    ///
    /// # Errors
    /// As [`fit`](Self::fit).
    pub fn fit_matrix(
        &self,
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        route: SolverRoute,
    ) -> Result<MlsSvrModel> {
        let params = self.check()?;
        check_dims("fit", x, y)?;
        let normalisation = params.standardise_inputs.then(|| Normalisation::fit(x));
        let xn = normalisation
            .as_ref()
            .map_or_else(|| x.clone(), |nm| nm.apply(x));
        let k = kernel::kernel_matrix(params.p, &xn, &xn);
        let sol = match route {
            SolverRoute::Dense => solver::solve_dense(&k, y, params.gamma, params.lambda)?,
            SolverRoute::Cholesky => solver::solve_cholesky(&k, y, params.gamma, params.lambda)?,
            SolverRoute::Eigen => solver::solve_eigen(&k, y, params.gamma, params.lambda)?,
        };
        let mut model = MlsSvrModel::from_parts(
            params,
            x.clone(),
            sol.alpha,
            sol.b,
            normalisation,
            Channel::generic("x", x.ncols()),
            Channel::generic("y", y.ncols()),
            sol.diagnostics,
            Provenance::default(),
        )?;
        let pred = model.predict(x)?;
        model.provenance.n_training_samples = x.nrows();
        model.provenance.training_r2 = (0..y.ncols())
            .map(|t| {
                metrics::score(y.column(t).as_slice(), pred.column(t).as_slice()).map(|s| s.r2)
            })
            .collect::<Result<_>>()?;
        Ok(model)
    }
}

impl MlsSvrModel {
    /// Assembles a model from its parts, checking shapes (used by fit and the JSON reader).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_parts(
        params: MlsSvrParams,
        support_vectors: DMatrix<f64>,
        alpha: DMatrix<f64>,
        b: DVector<f64>,
        normalisation: Option<Normalisation>,
        inputs: Vec<Channel>,
        outputs: Vec<Channel>,
        diagnostics: SolveDiagnostics,
        provenance: Provenance,
    ) -> Result<Self> {
        let (n, d, m) = (
            support_vectors.nrows(),
            support_vectors.ncols(),
            alpha.ncols(),
        );
        let shape = |field: &str, expected: String, found: String| Error::ShapeMismatch {
            field: field.into(),
            expected,
            found,
        };
        for (field, expected, found, what) in [
            ("alpha", n, alpha.nrows(), "rows (one per support vector)"),
            ("b", m, b.len(), "values (one per output)"),
            ("inputs", d, inputs.len(), "channels"),
            ("outputs", m, outputs.len(), "channels"),
        ] {
            if found != expected {
                return Err(shape(
                    field,
                    format!("{expected} {what}"),
                    found.to_string(),
                ));
            }
        }
        if !(1..=predict::MAX_INPUTS).contains(&d) || !(1..=predict::MAX_OUTPUTS).contains(&m) {
            return Err(shape(
                "support_vectors/alpha",
                format!(
                    "1..={} inputs, 1..={} outputs",
                    predict::MAX_INPUTS,
                    predict::MAX_OUTPUTS
                ),
                format!("{d} inputs, {m} outputs"),
            ));
        }
        if let Some(nm) = &normalisation {
            if nm.mean.len() != d || nm.scale.len() != d {
                return Err(shape(
                    "normalisation",
                    format!("{d} means and scales"),
                    format!("{} means, {} scales", nm.mean.len(), nm.scale.len()),
                ));
            }
            if let Some(s) = nm.scale.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
                return Err(Error::InvalidInput {
                    field: "normalisation.scale".into(),
                    value: s.to_string(),
                    reason: "must be finite and > 0".into(),
                });
            }
        }
        let (offset, inv_scale) = match &normalisation {
            Some(nm) => (nm.mean.clone(), nm.scale.iter().map(|s| 1.0 / s).collect()),
            None => (vec![0.0; d], vec![1.0; d]),
        };
        let sv_norm = DMatrix::from_fn(n, d, |i, k| {
            (support_vectors[(i, k)] - offset[k]) * inv_scale[k]
        });
        let sv_rows: Vec<f64> = sv_norm.transpose().as_slice().to_vec();
        let alpha_rows: Vec<f64> = alpha.transpose().as_slice().to_vec();
        let fast = FastPredictor::new(
            params.p,
            params.lambda,
            d,
            m,
            &sv_rows,
            &alpha_rows,
            b.as_slice(),
            offset,
            inv_scale,
        );
        Ok(Self {
            params,
            support_vectors,
            alpha,
            b,
            normalisation,
            inputs,
            outputs,
            diagnostics,
            provenance,
            fast,
            surrogate: Arc::default(),
        })
    }

    /// Renames the input and output channels (names and units).
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when the counts differ from the model's dimensions.
    pub fn with_channels(mut self, inputs: Vec<Channel>, outputs: Vec<Channel>) -> Result<Self> {
        if inputs.len() != self.dim_in() || outputs.len() != self.dim_out() {
            return Err(Error::ShapeMismatch {
                field: "channels".into(),
                expected: format!("{} inputs, {} outputs", self.dim_in(), self.dim_out()),
                found: format!("{} inputs, {} outputs", inputs.len(), outputs.len()),
            });
        }
        self.inputs = inputs;
        self.outputs = outputs;
        Ok(self)
    }

    /// The hyper-parameters the model was fitted with.
    #[must_use]
    pub fn params(&self) -> MlsSvrParams {
        self.params
    }
    /// Input dimension d.
    #[must_use]
    pub fn dim_in(&self) -> usize {
        self.support_vectors.ncols()
    }
    /// Output dimension m.
    #[must_use]
    pub fn dim_out(&self) -> usize {
        self.alpha.ncols()
    }
    /// Number of support vectors n (every training sample is one).
    #[must_use]
    pub fn n_support_vectors(&self) -> usize {
        self.support_vectors.nrows()
    }
    /// Support vectors, n×d, in input units (before any normalisation).
    #[must_use]
    pub fn support_vectors(&self) -> &DMatrix<f64> {
        &self.support_vectors
    }
    /// Lagrange multipliers α, n×m (the toolbox's `alpha`).
    #[must_use]
    pub fn alpha(&self) -> &DMatrix<f64> {
        &self.alpha
    }
    /// Biases b, one per output (output units).
    #[must_use]
    pub fn bias(&self) -> &DVector<f64> {
        &self.b
    }
    /// The input normalisation, if the model standardises inputs.
    #[must_use]
    pub fn normalisation(&self) -> Option<&Normalisation> {
        self.normalisation.as_ref()
    }
    /// Input channels.
    #[must_use]
    pub fn inputs(&self) -> &[Channel] {
        &self.inputs
    }
    /// Output channels.
    #[must_use]
    pub fn outputs(&self) -> &[Channel] {
        &self.outputs
    }
    /// Solver route and condition estimate of the fit.
    #[must_use]
    pub fn diagnostics(&self) -> SolveDiagnostics {
        self.diagnostics
    }

    /// Predicts one sample without allocating: `x` has d values (input units), `out` receives
    /// m values (output units). A non-finite input gives NaN outputs. This is the only
    /// prediction path: every other predict method calls it.
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when `x.len() != d` or `out.len() != m`.
    #[inline]
    pub fn predict_into(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        if x.len() != self.dim_in() || out.len() != self.dim_out() {
            return Err(Error::ShapeMismatch {
                field: "predict_into".into(),
                expected: format!("x of {} values, out of {}", self.dim_in(), self.dim_out()),
                found: format!("x of {} values, out of {}", x.len(), out.len()),
            });
        }
        if x.iter().any(|v| !v.is_finite()) {
            out.fill(f64::NAN);
            return Ok(());
        }
        self.fast.predict_one(x, out);
        Ok(())
    }

    /// The certified surrogate of a 2 → 2 girdle model ([`surrogate`],
    /// [`SurrogateSettings::girdle`]: the humerus angles' whole range), built on the first call (at most a second of exact predictions;
    /// tens of milliseconds for the shipped model) and shared by every clone of this model
    /// made after or before it. `None` when the model is not 2 → 2 or no table meets the
    /// tolerance.
    #[must_use]
    pub fn girdle_surrogate(&self) -> Option<&CertifiedSurrogate> {
        self.surrogate
            .get_or_init(|| CertifiedSurrogate::build(self, &SurrogateSettings::girdle()))
            .as_ref()
    }

    /// The girdle prediction of the 1 ms tick: [`girdle_surrogate`](Self::girdle_surrogate)
    /// inside its certified box (within its certified tolerance, 5e-7 rad, of the exact
    /// prediction), [`predict_into`](Self::predict_into) everywhere else (non-finite inputs
    /// included, which give NaN). [φpo, φaz] → [φed, φpr], rad.
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when the model is not 2 → 2.
    #[inline]
    pub fn predict_girdle_certified(&self, humerus_rad: [f64; 2]) -> Result<[f64; 2]> {
        if let Some(y) = self.girdle_surrogate().and_then(|s| s.predict(humerus_rad)) {
            return Ok(y);
        }
        let mut out = [0.0; 2];
        self.predict_into(&humerus_rad, &mut out)?;
        Ok(out)
    }

    /// Predicts every row of `x` (n×d) into an n×m matrix.
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when `x` does not have d columns.
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        if x.ncols() != self.dim_in() {
            return Err(Error::ShapeMismatch {
                field: "predict x columns".into(),
                expected: self.dim_in().to_string(),
                found: x.ncols().to_string(),
            });
        }
        let (d, m) = (self.dim_in(), self.dim_out());
        let mut out = DMatrix::zeros(x.nrows(), m);
        let mut xi = [0.0; predict::MAX_INPUTS];
        let mut yi = [0.0; predict::MAX_OUTPUTS];
        for i in 0..x.nrows() {
            for k in 0..d {
                xi[k] = x[(i, k)];
            }
            self.predict_into(&xi[..d], &mut yi[..m])?;
            for t in 0..m {
                out[(i, t)] = yi[t];
            }
        }
        Ok(out)
    }
}

impl GirdlePredictor for MlsSvrModel {
    fn predict_girdle(&self, humerus_rad: [f64; 2]) -> Result<[f64; 2]> {
        let mut out = [0.0; 2];
        self.predict_into(&humerus_rad, &mut out)?;
        Ok(out)
    }
}
