//! The plant FMU `freexo_plant`: the FREE exoskeleton with the wearer's arm
//! ([`freexo_core::plant::Plant`]: per-joint position servos, PD plus gravity compensation with
//! torque and velocity limits and stiff end stops, on the rigid-body dynamics of the 7-joint
//! chain), wrapped behind the generic FMI layer: its variable table, its [`Spec`] and the
//! [`Model`] glue.
//!
//! Step semantics beyond the generic ones of [`crate::instance`]:
//! - each 1 ms tick is one `Plant::step(θ_cmd, 1 ms)`, which integrates at the parameter
//!   `substep_s` inside; a step of n ms is n ticks with the command held;
//! - the outputs after a step are the plant's at the end of it (measured θ with the seeded
//!   noise and quantisation, joint velocities, joint torques);
//! - the outputs are `initial="calculated"`: they are the plant at rest at `theta0_*` once
//!   initialisation ends, so a controller connected to them reads the right pose at t = 0;
//! - a non-finite command: the actuators keep the last valid command (the plant goes on moving),
//!   `status` = 3 and the call returns fmi2Warning with the command in the log.

use std::path::Path;
use std::sync::OnceLock;

use freexo_core::plant::{Plant, PlantConfig, PlantState};
use freexo_core::{Joints, KinematicModel};
use serde::{Deserialize, Serialize};

use crate::engine;
use crate::log::{Log, LogKind, Status};
use crate::model::{Model, Spec};
use crate::resources::read_resource;
use crate::values::Values;
use crate::vars::{Start, TICK_S, Variable, variables};

/// The model identifier: the shared library's file stem in `freexo_plant.fmu` and
/// `modelIdentifier` in its XML.
pub const MODEL_IDENTIFIER: &str = "freexo_plant";
/// The GUID written into the XML; `fmi2Instantiate` picks this model by it. Change it whenever
/// the variable table changes incompatibly.
pub const GUID: &str = "{3bcf35b0-7d67-452f-958f-c606e845993a}";
/// Path of the committed model description relative to the workspace root.
pub const MODEL_DESCRIPTION_PATH: &str = "modelDescription/freexo_plant.xml";

/// The plant's static description.
pub static SPEC: Spec = Spec {
    model_identifier: MODEL_IDENTIFIER,
    model_name: "freexo_plant",
    guid: GUID,
    description: "FREE exoskeleton with the wearer's arm: 7 joint position servos (PD + gravity compensation, torque and velocity limits, end stops) on the rigid-body dynamics of the chain, fixed-step integration inside each 1 ms step",
    title: "freexo_plant — FREE exoskeleton and arm plant FMU (FMI 2.0 co-simulation)",
    table,
    model_description_path: MODEL_DESCRIPTION_PATH,
    resources,
    documentation_html: DOCUMENTATION_HTML,
};

/// The plant's resources: the kinematic model only (the same file as the controller's).
fn resources() -> Vec<(String, String)> {
    engine::default_resources()
        .into_iter()
        .filter(|(name, _)| name == engine::KINEMATICS_FILE)
        .collect()
}

/// Start values of the table: the plant's default configuration and the controller's home
/// pose (so that both FMUs start at rest in the same pose).
struct Defaults {
    config: PlantConfig,
    home_theta_rad: [f64; 7],
}

fn defaults() -> Defaults {
    Defaults {
        config: PlantConfig::default(),
        home_theta_rad: engine::defaults().home_theta_rad,
    }
}

/// The variable table (built once).
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build_table)
}

const RAD: Option<&str> = Some("rad");
const RAD_S: Option<&str> = Some("rad/s");
const N_M: Option<&str> = Some("N.m");
const N_M_PER_RAD: Option<&str> = Some("N.m/rad");
const M: Option<&str> = Some("m");
const KG: Option<&str> = Some("kg");
const HZ: Option<&str> = Some("Hz");
const S: Option<&str> = Some("s");
const NONE: Option<&str> = None;

