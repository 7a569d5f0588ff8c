//! The seam between the FMU glue and `freexo-core`: the controller types, resource loading,
//! the shipped defaults and the deterministic default MLS-SVR model.
//!
//! `instance.rs` and `xtask` only use the names here, so the FMU has one place that knows how
//! resources become a [`Controller`].

use freexo_core::controller::synthetic_adl_trajectory;
pub use freexo_core::controller::{
    Controller, ControllerConfig, ControllerState, TickInput, TickOutput,
};
pub use freexo_core::ik::Termination;
use freexo_core::mlssvr::{MlsSvrModel, synthetic};
use freexo_core::model::FREE_DEFAULT_TOML;
use freexo_core::{Joints, KinematicModel, kinematics};

/// Default file name of the MLS-SVR model in resources/ (the `model_file` parameter's start).
pub const MODEL_FILE: &str = "mlssvr.json";
/// Default file name of the kinematic model in resources/ (the `kinematics_file` start).
pub const KINEMATICS_FILE: &str = "kinematics.toml";

/// The shipped girdle model: the model file `freexo demo` trains on the committed synthetic
/// sample (`scripts/demo.sh` writes it to `target/demo/model.json`; a `freexo-girdle-model`
/// document), committed as `fmu/resources/girdle-model.json`. The FMU uses its `mlssvr` member;
/// `tests/python/test_shipped_model.py` retrains it from the sample and compares.
pub const SHIPPED_MODEL_DOCUMENT: &str = include_str!("../resources/girdle-model.json");

/// Defaults of the shipped model: solver settings and the home pose.
#[derive(Debug, Clone)]
pub struct Defaults {
    /// Default settings, with the default kinematic model's joint limits.
    pub config: ControllerConfig,
    /// Home joint angles (all 0, clamped into the limits), rad.
    pub home_theta_rad: [f64; 7],
    /// Wrist-centre position at the home pose, base frame, m.
    pub home_position_m: [f64; 3],
    /// Wrist orientation at the home pose, unit quaternion (w, x, y, z), base frame.
    pub home_quaternion_wxyz: [f64; 4],
}

/// Error of [`load`] and [`check_model`]: the message names the file and the problem.
#[derive(Debug)]
pub struct LoadError(pub String);

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Builds a controller from the kinematic model file's text (TOML, see
/// `freexo_core::model`), the MLS-SVR model file's text (JSON, see `freexo_core::mlssvr`) and
/// the settings.
pub fn load(
    kinematics_text: &str,
    model_text: &str,
    config: ControllerConfig,
) -> Result<Controller, LoadError> {
    let model = KinematicModel::from_toml_str(kinematics_text)
        .map_err(|e| LoadError(format!("kinematic model: {e}")))?;
    let predictor = MlsSvrModel::from_json_str(model_text)
        .map_err(|e| LoadError(format!("MLS-SVR model: {e}")))?;
    Controller::new(&model, predictor, config).map_err(|e| LoadError(format!("controller: {e}")))
}

/// The defaults of the shipped (default) kinematic model.
pub fn defaults() -> Defaults {
    let model = KinematicModel::free_default();
    let config = ControllerConfig::for_model(&model);
    let home = model.clamp_to_limits(&Joints::zeros());
    let mut data = kinematics::Data::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &home);
    let pose = data.wrist_pose();
    let p = pose.translation.vector;
    let q = pose.rotation.quaternion();
    Defaults {
        config,
        home_theta_rad: std::array::from_fn(|i| home[i]),
        home_position_m: [p.x, p.y, p.z],
        home_quaternion_wxyz: [q.w, q.i, q.j, q.k],
    }
}

/// The MLS-SVR document (JSON text) inside a model file's text: a bare `freexo-mlssvr`
/// document is returned as is; a `freexo train` / `freexo demo` model file
/// (`format: "freexo-girdle-model"`) gives its `mlssvr` member. Errors name the problem.
pub fn mlssvr_text(model_file_text: &str) -> Result<String, LoadError> {
    let v: serde_json::Value = serde_json::from_str(model_file_text)
        .map_err(|e| LoadError(format!("model file is not JSON: {e}")))?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some("freexo-girdle-model") => v
            .get("mlssvr")
            .map(|m| m.to_string())
            .ok_or_else(|| LoadError("freexo-girdle-model file without an `mlssvr` member".into())),
        _ => Ok(model_file_text.to_owned()),
    }
}

/// The default resources: `(file name in resources/, contents)`: the default kinematic model
/// (`core/models/free.toml` verbatim) and the MLS-SVR part of [`SHIPPED_MODEL_DOCUMENT`].
pub fn default_resources() -> Vec<(String, String)> {
    let model = mlssvr_text(SHIPPED_MODEL_DOCUMENT)
        .expect("the committed shipped model is a freexo-girdle-model file (tested)");
    vec![
        (KINEMATICS_FILE.into(), FREE_DEFAULT_TOML.into()),
        (MODEL_FILE.into(), model),
    ]
}

