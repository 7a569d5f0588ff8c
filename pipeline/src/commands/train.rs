//! `freexo train <angles.parquet>... -o model.json`: MLS-SVR + polynomial baseline.

use crate::experiment::io::write_bytes;
use crate::experiment::training::{CvKind, TrainConfig, train};
use freexo_core::mlssvr::{Grid, MlsSvrParams};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `freexo train`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Angles Parquet files (`freexo angles` output), one trial each, or folders of them
    /// (searched recursively; `--subject` / `--session` select by the files' metadata).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output model file (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Grid search over GridMLSSVR's grid (the default when no γ, λ, p are given).
    #[arg(long, conflicts_with_all = ["gamma", "lambda", "p"])]
    pub grid: bool,
    /// Fixed γ (error penalty); needs --lambda and --p.
    #[arg(long, requires_all = ["lambda", "p"])]
    pub gamma: Option<f64>,
    /// Fixed λ (per-output regulariser).
    #[arg(long, requires_all = ["gamma", "p"])]
    pub lambda: Option<f64>,
    /// Fixed p (RBF width, rad⁻²).
    #[arg(long, requires_all = ["gamma", "lambda"])]
    pub p: Option<f64>,
    /// Cross-validation folds: grouped (leave one trial out; time blocks for one trial) or the
    /// toolbox's shuffled k-fold.
    #[arg(long, value_enum, default_value = "grouped")]
    pub cv: CvKind,
    /// Folds for k-fold and time blocks.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Seed of the shuffled k-fold.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Cap on training samples (uniform stride across trials); 0 = no cap.
    #[arg(long, default_value_t = 2000)]
    pub max_samples: usize,
    /// Zero-phase low-pass cutoff for predictions, Hz (recorded in the model).
    #[arg(long, default_value_t = 15.0)]
    pub filter_hz: f64,
    /// No low-pass filter on predictions.
    #[arg(long)]
    pub no_filter: bool,
    /// Motions named by the user (`--motion-map`), used by --motions and --poly-motions.
    #[command(flatten)]
    pub motion_map: crate::motion_map::MotionMapArg,
    /// Which trials of the inputs (files or folders of angles files) to read, by the
    /// recordings' own subject and session.
    #[command(flatten)]
    pub study: crate::motion_map::StudyArg,
    /// Motions to train the MLS-SVR on (comma-separated; default: all inputs).
    #[arg(long, value_delimiter = ',')]
    pub motions: Vec<String>,
    /// Motions to fit the polynomial baseline on (default: as --motions). The paper refits it
    /// on touching head.
    #[arg(long, value_delimiter = ',')]
    pub poly_motions: Vec<String>,
    /// Custom grid: γ values (comma-separated) — with --grid-lambda and --grid-p.
    #[arg(long, value_delimiter = ',', requires_all = ["grid_lambda", "grid_p"])]
    pub grid_gamma: Vec<f64>,
    /// Custom grid: λ values.
    #[arg(long, value_delimiter = ',', requires_all = ["grid_gamma", "grid_p"])]
    pub grid_lambda: Vec<f64>,
    /// Custom grid: p values.
    #[arg(long, value_delimiter = ',', requires_all = ["grid_gamma", "grid_lambda"])]
    pub grid_p: Vec<f64>,
}

impl Args {
    /// The validated training configuration.
    pub fn config(&self) -> anyhow::Result<TrainConfig> {
        let fixed = match (self.gamma, self.lambda, self.p) {
            (Some(g), Some(l), Some(p)) => {
                Some(MlsSvrParams::default().gamma(g).lambda(l).p(p).check()?)
            }
            _ => None,
        };
        let grid = if self.grid_gamma.is_empty() {
            Grid::toolbox()
        } else {
            Grid::new(
                self.grid_gamma.clone(),
                self.grid_lambda.clone(),
                self.grid_p.clone(),
            )?
        };
        if self.folds < 2 {
            anyhow::bail!("--folds = {}: need at least 2", self.folds);
        }
        let cutoff_ok = self.filter_hz.is_finite() && self.filter_hz > 0.0;
        if !self.no_filter && !cutoff_ok {
            anyhow::bail!("--filter-hz = {}: must be finite and > 0", self.filter_hz);
        }
        Ok(TrainConfig {
            fixed,
            grid,
            cv: self.cv,
            folds: self.folds,
            seed: self.seed,
            max_samples: (self.max_samples > 0).then_some(self.max_samples),
            filter_hz: (!self.no_filter).then_some(self.filter_hz),
            motions: self.motions.clone(),
            poly_motions: self.poly_motions.clone(),
        })
    }
}

/// Runs `freexo train`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let cfg = args.config()?;
    let map = args.motion_map.map()?;
    let inputs = args.study.select(&args.inputs)?;
    let trials = crate::experiment::training::read_trials_mapped(&inputs, map.as_ref())?;
    let files: Vec<String> = inputs.iter().map(|p| p.display().to_string()).collect();
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("grid search {bar:40} {pos}/{len} (p, fold) {eta}")
            .expect("valid template"),
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let out = train(&trials, &files, &cfg, &progress)?;
    bar.finish_and_clear();
    write_bytes(&args.output, out.model.to_json().as_bytes())?;
    let r = &out.model.doc.training;
    println!(
        "MLS-SVR: γ = {}, λ = {}, p = {} rad⁻² ({}), {} support vectors (of {} samples, stride {})",
        out.params.gamma,
        out.params.lambda,
        out.params.p,
        r.selection,
        r.n_used,
        r.n_available,
        r.stride
    );
    if let (Some(s), Some(mse)) = (&r.cv_scheme, r.cv_mse_rad2) {
        println!(
            "CV ({s}, {} grid points): MSE {mse:.3e} rad² (RMSE {:.4} rad)",
            r.grid_points.unwrap_or(0),
            mse.sqrt()
        );
    }
    if let Some(g) = &out.search {
        let mut ps: Vec<f64> = g.points.iter().map(|pt| pt.p).collect();
        ps.sort_by(f64::total_cmp);
        ps.dedup();
        println!(
            "grid search: {} folds, {} of {} (fold, p) kernels on the low-rank route, {} of {} (point, fold) solves redone on the Cholesky route (ill-conditioned), largest condition estimate {:.1e}",
            g.n_folds,
            g.n_low_rank,
            g.n_folds * ps.len(),
            g.n_cholesky_fallbacks,
            g.points.len() * g.n_folds,
            g.max_condition
        );
    }
    println!(
        "training R²: MLS-SVR φed {:.4}, φpr {:.4}; polynomial φed {:.4}, φpr {:.4} (on {})",
        r.training_r2_mlssvr[0],
        r.training_r2_mlssvr[1],
        r.training_r2_poly[0],
        r.training_r2_poly[1],
        r.poly_motions.join(", ")
    );
    println!("model: {}", args.output.display());
    for w in &out.model.doc.warnings {
        eprintln!("warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}