variables! { d = defaults();
    // ---- inputs -------------------------------------------------------------------------
    THETA_CMD_1 = "theta_cmd_1", Input, RAD, Start::Real(d.home_theta_rad[0]), "Commanded joint angle 1 (girdle elevation), rad (connect the controller's theta_1)";
    THETA_CMD_2 = "theta_cmd_2", Input, RAD, Start::Real(d.home_theta_rad[1]), "Commanded joint angle 2 (girdle protraction), rad";
    THETA_CMD_3 = "theta_cmd_3", Input, RAD, Start::Real(d.home_theta_rad[2]), "Commanded joint angle 3 (GH joint 1, MDH), rad";
    THETA_CMD_4 = "theta_cmd_4", Input, RAD, Start::Real(d.home_theta_rad[3]), "Commanded joint angle 4 (GH joint 2, MDH), rad";
    THETA_CMD_5 = "theta_cmd_5", Input, RAD, Start::Real(d.home_theta_rad[4]), "Commanded joint angle 5 (GH joint 3, MDH), rad";
    THETA_CMD_6 = "theta_cmd_6", Input, RAD, Start::Real(d.home_theta_rad[5]), "Commanded joint angle 6 (elbow flexion, MDH), rad";
    THETA_CMD_7 = "theta_cmd_7", Input, RAD, Start::Real(d.home_theta_rad[6]), "Commanded joint angle 7 (forearm pronation/supination, MDH), rad";
    // ---- outputs ------------------------------------------------------------------------
    MEASURED_THETA_1 = "measured_theta_1", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[0]), "Measured joint angle 1 (encoder: noise and quantisation applied), rad (connect to the controller's measured_theta_1)";
    MEASURED_THETA_2 = "measured_theta_2", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[1]), "Measured joint angle 2, rad";
    MEASURED_THETA_3 = "measured_theta_3", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[2]), "Measured joint angle 3, rad";
    MEASURED_THETA_4 = "measured_theta_4", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[3]), "Measured joint angle 4, rad";
    MEASURED_THETA_5 = "measured_theta_5", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[4]), "Measured joint angle 5, rad";
    MEASURED_THETA_6 = "measured_theta_6", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[5]), "Measured joint angle 6, rad";
    MEASURED_THETA_7 = "measured_theta_7", CalculatedOutput, RAD, Start::Real(d.home_theta_rad[6]), "Measured joint angle 7, rad";
    VELOCITY_1 = "velocity_1", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 1 (true, no noise), rad/s";
    VELOCITY_2 = "velocity_2", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 2, rad/s";
    VELOCITY_3 = "velocity_3", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 3, rad/s";
    VELOCITY_4 = "velocity_4", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 4, rad/s";
    VELOCITY_5 = "velocity_5", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 5, rad/s";
    VELOCITY_6 = "velocity_6", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 6, rad/s";
    VELOCITY_7 = "velocity_7", CalculatedOutput, RAD_S, Start::Real(0.0), "Joint velocity 7, rad/s";
    TORQUE_1 = "torque_1", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 1 applied by the servo (after the torque limit), N.m";
    TORQUE_2 = "torque_2", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 2, N.m";
    TORQUE_3 = "torque_3", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 3, N.m";
    TORQUE_4 = "torque_4", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 4, N.m";
    TORQUE_5 = "torque_5", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 5, N.m";
    TORQUE_6 = "torque_6", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 6, N.m";
    TORQUE_7 = "torque_7", CalculatedOutput, N_M, Start::Real(0.0), "Joint torque 7, N.m";
    STATUS = "status", Output, NONE, Start::Integer(0), "Step outcome: 0 no step yet, 1 stepped on the command, 3 invalid (non-finite) command: the last valid command was held";
    // ---- parameters ---------------------------------------------------------------------
    THETA0_1 = "theta0_1", Parameter, RAD, Start::Real(d.home_theta_rad[0]), "Initial joint angle 1 (the plant starts at rest), rad";
    THETA0_2 = "theta0_2", Parameter, RAD, Start::Real(d.home_theta_rad[1]), "Initial joint angle 2, rad";
    THETA0_3 = "theta0_3", Parameter, RAD, Start::Real(d.home_theta_rad[2]), "Initial joint angle 3, rad";
    THETA0_4 = "theta0_4", Parameter, RAD, Start::Real(d.home_theta_rad[3]), "Initial joint angle 4, rad";
    THETA0_5 = "theta0_5", Parameter, RAD, Start::Real(d.home_theta_rad[4]), "Initial joint angle 5, rad";
    THETA0_6 = "theta0_6", Parameter, RAD, Start::Real(d.home_theta_rad[5]), "Initial joint angle 6, rad";
    THETA0_7 = "theta0_7", Parameter, RAD, Start::Real(d.home_theta_rad[6]), "Initial joint angle 7, rad";
    HEIGHT_M = "height_m", Parameter, M, Start::Real(d.config.height_m), "Subject height, m (scales the hand; the arm's lengths come from the kinematic model)";
    MASS_KG = "mass_kg", Parameter, KG, Start::Real(d.config.mass_kg), "Subject body mass, kg (scales every segment mass and inertia, de Leva 1996)";
    BANDWIDTH_HZ = "bandwidth_hz", Parameter, HZ, Start::Real(d.config.bandwidth_hz), "-3 dB bandwidth of each joint's position servo (Kp, Kd from the joint's effective inertia), Hz";
    DAMPING_RATIO = "damping_ratio", Parameter, NONE, Start::Real(d.config.damping_ratio), "Damping ratio of each joint's position servo";
    TORQUE_LIMIT_N_M = "torque_limit_n_m", Parameter, N_M, Start::Real(d.config.torque_limit_n_m), "Limit on |torque| of every joint, N.m (INF = none)";
    VELOCITY_LIMIT_SCALE = "velocity_limit_scale", Parameter, NONE, Start::Real(d.config.velocity_limit_scale), "Joint velocity limits = this times the kinematic model's velocity limits";
    END_STOP_STIFFNESS = "end_stop_stiffness_n_m_per_rad", Parameter, N_M_PER_RAD, Start::Real(d.config.end_stop_stiffness_n_m_per_rad), "Stiffness of the end stops at the kinematic model's joint limits, N.m/rad";
    SUBSTEP_S = "substep_s", Parameter, S, Start::Real(d.config.substep_s), "Fixed integration step inside each 1 ms tick, s";
    NOISE_STD_RAD = "noise_std_rad", Parameter, RAD, Start::Real(d.config.noise_std_rad), "Standard deviation of the seeded Gaussian noise on the measured joint angles, rad (0 = none)";
    QUANTISATION_RAD = "quantisation_rad", Parameter, RAD, Start::Real(d.config.quantisation_rad), "Encoder resolution of the measured joint angles, rad (0 = none)";
    SEED = "seed", Parameter, NONE, Start::Integer(d.config.seed.min(i32::MAX as u64) as i32), "Seed of the measurement noise (>= 0; the same seed gives the same noise)";
    IDEAL = "ideal", Parameter, NONE, Start::Boolean(d.config.ideal), "Ideal plant (infinite bandwidth): after each step the joints are at the command, at rest";
    KINEMATICS_FILE = "kinematics_file", Parameter, NONE, Start::String(engine::KINEMATICS_FILE), "Exoskeleton kinematic model file (segments, joint and velocity limits), relative to the FMU's resources/ folder";
}