/// A controller on the default resources and the default settings (what a freshly
/// instantiated FMU runs; benches and tests compare against it).
pub fn default_controller() -> Result<Controller, LoadError> {
    let res = default_resources();
    let text = |name: &str| {
        res.iter()
            .find(|(f, _)| f == name)
            .map(|(_, t)| t.as_str())
            .ok_or_else(|| LoadError(format!("no default resource {name}")))
    };
    load(text(KINEMATICS_FILE)?, text(MODEL_FILE)?, defaults().config)
}

/// Checks a user-supplied MLS-SVR model file's text (`cargo xtask fmu --model`); returns its
/// support-vector count.
pub fn check_model(model_text: &str) -> Result<usize, LoadError> {
    let m = MlsSvrModel::from_json_str(model_text).map_err(|e| LoadError(e.to_string()))?;
    if m.dim_in() != 2 || m.dim_out() != 2 {
        return Err(LoadError(format!(
            "model has {} inputs and {} outputs; the FMU needs 2 -> 2 ([phi_po, phi_az] -> [phi_ed, phi_pr])",
            m.dim_in(),
            m.dim_out()
        )));
    }
    Ok(m.n_support_vectors())
}

/// One line describing a resource file (for the documentation page).
pub fn describe_resource(name: &str, text: &str) -> String {
    match name {
        MODEL_FILE => match MlsSvrModel::from_json_str(text) {
            Ok(m) => {
                let h = m.params();
                let prov = &m.provenance;
                let files: Vec<&str> = prov
                    .training_files
                    .iter()
                    .map(|f| f.rsplit('/').next().unwrap_or(f))
                    .collect();
                format!(
                    "MLS-SVR girdle model, {} support vectors, (gamma, lambda, p) = ({}, {}, {}), \
                     trained {} on {} (training R^2 {:?})",
                    m.n_support_vectors(),
                    h.gamma,
                    h.lambda,
                    h.p,
                    prov.date,
                    files.join(", "),
                    prov.training_r2
                )
            }
            Err(e) => format!("MLS-SVR model (unreadable: {e})"),
        },
        KINEMATICS_FILE => "exoskeleton kinematic model (TOML; core/models/free.toml)".into(),
        _ => "resource".into(),
    }
}

/// The synthetic ADL motion sampled per tick for `duration_s` (both ends included):
/// [`synthetic_adl_trajectory`] on the default kinematic model with the synthetic rhythm.
fn adl(duration_s: f64) -> (Vec<Joints>, Vec<nalgebra::Isometry3<f64>>) {
    let model = KinematicModel::free_default();
    let tick = crate::vars::TICK_S;
    synthetic_adl_trajectory(&model, duration_s + tick, tick, synthetic::girdle_rhythm)
}

/// The synthetic ADL wrist trajectory: one row `[px, py, pz, qw, qx, qy, qz]` (m, unit
/// quaternion, base frame) per tick for `duration_s` (both ends included), from
/// [`synthetic_adl_trajectory`] on the default kinematic model with the synthetic rhythm.
pub fn adl_trajectory_rows(duration_s: f64) -> Vec<[f64; 7]> {
    adl(duration_s)
        .1
        .iter()
        .map(|p| {
            let t = p.translation.vector;
            let q = p.rotation.quaternion();
            [t.x, t.y, t.z, q.w, q.i, q.j, q.k]
        })
        .collect()
}

/// The joint angles θ1..θ7 (rad) of the same ADL motion, one row per tick: the commands the
/// plant FMU's tests are fed.
pub fn adl_theta_rows(duration_s: f64) -> Vec<[f64; 7]> {
    adl(duration_s)
        .0
        .iter()
        .map(|q| std::array::from_fn(|i| q[i]))
        .collect()
}

/// Rows as CSV with a `time` column (s, one tick per row) and the given column names, every
/// number in its shortest round-trip form.
pub fn rows_csv(columns: &[&str], rows: &[[f64; 7]]) -> String {
    let mut s = String::from("time");
    for c in columns {
        s.push(',');
        s.push_str(c);
    }
    s.push('\n');
    for (k, r) in rows.iter().enumerate() {
        s.push_str(&format!("{:?}", k as f64 * crate::vars::TICK_S));
        for x in r {
            s.push_str(&format!(",{x:?}"));
        }
        s.push('\n');
    }
    s
}

