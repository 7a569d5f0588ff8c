//! The controller FMU `freexo`: its variable table, its [`Spec`] and the [`Model`] glue that maps
//! value references to `freexo-core`'s controller (through [`crate::engine`]).
//!
//! Step semantics beyond the generic ones of [`crate::instance`]:
//! - the outputs read after a step are those of its last tick, i.e. of the inputs set at `t`
//!   (one tick of latency, like the real 1 ms controller);
//! - invalid inputs (non-finite, or a quaternion with `| |q| − 1 | > quaternion_tolerance`):
//!   the tick is skipped, the outputs hold their last good values, `status` = 3 and the call
//!   returns a warning; `enable` = false: the outputs hold, `status` = 4, no warning.

use std::path::Path;
use std::sync::OnceLock;

use freexo_core::Joints;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::engine::{self, Controller, ControllerConfig, ControllerState, TickInput};
use crate::log::{Log, LogKind, Status};
use crate::model::{Model, Spec};
use crate::resources::read_resource;
use crate::values::Values;
use crate::vars::{Start, TICK_S, Variable, Vr, variables};

/// The model identifier: the shared library's file stem and `modelIdentifier` in the XML.
pub const MODEL_IDENTIFIER: &str = "freexo";
/// The GUID written into the XML; `fmi2Instantiate` picks this model by it. Change it whenever
/// the variable table changes incompatibly.
pub const GUID: &str = "{5f1a3c2e-7b9d-4e61-9a0c-f2e7d4b81c07}";
/// Path of the committed model description relative to the workspace root.
pub const MODEL_DESCRIPTION_PATH: &str = "modelDescription/modelDescription.xml";

/// The controller's static description.
pub static SPEC: Spec = Spec {
    model_identifier: MODEL_IDENTIFIER,
    model_name: "freexo",
    guid: GUID,
    description: "FREE exoskeleton controller: MLS-SVR shoulder-girdle prediction + CTPPG-IK, one solve per 1 ms tick",
    title: "freexo — FREE exoskeleton controller FMU (FMI 2.0 co-simulation)",
    table,
    model_description_path: MODEL_DESCRIPTION_PATH,
    resources: engine::default_resources,
    documentation_html: DOCUMENTATION_HTML,
};

/// The variable table (built once; start values from [`engine::defaults`]).
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build_table)
}

const M: Option<&str> = Some("m");
const RAD: Option<&str> = Some("rad");
const HZ: Option<&str> = Some("Hz");
const NONE: Option<&str> = None;