/// The model-specific sections of `documentation/index.html`.
const DOCUMENTATION_HTML: &str = r#"<h2>What one step does</h2>
<ul>
<li>Inputs <code>theta_cmd_1..7</code> (rad): the commanded joint angles, normally the controller's <code>theta_1..7</code>.</li>
<li>Each joint is a position servo, PD plus gravity compensation, its gains set from <code>bandwidth_hz</code> and <code>damping_ratio</code> and the joint's effective inertia, with the torque limit <code>torque_limit_n_m</code>, the velocity limits (<code>velocity_limit_scale</code> × the kinematic model's) and stiff end stops at the kinematic model's joint limits.</li>
<li>Rigid-body dynamics of the 7-joint chain of the kinematic model (joints 1–2 the girdle parallelogram, 3–7 MDH revolute), segment masses, centres of mass and inertias from an anthropometric table scaled by <code>height_m</code> and <code>mass_kg</code>; gravity along −Y of the thorax (base) frame.</li>
<li>Each 1 ms tick is integrated with the fixed step <code>substep_s</code>; a step of n ms is n ticks with the command held.</li>
<li>Outputs: <code>measured_theta_1..7</code> (rad; seeded Gaussian noise <code>noise_std_rad</code> and quantisation <code>quantisation_rad</code>, the measured angles only), <code>velocity_1..7</code> (rad/s), <code>torque_1..7</code> (N·m). They are calculated when initialisation ends: the plant at rest at <code>theta0_1..7</code>.</li>
<li><code>ideal</code> = true: infinite bandwidth, the joints are at the command after each step.</li>
<li>A non-finite command: the last valid command is held, <code>status</code> = 3, fmi2Warning with the command in the log.</li>
<li>In a closed loop the plant's output at t reaches the controller at t + 1 ms (each FMU steps on the inputs set before the step): there is no algebraic loop.</li>
<li>The FMU state holds the whole plant (θ, ω, τ, measured θ, the noise generator, time) and the last valid command.</li>
</ul>
"#;

