//! The trained model file written by `freexo train` and read by `evaluate`, `ik` and the FMU
//! tool chain: one versioned JSON document holding the MLS-SVR model (the core's
//! `freexo-mlssvr` document, embedded verbatim under `mlssvr`), the refitted polynomial
//! baseline, the zero-phase filter setting for offline predictions and the training record.

use crate::{Error, Result};
use freexo_core::{GirdlePredictor, MlsSvrModel, PolyBaseline};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `format` tag of the model file.
pub const FORMAT: &str = "freexo-girdle-model";
/// Version this build writes and reads.
pub const VERSION: u32 = 1;

/// How the model was trained (all of it recorded in the file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// Training files, as given on the command line.
    pub files: Vec<String>,
    /// Motions the MLS-SVR was trained on.
    pub motions: Vec<String>,
    /// Motions the polynomial baseline was fitted on.
    pub poly_motions: Vec<String>,
    /// Finite samples available before subsampling.
    pub n_available: usize,
    /// Samples used (= support vectors).
    pub n_used: usize,
    /// Uniform stride applied across the concatenated training trials.
    pub stride: usize,
    /// The `--max-samples` cap.
    pub max_samples: Option<usize>,
    /// `grid` or `fixed`.
    pub selection: String,
    /// Cross-validation scheme (as the core prints it), when a grid search ran.
    pub cv_scheme: Option<String>,
    /// CV MSE of the chosen point, rad².
    pub cv_mse_rad2: Option<f64>,
    /// Grid points searched.
    pub grid_points: Option<usize>,
    /// Training R² [φed, φpr] of the MLS-SVR.
    pub training_r2_mlssvr: [f64; 2],
    /// Training R² [φed, φpr] of the polynomial on its own fitting data.
    pub training_r2_poly: [f64; 2],
    /// Date of training (UTC, RFC 3339-like), from the system clock.
    pub date: String,
}

/// The model file document.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelDocument {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The MLS-SVR document (`freexo-mlssvr`, see `freexo_core::mlssvr::persist`).
    pub mlssvr: serde_json::Value,
    /// The polynomial baseline (Eq. 19–20 form, refitted).
    pub polynomial: PolyBaseline,
    /// Cutoff of the zero-phase Butterworth low-pass applied to offline predictions, Hz; `None`
    /// = off. (The FMU uses a causal filter instead: CONVENTIONS erratum 7.)
    pub filter_hz: Option<f64>,
    /// Butterworth order of that filter (applied forward and backward).
    pub filter_order: usize,
    /// How it was trained.
    pub training: TrainingRecord,
    /// The fallbacks and degraded methods of the training ([`crate::warnings::Warning`]
    /// messages: subsampling, a reduced grid, an optimum on the grid's edge, the fold
    /// scheme); empty for files written before they were recorded.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// A loaded model: the predictors ready to use and the document they came from.
#[derive(Debug, Clone)]
pub struct GirdleModel {
    /// The MLS-SVR predictor.
    pub mlssvr: MlsSvrModel,
    /// The polynomial baseline.
    pub polynomial: PolyBaseline,
    /// The whole document.
    pub doc: ModelDocument,
}

/// Which of a model file's two predictors to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Predictor {
    /// The MLS-SVR predictor (the paper's model).
    MlsSvr,
    /// The polynomial baseline (Eq. 19–20).
    Polynomial,
}

impl std::str::FromStr for Predictor {
    type Err = String;

    /// `mlssvr` or `polynomial`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "mlssvr" | "mls-svr" | "mls_svr" => Ok(Predictor::MlsSvr),
            "polynomial" | "poly" => Ok(Predictor::Polynomial),
            _ => Err(format!(
                "predictor = {s:?}: expected \"mlssvr\" or \"polynomial\""
            )),
        }
    }
}

fn model_err(path: &Path, field: &str, value: String, reason: String) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        field: field.into(),
        value,
        reason,
    }
}

impl GirdleModel {
    /// Builds the document from fitted predictors.
    pub fn new(
        mlssvr: MlsSvrModel,
        polynomial: PolyBaseline,
        filter_hz: Option<f64>,
        filter_order: usize,
        training: TrainingRecord,
    ) -> Result<GirdleModel> {
        let text = mlssvr.to_json_string().map_err(|source| Error::Core {
            path: "model".into(),
            source,
        })?;
        let value = serde_json::from_str(&text).expect("the core writes valid JSON");
        Ok(GirdleModel {
            doc: ModelDocument {
                format: FORMAT.into(),
                version: VERSION,
                mlssvr: value,
                polynomial: polynomial.clone(),
                filter_hz,
                filter_order,
                training,
                warnings: Vec::new(),
            },
            mlssvr,
            polynomial,
        })
    }

    /// Girdle angles `[φed, φpr]` (rad) predicted from humerus angles `[φpo, φaz]` (rad)
    /// by `predictor`, unfiltered, one per input row; `path` names the data in errors.
    pub fn predict(
        &self,
        predictor: Predictor,
        humerus_rad: &[[f64; 2]],
        path: &Path,
    ) -> Result<Vec<[f64; 2]>> {
        match predictor {
            Predictor::MlsSvr => self.mlssvr.predict_girdle_batch(humerus_rad),
            Predictor::Polynomial => self.polynomial.predict_girdle_batch(humerus_rad),
        }
        .map_err(|source| Error::Core {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Pretty JSON of the document.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.doc).expect("serialisable")
    }

    /// Reads a model file: checks `format` and `version` first (clear error for another
    /// version), then the embedded MLS-SVR document (the core's checks).
    pub fn read(path: &Path) -> Result<GirdleModel> {
        // Bytes, not a string: a file that is not UTF-8 (a Parquet file given by mistake) is a
        // JSON error naming the file, like any other content that is not a model.
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let v: serde_json::Value = serde_json::from_slice(&bytes)
            .map_err(|e| model_err(path, "json", format!("line {}", e.line()), e.to_string()))?;
        let format = v
            .get("format")
            .and_then(|f| f.as_str())
            .unwrap_or("(absent)");
        if format != FORMAT {
            return Err(model_err(
                path,
                "format",
                format.into(),
                format!("expected \"{FORMAT}\" (a model written by `freexo train`)"),
            ));
        }
        let version = v.get("version").and_then(|f| f.as_u64());
        if version != Some(VERSION as u64) {
            return Err(model_err(
                path,
                "version",
                version.map_or("(absent)".into(), |v| v.to_string()),
                format!("this build reads model version {VERSION}"),
            ));
        }
        let doc: ModelDocument = serde_json::from_value(v)
            .map_err(|e| model_err(path, "document", "json".into(), e.to_string()))?;
        let mlssvr =
            MlsSvrModel::from_json_str(&doc.mlssvr.to_string()).map_err(|source| Error::Core {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(GirdleModel {
            mlssvr,
            polynomial: doc.polynomial.clone(),
            doc,
        })
    }
}