variables! { d = engine::defaults();
    // ---- inputs -------------------------------------------------------------------------
    TARGET_PX = "target_px", Input, M, Start::Real(d.home_position_m[0]), "Wrist target position x (forward), thorax/base frame, m";
    TARGET_PY = "target_py", Input, M, Start::Real(d.home_position_m[1]), "Wrist target position y (up), thorax/base frame, m";
    TARGET_PZ = "target_pz", Input, M, Start::Real(d.home_position_m[2]), "Wrist target position z (right), thorax/base frame, m";
    TARGET_QW = "target_qw", Input, NONE, Start::Real(d.home_quaternion_wxyz[0]), "Wrist target orientation, unit quaternion w (scalar part), thorax/base frame";
    TARGET_QX = "target_qx", Input, NONE, Start::Real(d.home_quaternion_wxyz[1]), "Wrist target orientation, unit quaternion x, thorax/base frame";
    TARGET_QY = "target_qy", Input, NONE, Start::Real(d.home_quaternion_wxyz[2]), "Wrist target orientation, unit quaternion y, thorax/base frame";
    TARGET_QZ = "target_qz", Input, NONE, Start::Real(d.home_quaternion_wxyz[3]), "Wrist target orientation, unit quaternion z, thorax/base frame";
    ENABLE = "enable", Input, NONE, Start::Boolean(true), "Run the controller each tick; false holds the last outputs (status 4)";
    USE_MEASURED_THETA = "use_measured_theta", Input, NONE, Start::Boolean(false), "Warm-start each tick from measured_theta_1..7 instead of the last solution";
    MEASURED_THETA_1 = "measured_theta_1", Input, RAD, Start::Real(d.home_theta_rad[0]), "Measured joint angle 1 (girdle elevation) for warm start, rad";
    MEASURED_THETA_2 = "measured_theta_2", Input, RAD, Start::Real(d.home_theta_rad[1]), "Measured joint angle 2 (girdle protraction) for warm start, rad";
    MEASURED_THETA_3 = "measured_theta_3", Input, RAD, Start::Real(d.home_theta_rad[2]), "Measured joint angle 3 (GH joint 1) for warm start, rad";
    MEASURED_THETA_4 = "measured_theta_4", Input, RAD, Start::Real(d.home_theta_rad[3]), "Measured joint angle 4 (GH joint 2) for warm start, rad";
    MEASURED_THETA_5 = "measured_theta_5", Input, RAD, Start::Real(d.home_theta_rad[4]), "Measured joint angle 5 (GH joint 3) for warm start, rad";
    MEASURED_THETA_6 = "measured_theta_6", Input, RAD, Start::Real(d.home_theta_rad[5]), "Measured joint angle 6 (elbow flexion) for warm start, rad";
    MEASURED_THETA_7 = "measured_theta_7", Input, RAD, Start::Real(d.home_theta_rad[6]), "Measured joint angle 7 (forearm pronation/supination) for warm start, rad";
    USE_HUMERUS_INPUT = "use_humerus_input", Input, NONE, Start::Boolean(false), "Take the humerus angles from humerus_phi_po_in/_az_in instead of the exoskeleton's upper arm (FK of the last solution)";
    HUMERUS_PHI_PO_IN = "humerus_phi_po_in", Input, RAD, Start::Real(0.0), "Measured humerus polar angle phi_po (CONVENTIONS.md), rad; used when use_humerus_input";
    HUMERUS_PHI_AZ_IN = "humerus_phi_az_in", Input, RAD, Start::Real(0.0), "Measured humerus azimuth phi_az (CONVENTIONS.md), rad; used when use_humerus_input";
    // ---- outputs ------------------------------------------------------------------------
    THETA_1 = "theta_1", Output, RAD, Start::Real(d.home_theta_rad[0]), "Joint angle 1 = girdle elevation (theta_1 = phi_ed by construction), rad";
    THETA_2 = "theta_2", Output, RAD, Start::Real(d.home_theta_rad[1]), "Joint angle 2 = girdle protraction (theta_2 = phi_pr by construction), rad";
    THETA_3 = "theta_3", Output, RAD, Start::Real(d.home_theta_rad[2]), "Joint angle 3 (GH joint 1, MDH), rad";
    THETA_4 = "theta_4", Output, RAD, Start::Real(d.home_theta_rad[3]), "Joint angle 4 (GH joint 2, MDH), rad";
    THETA_5 = "theta_5", Output, RAD, Start::Real(d.home_theta_rad[4]), "Joint angle 5 (GH joint 3, MDH), rad";
    THETA_6 = "theta_6", Output, RAD, Start::Real(d.home_theta_rad[5]), "Joint angle 6 (elbow flexion, MDH), rad";
    THETA_7 = "theta_7", Output, RAD, Start::Real(d.home_theta_rad[6]), "Joint angle 7 (forearm pronation/supination, MDH), rad";
    PHI_ED = "phi_ed", Output, RAD, Start::Real(d.home_theta_rad[0]), "Predicted girdle elevation after the causal low-pass (the IK's target for theta_1), rad";
    PHI_PR = "phi_pr", Output, RAD, Start::Real(d.home_theta_rad[1]), "Predicted girdle protraction after the causal low-pass (the IK's target for theta_2), rad";
    PHI_PO = "phi_po", Output, RAD, Start::Real(0.0), "Humerus polar angle used as MLS-SVR input this tick, rad";
    PHI_AZ = "phi_az", Output, RAD, Start::Real(0.0), "Humerus azimuth used as MLS-SVR input this tick, rad";
    ORIENTATION_ERROR = "orientation_error", Output, RAD, Start::Real(0.0), "Norm of the rotation vector of R_target * R_current^T after the solve, rad";
    POSITION_ERROR = "position_error", Output, M, Start::Real(0.0), "Norm of p_target - p_current (wrist centre) after the solve, m";
    GIRDLE_ERROR_1 = "girdle_error_1", Output, RAD, Start::Real(0.0), "phi_ed - theta_1 (girdle target minus joint) after the solve, rad";
    GIRDLE_ERROR_2 = "girdle_error_2", Output, RAD, Start::Real(0.0), "phi_pr - theta_2 (girdle target minus joint) after the solve, rad";
    ITERATIONS = "iterations", Output, NONE, Start::Integer(0), "CTPPG-IK iterations used by the last tick";
    STATUS = "status", Output, NONE, Start::Integer(0), "Tick outcome: 0 no tick yet, 1 converged (all tolerances met, or orientation and girdle met and the position update stalled), 2 not converged (iteration cap, stall or numerical failure; outputs are the last iterate), 3 invalid input (outputs held), 4 disabled (outputs held)";
    CONVERGED = "converged", Output, NONE, Start::Boolean(false), "True when the last tick converged (status 1)";
    // ---- parameters ---------------------------------------------------------------------
    GAIN_K = "gain_k", Parameter, NONE, Start::Real(d.config.girdle_gain), "Girdle gain k in (0, 2): one iteration moves theta_1,2 by k (theta_hat - theta) (descent; the product of the paper's two gains, erratum 1; 1 = paper)";
    DAMPING_ORIENTATION = "damping_orientation", Parameter, NONE, Start::Real(d.config.orientation_damping), "Largest DLS damping lambda_max (= switch-on threshold epsilon on sigma_min) of the orientation step, rad/rad";
    DAMPING_POSITION = "damping_position", Parameter, NONE, Start::Real(d.config.position_damping), "Largest DLS damping lambda_max (= switch-on threshold epsilon on sigma_min) of the position step, m/rad";
    TOL_ORIENTATION = "tol_orientation", Parameter, RAD, Start::Real(d.config.orientation_tol_rad), "Orientation error tolerance, rad";
    TOL_GIRDLE = "tol_girdle", Parameter, RAD, Start::Real(d.config.girdle_tol_rad), "Girdle joint tolerance max |theta_1,2 - theta_hat|, rad (paper 4.3: 3.5e-3)";
    TOL_POSITION = "tol_position", Parameter, M, Start::Real(d.config.position_tol_m), "Position error tolerance, m (position is least squares on what orientation and girdle leave)";
    TOL_STEP = "tol_step", Parameter, RAD, Start::Real(d.config.step_tol_rad), "Stall test: the solve stops when max |delta theta| of a step falls below this, rad";
    MAX_STEP = "max_step", Parameter, RAD, Start::Real(d.config.max_step_rad), "Largest joint change per iteration (inf-norm; the step is scaled down), rad";
    MAX_ITERATIONS = "max_iterations", Parameter, NONE, Start::Integer(d.config.max_iterations as i32), "CTPPG-IK iteration cap per tick";
    VELOCITY_WINDOW = "velocity_window", Parameter, NONE, Start::Boolean(d.config.velocity_window), "Limit each tick's joint change to the kinematic model's velocity limits times 1 ms";
    THETA_MIN_1 = "theta_min_1", Parameter, RAD, Start::Real(d.config.joint_lower_rad[0]), "Lower limit of joint 1, rad";
    THETA_MIN_2 = "theta_min_2", Parameter, RAD, Start::Real(d.config.joint_lower_rad[1]), "Lower limit of joint 2, rad";
    THETA_MIN_3 = "theta_min_3", Parameter, RAD, Start::Real(d.config.joint_lower_rad[2]), "Lower limit of joint 3, rad";
    THETA_MIN_4 = "theta_min_4", Parameter, RAD, Start::Real(d.config.joint_lower_rad[3]), "Lower limit of joint 4, rad";
    THETA_MIN_5 = "theta_min_5", Parameter, RAD, Start::Real(d.config.joint_lower_rad[4]), "Lower limit of joint 5, rad";
    THETA_MIN_6 = "theta_min_6", Parameter, RAD, Start::Real(d.config.joint_lower_rad[5]), "Lower limit of joint 6, rad";
    THETA_MIN_7 = "theta_min_7", Parameter, RAD, Start::Real(d.config.joint_lower_rad[6]), "Lower limit of joint 7, rad";
    THETA_MAX_1 = "theta_max_1", Parameter, RAD, Start::Real(d.config.joint_upper_rad[0]), "Upper limit of joint 1, rad";
    THETA_MAX_2 = "theta_max_2", Parameter, RAD, Start::Real(d.config.joint_upper_rad[1]), "Upper limit of joint 2, rad";
    THETA_MAX_3 = "theta_max_3", Parameter, RAD, Start::Real(d.config.joint_upper_rad[2]), "Upper limit of joint 3, rad";
    THETA_MAX_4 = "theta_max_4", Parameter, RAD, Start::Real(d.config.joint_upper_rad[3]), "Upper limit of joint 4, rad";
    THETA_MAX_5 = "theta_max_5", Parameter, RAD, Start::Real(d.config.joint_upper_rad[4]), "Upper limit of joint 5, rad";
    THETA_MAX_6 = "theta_max_6", Parameter, RAD, Start::Real(d.config.joint_upper_rad[5]), "Upper limit of joint 6, rad";
    THETA_MAX_7 = "theta_max_7", Parameter, RAD, Start::Real(d.config.joint_upper_rad[6]), "Upper limit of joint 7, rad";
    FILTER_CUTOFF = "filter_cutoff", Parameter, HZ, Start::Real(d.config.filter_cutoff_hz), "Cutoff of the causal Butterworth low-pass on the predicted girdle angles, Hz (<= 0 disables; erratum 7: the paper's zero-phase 15 Hz filter is offline only)";
    FILTER_ORDER = "filter_order", Parameter, NONE, Start::Integer(d.config.filter_order as i32), "Order of that Butterworth filter (1..12)";
    QUATERNION_TOLERANCE = "quaternion_tolerance", Parameter, NONE, Start::Real(1e-3), "Accepted | |q| - 1 |; within it q is normalised, beyond it the input is invalid (outputs held, fmi2Warning)";
    MODEL_FILE = "model_file", Parameter, NONE, Start::String(engine::MODEL_FILE), "MLS-SVR model file, relative to the FMU's resources/ folder";
    KINEMATICS_FILE = "kinematics_file", Parameter, NONE, Start::String(engine::KINEMATICS_FILE), "Exoskeleton kinematic model file, relative to the FMU's resources/ folder";
}