/// The plant behind the FMU `freexo_plant`, with the last valid command (held when a
/// command is not finite).
pub struct PlantFmu {
    plant: Plant,
    last_command_rad: Joints,
}

/// [`PlantFmu`]'s evolving state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantFmuState {
    plant: PlantState,
    last_command_rad: [f64; 7],
}

impl PlantFmu {
    /// The plant (tests).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
}

/// The plant's settings from the parameters (the plant validates the ranges and names the
/// field, which is the parameter's name; here only what the FMI types cannot hold).
fn config(v: &Values) -> Result<PlantConfig, String> {
    let seed = v.integer(vr::SEED);
    if seed < 0 {
        return Err(format!("parameter seed = {seed}: must be >= 0"));
    }
    Ok(PlantConfig {
        height_m: v.real(vr::HEIGHT_M),
        mass_kg: v.real(vr::MASS_KG),
        bandwidth_hz: v.real(vr::BANDWIDTH_HZ),
        damping_ratio: v.real(vr::DAMPING_RATIO),
        torque_limit_n_m: v.real(vr::TORQUE_LIMIT_N_M),
        velocity_limit_scale: v.real(vr::VELOCITY_LIMIT_SCALE),
        end_stop_stiffness_n_m_per_rad: v.real(vr::END_STOP_STIFFNESS),
        substep_s: v.real(vr::SUBSTEP_S),
        noise_std_rad: v.real(vr::NOISE_STD_RAD),
        quantisation_rad: v.real(vr::QUANTISATION_RAD),
        seed: seed as u64,
        ideal: v.boolean(vr::IDEAL),
    })
}

/// The initial pose from `theta0_*`: finite and within the kinematic model's joint limits.
fn theta0(v: &Values, model: &KinematicModel, file: &str) -> Result<Joints, String> {
    let t: [f64; 7] = v.reals(vr::THETA0_1);
    let (lo, hi) = (model.lower_limits_rad(), model.upper_limits_rad());
    for (j, x) in t.iter().enumerate() {
        if !x.is_finite() || *x < lo[j] || *x > hi[j] {
            return Err(format!(
                "parameter theta0_{} = {x} rad: must be within the joint limits [{}, {}] rad of {file}",
                j + 1,
                lo[j],
                hi[j]
            ));
        }
    }
    Ok(Joints::from_column_slice(&t))
}