/// [`adl_trajectory_rows`] as CSV (`time,target_px,…,target_qz`), the fmpy tests' input.
pub fn adl_trajectory_csv(duration_s: f64) -> String {
    rows_csv(
        &freexo_core::controller::TARGET_COLUMNS,
        &adl_trajectory_rows(duration_s),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use freexo_core::Butterworth;
    use freexo_core::controller::RhythmExtension;
    use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

    const LIMIT_RAD: f64 = 1e-6;

    fn exact(m: &MlsSvrModel, x: [f64; 2]) -> [f64; 2] {
        let mut o = [0.0; 2];
        m.predict_into(&x, &mut o).unwrap();
        o
    }

    /// The controller's girdle target from the exact prediction: the [`RhythmExtension`]
    /// `ext` (built on exact predictions; the exact prediction inside the training box).
    fn exact_target(m: &MlsSvrModel, ext: &RhythmExtension, x: [f64; 2]) -> [f64; 2] {
        ext.eval(x, |x| Ok(exact(m, x))).unwrap()
    }

    /// The FMU's girdle targets (certified surrogate inside its box, the controller's
    /// extension outside the training box, then the causal filter) against the exact MLS-SVR
    /// prediction (and the same extension of it) through the same filter, along 20 s of the
    /// ADL trajectory: both the raw prediction and the filtered target within 1e-6 rad.
    #[test]
    fn fmu_girdle_targets_stay_within_1e6_rad_of_the_exact_prediction_along_adl() {
        let mut c = default_controller().unwrap();
        let cfg = c.config().clone();
        let model = c.predictor().clone();
        let sur = model
            .girdle_surrogate()
            .expect("shipped model is certified");
        let ext = RhythmExtension::new(&model, |x| Ok(exact(&model, x))).unwrap();
        let mut outside = 0;
        let bw = Butterworth::low_pass(cfg.filter_order, cfg.filter_cutoff_hz, 1.0 / cfg.tick_s)
            .unwrap();
        let mut f = [bw.streaming().unwrap(), bw.streaming().unwrap()];
        let (mut worst_pred, mut worst_target, mut inside) = (0.0f64, 0.0f64, 0);
        let rows = adl_trajectory_rows(20.0);
        for (k, r) in rows.iter().enumerate() {
            let input = TickInput {
                target: Isometry3::from_parts(
                    Translation3::new(r[0], r[1], r[2]),
                    UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6])),
                ),
                warm_start_rad: None,
                humerus_rad: None,
            };
            let o = c.tick(&input).unwrap();
            let e = exact_target(&model, &ext, o.humerus_rad);
            if k == 0 {
                f[0].reset_to(e[0]);
                f[1].reset_to(e[1]);
            }
            let et = [f[0].step(e[0]), f[1].step(e[1])];
            inside += usize::from(sur.contains(o.humerus_rad));
            outside += usize::from(!ext.contains(o.humerus_rad));
            for t in 0..2 {
                worst_pred = worst_pred.max((o.predicted_rad[t] - e[t]).abs());
                worst_target = worst_target.max((o.girdle_target_rad[t] - et[t]).abs());
            }
        }
        println!(
            "ADL 20 s: {inside} of {} ticks inside the certified box, {outside} outside the \
             training box (extension); max |prediction - exact| {worst_pred:.2e} rad, \
             max |target - filtered exact| {worst_target:.2e} rad",
            rows.len()
        );
        // The trajectory exercises the surrogate, not only the exact fallback.
        assert!(inside * 10 >= rows.len() * 9, "{inside} of {}", rows.len());
        assert!(worst_pred <= LIMIT_RAD, "{worst_pred}");
        assert!(worst_target <= LIMIT_RAD, "{worst_target}");
    }

    /// The shipped model's surrogate on a 301 × 301 grid offset from the certificate's grid,
    /// spanning the certified box plus 2 % beyond it on each side (where the exact path takes
    /// over): within 1e-6 rad of the exact prediction everywhere.
    #[test]
    fn certified_prediction_stays_within_1e6_rad_of_exact_on_a_dense_grid() {
        let c = default_controller().unwrap();
        let model = c.predictor();
        let cert = *model.girdle_surrogate().unwrap().certificate();
        assert!(cert.max_error.iter().all(|e| *e <= cert.tolerance));
        let g = 301;
        let mut worst = 0.0f64;
        for i in 0..g {
            for j in 0..g {
                let u = -0.02 + 1.04 * (i as f64 + 0.29) / g as f64;
                let v = -0.02 + 1.04 * (j as f64 + 0.71) / g as f64;
                let x = [
                    cert.lo[0] + u * (cert.hi[0] - cert.lo[0]),
                    cert.lo[1] + v * (cert.hi[1] - cert.lo[1]),
                ];
                let y = model.predict_girdle_certified(x).unwrap();
                let e = exact(model, x);
                worst = worst.max((y[0] - e[0]).abs()).max((y[1] - e[1]).abs());
            }
        }
        println!("dense grid {g}x{g}: max |certified - exact| = {worst:.2e} rad");
        assert!(worst <= LIMIT_RAD, "{worst}");
    }
}