/// The model-specific sections of `documentation/index.html`.
const DOCUMENTATION_HTML: &str = r#"<h2>What one tick does</h2>
<ol>
<li>Humerus angles (φpo, φaz) of the exoskeleton's upper arm: u = unit(O<sub>elbow</sub> − O<sub>GH</sub>) from forward kinematics of the last solution θ (or of <code>measured_theta_*</code> when <code>use_measured_theta</code>)
(or the inputs <code>humerus_phi_po_in</code>/<code>humerus_phi_az_in</code> when <code>use_humerus_input</code>);
φpo = acos(−u<sub>y</sub>), φaz = atan2(u<sub>x</sub>, u<sub>z</sub>) wrapped into (−3π/4, 5π/4] (thorax frame: X forward, Y up, Z right).</li>
<li>MLS-SVR prediction (φed, φpr) = f(φpo, φaz) (input order per erratum 2).</li>
<li>Causal Butterworth low-pass (order <code>filter_order</code>, cutoff <code>filter_cutoff</code> Hz, starting in the steady state of its first input) of the prediction (the paper's 15 Hz zero-phase filter needs the future and is offline only; erratum 7). The filtered values are the outputs <code>phi_ed</code>, <code>phi_pr</code> and the girdle targets θ̂.</li>
<li>One CTPPG-IK solve warm-started from the last θ (or <code>measured_theta_*</code>): Δθ = J<sub>ω</sub><sup>+</sup>Δx<sub>ω</sub> + (I − J<sub>ω</sub><sup>+</sup>J<sub>ω</sub>)(−k(θ − θ̂) on joints 1–2 + J<sub>v</sub><sup>+</sup>Δx<sub>v</sub>), damped pseudo-inverses
J<sub>D</sub><sup>+</sup> = J<sup>T</sup>(JJ<sup>T</sup> + λ²I)<sup>−1</sup>; descent sign and a single gain k (erratum 1); priorities orientation, then girdle, then position (erratum 5);
stop when orientation and girdle errors are within tolerance and the step has stalled, or at the iteration cap.</li>
<li>Outputs θ1..θ7 and the errors: orientation error = |rotation vector of R<sub>target</sub>R<sub>current</sub><sup>T</sup>|, position error = |p<sub>target</sub> − p<sub>current</sub>|, girdle errors φed − θ1, φpr − θ2 (target − joint); status 1 converged, 2 not converged (outputs are the last iterate).</li>
</ol>
<h2>Inputs of the controller</h2>
<ul>
<li>The outputs after a step are those of its last tick, computed from the inputs set at t (one tick of latency).</li>
<li>Invalid inputs (NaN/inf, or |‖q‖ − 1| &gt; <code>quaternion_tolerance</code>): no tick, outputs hold their last good values, <code>status</code> = 3, the call returns fmi2Warning and logs why. A quaternion within the tolerance is normalised.</li>
<li><code>enable</code> = false: outputs hold, <code>status</code> = 4, fmi2OK.</li>
<li>The FMU state holds the controller's filter state and last solution.</li>
</ul>
"#;

/// The controller behind the FMU `freexo`.
#[derive(Debug)]
pub struct ControllerFmu {
    controller: Controller,
}

impl ControllerFmu {
    /// The controller (benches and tests).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

/// The controller settings from the parameters (the controller validates the ranges; here
/// only what its types cannot hold).
fn config(v: &Values) -> Result<ControllerConfig, String> {
    let int = |vr: Vr, name: &str, lo: i32| -> Result<i32, String> {
        let x = v.integer(vr);
        if x < lo {
            return Err(format!("parameter {name} = {x}: must be >= {lo}"));
        }
        Ok(x)
    };
    let qt = v.real(vr::QUATERNION_TOLERANCE);
    if !(qt.is_finite() && qt > 0.0 && qt < 1.0) {
        return Err(format!(
            "parameter quaternion_tolerance = {qt}: must be in (0, 1)"
        ));
    }
    Ok(ControllerConfig {
        girdle_gain: v.real(vr::GAIN_K),
        orientation_tol_rad: v.real(vr::TOL_ORIENTATION),
        girdle_tol_rad: v.real(vr::TOL_GIRDLE),
        position_tol_m: v.real(vr::TOL_POSITION),
        step_tol_rad: v.real(vr::TOL_STEP),
        max_iterations: int(vr::MAX_ITERATIONS, "max_iterations", 1)? as u32,
        max_step_rad: v.real(vr::MAX_STEP),
        orientation_damping: v.real(vr::DAMPING_ORIENTATION),
        position_damping: v.real(vr::DAMPING_POSITION),
        joint_lower_rad: v.reals(vr::THETA_MIN_1),
        joint_upper_rad: v.reals(vr::THETA_MAX_1),
        velocity_window: v.boolean(vr::VELOCITY_WINDOW),
        filter_cutoff_hz: v.real(vr::FILTER_CUTOFF),
        filter_order: int(vr::FILTER_ORDER, "filter_order", 1)? as usize,
        tick_s: TICK_S,
    })
}

/// Why the current inputs cannot be ticked (a warning; the outputs hold). `Copy` and formatted
/// only when the warning is logged, so the invalid-input path allocates nothing with logging off.
#[derive(Debug, Clone, Copy)]
enum InvalidInput {
    /// A non-finite wrist target position (m) or quaternion.
    NonFiniteTarget { p: [f64; 3], q: [f64; 4] },
    /// A quaternion whose norm is not 1 within `quaternion_tolerance`.
    NotUnit { q: [f64; 4], norm: f64, tol: f64 },
    /// A non-finite `measured_theta_*` (rad) with `use_measured_theta`.
    NonFiniteMeasuredTheta([f64; 7]),
    /// A non-finite humerus input (rad) with `use_humerus_input`.
    NonFiniteHumerus([f64; 2]),
}

impl std::fmt::Display for InvalidInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InvalidInput::NonFiniteTarget { p, q } => {
                write!(
                    f,
                    "non-finite wrist target p = {p:?} m, q = {q:?}: outputs held"
                )
            }
            InvalidInput::NotUnit { q, norm, tol } => write!(
                f,
                "target quaternion {q:?} has norm {norm}, not 1 within {tol}: outputs held"
            ),
            InvalidInput::NonFiniteMeasuredTheta(m) => {
                write!(f, "non-finite measured_theta {m:?}: outputs held")
            }
            InvalidInput::NonFiniteHumerus(h) => {
                write!(f, "non-finite humerus input {h:?}: outputs held")
            }
        }
    }
}