fn write_outputs(plant: &Plant, v: &mut Values) {
    let o = plant.output();
    v.set_reals(vr::MEASURED_THETA_1, o.measured_theta_rad.as_slice());
    v.set_reals(vr::VELOCITY_1, o.velocity_rad_s.as_slice());
    v.set_reals(vr::TORQUE_1, o.torque_n_m.as_slice());
}

impl Model for PlantFmu {
    type State = PlantFmuState;

    fn spec() -> &'static Spec {
        &SPEC
    }

    fn build(values: &Values, resource_dir: &Path) -> Result<Self, String> {
        let config = config(values)?;
        let file = values.string(vr::KINEMATICS_FILE);
        let text = read_resource(resource_dir, "kinematics_file", file)?;
        let model =
            KinematicModel::from_toml_str(&text).map_err(|e| format!("resource {file}: {e}"))?;
        let theta0 = theta0(values, &model, file)?;
        let mut plant = Plant::new(model, config).map_err(|e| e.to_string())?;
        plant.reset(&theta0);
        Ok(PlantFmu {
            plant,
            last_command_rad: theta0,
        })
    }

    fn initialise_outputs(&self, values: &mut Values) {
        write_outputs(&self.plant, values);
    }

    fn step(&mut self, values: &mut Values, ticks: u64, now_s: f64, log: &dyn Log) -> Status {
        let cmd: [f64; 7] = values.reals(vr::THETA_CMD_1);
        let mut status = Status::Ok;
        if cmd.iter().all(|x| x.is_finite()) {
            self.last_command_rad = Joints::from_column_slice(&cmd);
            values.set_integer(vr::STATUS, 1);
        } else {
            log.log(
                LogKind::Warning,
                format_args!(
                    "t = {now_s} s: non-finite theta_cmd {cmd:?} rad: the last valid command \
                     is held"
                ),
            );
            values.set_integer(vr::STATUS, 3);
            status = Status::Warning;
        }
        for _ in 0..ticks {
            if let Err(e) = self.plant.step(&self.last_command_rad, TICK_S) {
                log.log(
                    LogKind::Error,
                    format_args!("t = {now_s} s: plant step: {e}"),
                );
                return Status::Error;
            }
        }
        write_outputs(&self.plant, values);
        status
    }

    fn state(&self) -> PlantFmuState {
        PlantFmuState {
            plant: self.plant.state(),
            last_command_rad: std::array::from_fn(|i| self.last_command_rad[i]),
        }
    }

    fn set_state(&mut self, state: PlantFmuState) -> Result<(), String> {
        self.plant
            .set_state(state.plant)
            .map_err(|e| e.to_string())?;
        self.last_command_rad = Joints::from_column_slice(&state.last_command_rad);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::tests::Collect;
    use crate::instance::{Fmu, Instance};
    use crate::vars::Vr;

    fn with_resources() -> (tempfile::TempDir, Instance<PlantFmu>) {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in resources() {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let inst = Instance::new(Ok(dir.path().to_path_buf()));
        (dir, inst)
    }

    const CMD: [Vr; 7] = [
        vr::THETA_CMD_1,
        vr::THETA_CMD_2,
        vr::THETA_CMD_3,
        vr::THETA_CMD_4,
        vr::THETA_CMD_5,
        vr::THETA_CMD_6,
        vr::THETA_CMD_7,
    ];

    fn measured(inst: &Instance<PlantFmu>) -> [f64; 7] {
        let log = Collect::default();
        let vrs: Vec<Vr> = (0..7).map(|j| vr::MEASURED_THETA_1 + j).collect();
        let mut m = [0.0; 7];
        assert_eq!(inst.get_real(&vrs, &mut m, &log), Status::Ok);
        m
    }

    #[test]
    fn outputs_are_the_initial_pose_when_initialisation_ends() {
        let log = Collect::default();
        let (_d, mut inst) = with_resources();
        let home = defaults().home_theta_rad;
        let mut theta0 = home;
        theta0[5] += 0.3;
        inst.set_real(&[vr::THETA0_6], &[theta0[5]], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Ok, "{:?}", log.0);
        let m = measured(&inst);
        for j in 0..7 {
            assert!((m[j] - theta0[j]).abs() < 1e-12, "joint {}: {m:?}", j + 1);
        }
    }

    #[test]
    fn a_step_command_is_followed_and_a_nan_command_holds_the_last_one() {
        let log = Collect::default();
        let (_d, mut inst) = with_resources();
        assert_eq!(inst.exit_initialization(&log), Status::Ok, "{:?}", log.0);
        let mut cmd = defaults().home_theta_rad;
        cmd[5] += 0.2;
        inst.set_real(&CMD, &cmd, &log);
        for k in 0..1000 {
            assert_eq!(inst.do_step(k as f64 * TICK_S, TICK_S, &log), Status::Ok);
        }
        let m = measured(&inst);
        assert!((m[5] - cmd[5]).abs() < 0.02, "elbow after 1 s: {m:?}");
        inst.set_real(&[vr::THETA_CMD_6], &[f64::NAN], &log);
        assert_eq!(inst.do_step(1.0, TICK_S, &log), Status::Warning);
        let mut st = [0];
        inst.get_integer(&[vr::STATUS], &mut st, &log);
        assert_eq!(st[0], 3);
        assert!(measured(&inst).iter().all(|x| x.is_finite()));
    }

    #[test]
    fn bad_parameters_are_named() {
        for (vr, value, name) in [
            (vr::THETA0_3, 100.0, "theta0_3"),
            (vr::BANDWIDTH_HZ, -1.0, "bandwidth_hz"),
            (vr::SUBSTEP_S, 0.0, "substep_s"),
        ] {
            let log = Collect::default();
            let (_d, mut inst) = with_resources();
            inst.set_real(&[vr], &[value], &log);
            assert_eq!(inst.exit_initialization(&log), Status::Error);
            let msg = &log.0.borrow()[0].1;
            assert!(msg.contains(name), "{msg}");
        }
        let log = Collect::default();
        let (_d, mut inst) = with_resources();
        inst.set_integer(&[vr::SEED], &[-1], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Error);
        assert!(log.0.borrow()[0].1.contains("seed"));
    }

    #[test]
    fn a_serialised_state_resumes_bit_exactly_with_noise() {
        let log = Collect::default();
        let (_d, mut inst) = with_resources();
        inst.set_real(&[vr::NOISE_STD_RAD], &[1e-3], &log);
        assert_eq!(inst.exit_initialization(&log), Status::Ok, "{:?}", log.0);
        let home = defaults().home_theta_rad;
        let run = |inst: &mut Instance<PlantFmu>, from: usize, to: usize| {
            let mut out = Vec::new();
            for k in from..to {
                let mut cmd = home;
                cmd[5] += 0.3 * (k as f64 * 0.01).sin();
                inst.set_real(&CMD, &cmd, &log);
                inst.do_step(k as f64 * TICK_S, TICK_S, &log);
                out.push(measured(inst));
            }
            out
        };
        run(&mut inst, 0, 100);
        let snap = inst.snapshot().unwrap();
        let bytes = serde_json::to_vec(&snap).unwrap();
        let a = run(&mut inst, 100, 200);
        let (_d2, mut fresh) = with_resources();
        let back = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(fresh.restore(&back, &log), Status::Ok, "{:?}", log.0);
        let b = run(&mut fresh, 100, 200);
        assert_eq!(a, b);
    }
}