/// The current inputs as a tick input, or why they are invalid.
fn tick_input(v: &Values) -> Result<TickInput, InvalidInput> {
    let p: [f64; 3] = v.reals(vr::TARGET_PX);
    let q: [f64; 4] = v.reals(vr::TARGET_QW);
    if p.iter().chain(&q).any(|x| !x.is_finite()) {
        return Err(InvalidInput::NonFiniteTarget { p, q });
    }
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let tol = v.real(vr::QUATERNION_TOLERANCE);
    if (norm - 1.0).abs() > tol {
        return Err(InvalidInput::NotUnit { q, norm, tol });
    }
    let rotation = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    let warm_start_rad = if v.boolean(vr::USE_MEASURED_THETA) {
        let m: [f64; 7] = v.reals(vr::MEASURED_THETA_1);
        if m.iter().any(|x| !x.is_finite()) {
            return Err(InvalidInput::NonFiniteMeasuredTheta(m));
        }
        Some(Joints::from_column_slice(&m))
    } else {
        None
    };
    let humerus_rad = if v.boolean(vr::USE_HUMERUS_INPUT) {
        let h = [v.real(vr::HUMERUS_PHI_PO_IN), v.real(vr::HUMERUS_PHI_AZ_IN)];
        if h.iter().any(|x| !x.is_finite()) {
            return Err(InvalidInput::NonFiniteHumerus(h));
        }
        Some(h)
    } else {
        None
    };
    Ok(TickInput {
        target: Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation),
        warm_start_rad,
        humerus_rad,
    })
}

fn set_status(v: &mut Values, code: i32) {
    v.set_integer(vr::STATUS, code);
    v.set_boolean(vr::CONVERGED, code == 1);
}

fn write_outputs(v: &mut Values, o: &engine::TickOutput) {
    let sol = &o.solution;
    v.set_reals(vr::THETA_1, sol.q.as_slice());
    v.set_real(vr::PHI_ED, o.girdle_target_rad[0]);
    v.set_real(vr::PHI_PR, o.girdle_target_rad[1]);
    v.set_real(vr::PHI_PO, o.humerus_rad[0]);
    v.set_real(vr::PHI_AZ, o.humerus_rad[1]);
    v.set_real(vr::ORIENTATION_ERROR, sol.orientation_error_rad);
    v.set_real(vr::POSITION_ERROR, sol.position_error_m);
    v.set_real(vr::GIRDLE_ERROR_1, sol.girdle_error_rad[0]);
    v.set_real(vr::GIRDLE_ERROR_2, sol.girdle_error_rad[1]);
    v.set_integer(vr::ITERATIONS, sol.iterations.min(i32::MAX as u32) as i32);
    set_status(v, if sol.termination.is_success() { 1 } else { 2 });
}

impl Model for ControllerFmu {
    type State = ControllerState;

    fn spec() -> &'static Spec {
        &SPEC
    }

    fn build(values: &Values, resource_dir: &Path) -> Result<Self, String> {
        let config = config(values)?;
        let kinematics_file = values.string(vr::KINEMATICS_FILE);
        let model_file = values.string(vr::MODEL_FILE);
        let kin = read_resource(resource_dir, "kinematics_file", kinematics_file)?;
        let model = read_resource(resource_dir, "model_file", model_file)?;
        let controller = engine::load(&kin, &model, config)
            .map_err(|e| format!("resources {kinematics_file} + {model_file}: {e}"))?;
        Ok(ControllerFmu { controller })
    }

    fn step(&mut self, values: &mut Values, ticks: u64, now_s: f64, log: &dyn Log) -> Status {
        if !values.boolean(vr::ENABLE) {
            set_status(values, 4);
            return Status::Ok;
        }
        let input = match tick_input(values) {
            Ok(input) => input,
            Err(e) => {
                log.log(LogKind::Warning, format_args!("t = {now_s} s: {e}"));
                set_status(values, 3);
                return Status::Warning;
            }
        };
        let mut last = None;
        for _ in 0..ticks {
            match self.controller.tick(&input) {
                Ok(o) => last = Some(o),
                Err(e) => {
                    log.log(
                        LogKind::Warning,
                        format_args!("t = {now_s} s: {e}: outputs held"),
                    );
                    set_status(values, 3);
                    return Status::Warning;
                }
            }
        }
        if let Some(o) = last {
            write_outputs(values, &o);
        }
        Status::Ok
    }

    fn state(&self) -> ControllerState {
        self.controller.state()
    }

    fn set_state(&mut self, state: ControllerState) -> Result<(), String> {
        self.controller.set_state(&state).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::tests::Collect;
    use crate::instance::{Fmu, Instance};
    use std::path::PathBuf;

    #[test]
    fn bad_parameters_are_named() {
        let log = Collect::default();
        let mut inst = Instance::<ControllerFmu>::new(Ok(PathBuf::from("/nonexistent")));
        inst.set_integer(&[vr::MAX_ITERATIONS], &[0], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Error);
        assert!(log.0.borrow()[0].1.contains("max_iterations"));
    }

    fn with_default_resources() -> (tempfile::TempDir, Instance<ControllerFmu>) {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in engine::default_resources() {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let inst = Instance::new(Ok(dir.path().to_path_buf()));
        (dir, inst)
    }

    #[test]
    fn controller_rejects_bad_settings_by_name() {
        let log = Collect::default();
        let (_d, mut inst) = with_default_resources();
        inst.set_real(&[vr::THETA_MIN_3, vr::THETA_MAX_3], &[1.0, 0.5], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Error);
        let msg = &log.0.borrow()[0].1;
        assert!(msg.contains("lower") || msg.contains("upper"), "{msg}");
        let log = Collect::default();
        let (_d, mut inst) = with_default_resources();
        inst.set_real(&[vr::GAIN_K], &[2.5], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Error);
        assert!(log.0.borrow()[0].1.contains("girdle_gain"));
    }

    #[test]
    fn ticks_track_the_adl_trajectory_and_hold_on_nan() {
        let log = Collect::default();
        let (_d, mut inst) = with_default_resources();
        assert_eq!(inst.exit_initialization(&log), Status::Ok);
        let rows = engine::adl_trajectory_rows(0.2);
        let inputs: Vec<Vr> = (0..7).map(|i| vr::TARGET_PX + i).collect();
        for (k, row) in rows.iter().enumerate() {
            inst.set_real(&inputs, row, &log);
            assert_eq!(inst.do_step(k as f64 * TICK_S, TICK_S, &log), Status::Ok);
        }
        let mut st = [0];
        inst.get_integer(&[vr::STATUS], &mut st, &log);
        assert_eq!(st[0], 1);
        let thetas: Vec<Vr> = (0..7).map(|i| vr::THETA_1 + i).collect();
        let mut th = [0.0; 7];
        inst.get_real(&thetas, &mut th, &log);
        inst.set_real(&[vr::TARGET_QX], &[f64::NAN], &log);
        let t = rows.len() as f64 * TICK_S;
        assert_eq!(inst.do_step(t, TICK_S, &log), Status::Warning);
        let mut th2 = [0.0; 7];
        inst.get_real(&thetas, &mut th2, &log);
        assert_eq!(th, th2);
        inst.get_integer(&[vr::STATUS], &mut st, &log);
        assert_eq!(st[0], 3);
    }

    #[test]
    fn a_restored_state_resumes_bit_exactly() {
        let log = Collect::default();
        let (_d, mut inst) = with_default_resources();
        assert_eq!(inst.exit_initialization(&log), Status::Ok);
        let rows = engine::adl_trajectory_rows(0.3);
        let inputs: Vec<Vr> = (0..7).map(|i| vr::TARGET_PX + i).collect();
        let thetas: Vec<Vr> = (0..7).map(|i| vr::THETA_1 + i).collect();
        let run = |inst: &mut Instance<ControllerFmu>, from: usize, to: usize| {
            let mut out = Vec::new();
            for (k, row) in rows.iter().enumerate().take(to).skip(from) {
                inst.set_real(&inputs, row, &log);
                inst.do_step(k as f64 * TICK_S, TICK_S, &log);
                let mut th = [0.0; 7];
                inst.get_real(&thetas, &mut th, &log);
                out.push(th);
            }
            out
        };
        run(&mut inst, 0, 100);
        let snap = inst.snapshot().unwrap();
        let a = run(&mut inst, 100, 250);
        assert_eq!(inst.restore(&snap, &log), Status::Ok);
        let b = run(&mut inst, 100, 250);
        assert_eq!(a, b);
    }
}
