//! The plant: the FREE exoskeleton with the wearer's arm, as position-servoed rigid bodies.
//!
//! A [`Plant`] takes the commanded joint angles θ_cmd (rad, the controller's output) once per
//! communication step and returns the measured joint angles, the joint velocities and the
//! actuator torques ([`PlantOutput`]). It is the second half of the closed loop
//! trajectory → controller → θ_cmd → plant → measured θ → controller (docs/closed-loop.md).
//!
//! # Model
//! * **Rigid bodies** ([`dynamics`]): the 7-joint chain of the [`KinematicModel`] (joints 1–2
//!   the girdle parallelogram, which moves the GH centre on a sphere about `Oc` with constant
//!   orientation; joints 3–7 MDH revolute) carrying the upper arm, forearm and hand of the
//!   wearer, with masses, centres of mass and inertias after de Leva (1996) scaled by
//!   [`PlantConfig::height_m`] and [`PlantConfig::mass_kg`] ([`anthropometry`]). Gravity acts
//!   along −Y of the thorax (base) frame. `M(q) q̈ + c(q, q̇) + G(q) = τ_servo + τ_stop`.
//! * **Servo**: a velocity-limited PD with inertia-shaped gains plus exact gravity
//!   compensation, `ω_ref,i = clamp(ωn/(2ζ) · (θ_cmd,i − θ_i), ±v_max,i)`,
//!   `τ = clamp(G(q) + 2ζωn · M(q) (ω_ref − θ̇), ±τ_max)` (clamped joint by joint).
//!   Unsaturated this is the PD `τ = G + K_p (θ_cmd − θ) − K_d θ̇` with the gain matrices
//!   `K_p = ωn² M(q)`, `K_d = 2ζωn M(q)`: the gains of each joint follow its effective inertia
//!   *including the coupling* to the other joints, so every joint responds as the
//!   second-order system of natural frequency `ωn` and damping ratio `ζ` =
//!   [`PlantConfig::damping_ratio`] (up to the Coriolis terms, not compensated). `ωn` is chosen
//!   so that this system's −3 dB bandwidth equals [`PlantConfig::bandwidth_hz`]:
//!   `ωn = 2π f_bw / β(ζ)`, `β(ζ) = √(1 − 2ζ² + √(4ζ⁴ − 4ζ² + 2))` (β = 1 at ζ = 1/√2).
//!   (Diagonal gains from `M_ii` alone were measured 17–35 % slower in 10–90 % rise time than
//!   that system on joints 1–6 of the coupled chain, so `bandwidth_hz` would not have meant what
//!   it says.) `v_max` = the model's velocity limit × [`PlantConfig::velocity_limit_scale`];
//!   `τ_max` = [`PlantConfig::torque_limit_n_m`]. The output torque is this actuator torque.
//!   A side effect of the coupled gains: while a command beyond an end stop keeps a joint's
//!   `ω_ref` saturated against the stop, the other joints see its coupling torque and settle
//!   slightly off their commands (the controller never commands beyond the limits).
//! * **End stops** at the model's joint limits: a one-sided spring-damper
//!   `τ_stop = −k·pen − d·θ̇` (only pushing out of the limit), `k` =
//!   [`PlantConfig::end_stop_stiffness_n_m_per_rad`], `d = 2√(k M_ii)` (at least critically
//!   damped, since the joint's effective inertia `1/(M⁻¹)_ii` ≤ `M_ii`: no bounce).
//! * **Integration**: classical 4th-order Runge–Kutta on `(θ, θ̇)` with θ_cmd held over the
//!   communication step (zero-order hold), `n = ⌈dt / substep_s⌉` equal sub-steps of `dt / n`.
//!   [`Plant::new`] rejects a `substep_s` too coarse for the stiffest mode (servo or end stop).
//! * **Sensors**: the measured θ is `θ + σ·N(0, 1)` (seeded ChaCha8 stream, [`PlantConfig::seed`],
//!   drawn only when σ = [`PlantConfig::noise_std_rad`] > 0), then rounded to a multiple of
//!   [`PlantConfig::quantisation_rad`] when that is > 0. Velocities and torques are exact.
//! * **Ideal mode** ([`PlantConfig::ideal`]): infinite bandwidth, no dynamics. After a step
//!   θ = θ_cmd exactly, θ̇ = (θ_cmd − θ_prev)/dt, τ = G(θ_cmd); the sensor rules still apply.
//!
//! Timing: the outputs after [`Plant::step`] describe the state at the end of the step, `t +
//! dt`. In the loop the controller reads them at its next step, so the feedback carries a
//! one-step delay and there is no algebraic loop.
//!
//! Everything is deterministic: the same config, initial pose and commands give bit-identical
//! outputs, and [`Plant::state`] / [`Plant::set_state`] resume a run bit-exactly.
pub mod anthropometry;
pub mod dynamics;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::controller::home_of;
use crate::error::{Error, Result};
use crate::model::{Joints, KinematicModel, N_JOINTS};
pub use anthropometry::ArmInertia;
pub use dynamics::{ArmDynamics, DynamicsTerms, JointMatrix};

/// Settings of a [`Plant`] (the plant FMU's parameters). Defaults: [`PlantConfig::default`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Subject height, m (scales the hand; the arm lengths come from the kinematic model).
    pub height_m: f64,
    /// Subject body mass, kg (scales every segment mass and inertia).
    pub mass_kg: f64,
    /// −3 dB bandwidth of each joint's position servo, Hz (module docs: the gains).
    pub bandwidth_hz: f64,
    /// Damping ratio ζ of each joint's position servo.
    pub damping_ratio: f64,
    /// |τ| limit of every joint drive, N·m (`f64::INFINITY` = none).
    pub torque_limit_n_m: f64,
    /// Factor on the kinematic model's velocity limits (`f64::INFINITY` = none).
    pub velocity_limit_scale: f64,
    /// Stiffness of the end stops at the model's joint limits, N·m/rad.
    pub end_stop_stiffness_n_m_per_rad: f64,
    /// Fixed integration step inside a communication step, s: a step of `dt` runs
    /// `⌈dt / substep_s⌉` equal RK4 sub-steps that add up to `dt` exactly.
    pub substep_s: f64,
    /// Standard deviation of the measured-θ noise, rad (0 = none).
    pub noise_std_rad: f64,
    /// Encoder resolution of the measured θ, rad (0 = none).
    pub quantisation_rad: f64,
    /// Seed of the noise stream (ChaCha8).
    pub seed: u64,
    /// Infinite bandwidth: θ = θ_cmd after each step (no dynamics).
    pub ideal: bool,
}

impl Default for PlantConfig {
    /// An adult male (1.77 m, the default kinematic model's subject; 73 kg, de Leva's male
    /// sample mean), 10 Hz servos with ζ = 0.7, 40 N·m drives (an assumed rating: FREE's is
    /// not published), the model's velocity limits, 10⁴ N·m/rad end stops, 0.1 ms sub-steps,
    /// no noise, no quantisation, seed 0, not ideal.
    fn default() -> Self {
        Self {
            height_m: 1.77,
            mass_kg: 73.0,
            bandwidth_hz: 10.0,
            damping_ratio: 0.7,
            torque_limit_n_m: 40.0,
            velocity_limit_scale: 1.0,
            end_stop_stiffness_n_m_per_rad: 1.0e4,
            substep_s: 1.0e-4,
            noise_std_rad: 0.0,
            quantisation_rad: 0.0,
            seed: 0,
            ideal: false,
        }
    }
}

fn invalid(field: &str, value: f64, reason: &str) -> Error {
    Error::InvalidInput {
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// `lo ≤ v ≤ hi` and not NaN (bounds may be infinite).
fn check_range(field: &str, v: f64, lo: f64, hi: f64, reason: &str) -> Result<()> {
    if v.is_nan() || v < lo || v > hi {
        Err(invalid(field, v, reason))
    } else {
        Ok(())
    }
}

/// `lo < v ≤ hi` and not NaN.
fn check_positive(field: &str, v: f64, hi: f64, reason: &str) -> Result<()> {
    if v.is_nan() || v <= 0.0 || v > hi {
        Err(invalid(field, v, reason))
    } else {
        Ok(())
    }
}

impl PlantConfig {
    /// Checks every field. Errors: [`Error::InvalidInput`] naming the field and its value.
    ///
    /// Accepted: `height_m` in [0.5, 2.5] m and `mass_kg` in [10, 300] kg (ranges that catch
    /// centimetres and grams); `bandwidth_hz`, `damping_ratio` finite and > 0 (ζ ≤ 10);
    /// `torque_limit_n_m`, `velocity_limit_scale` > 0 (infinity allowed);
    /// `end_stop_stiffness_n_m_per_rad` finite and > 0; `substep_s` in (0, 0.01] s;
    /// `noise_std_rad`, `quantisation_rad` finite and ≥ 0.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "height_m",
            self.height_m,
            0.5,
            2.5,
            "must be a height in metres in [0.5, 2.5]",
        )?;
        check_range(
            "mass_kg",
            self.mass_kg,
            10.0,
            300.0,
            "must be a body mass in kg in [10, 300]",
        )?;
        check_positive(
            "bandwidth_hz",
            self.bandwidth_hz,
            f64::MAX,
            "must be finite and > 0 (Hz)",
        )?;
        check_positive(
            "damping_ratio",
            self.damping_ratio,
            10.0,
            "must be in (0, 10]",
        )?;
        check_positive(
            "torque_limit_n_m",
            self.torque_limit_n_m,
            f64::INFINITY,
            "must be > 0 (N·m; infinity = no limit)",
        )?;
        check_positive(
            "velocity_limit_scale",
            self.velocity_limit_scale,
            f64::INFINITY,
            "must be > 0 (infinity = no limit)",
        )?;
        check_positive(
            "end_stop_stiffness_n_m_per_rad",
            self.end_stop_stiffness_n_m_per_rad,
            f64::MAX,
            "must be finite and > 0 (N·m/rad)",
        )?;
        check_positive("substep_s", self.substep_s, 0.01, "must be in (0, 0.01] s")?;
        check_range(
            "noise_std_rad",
            self.noise_std_rad,
            0.0,
            f64::MAX,
            "must be finite and >= 0 (rad)",
        )?;
        check_range(
            "quantisation_rad",
            self.quantisation_rad,
            0.0,
            f64::MAX,
            "must be finite and >= 0 (rad)",
        )?;
        Ok(())
    }

    /// Natural frequency ωn of each joint's servo, rad/s: `2π bandwidth_hz / β(ζ)` (module
    /// docs), so that the −3 dB bandwidth of the second-order joint is `bandwidth_hz`.
    pub fn natural_frequency_rad_s(&self) -> f64 {
        let z2 = self.damping_ratio * self.damping_ratio;
        let beta = (1.0 - 2.0 * z2 + (4.0 * z2 * z2 - 4.0 * z2 + 2.0).sqrt()).sqrt();
        2.0 * std::f64::consts::PI * self.bandwidth_hz / beta
    }
}

/// What the plant reports after a step (the state at the step's end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantOutput {
    /// Measured joint angles θ1..θ7 (noise and quantisation applied), rad.
    pub measured_theta_rad: Joints,
    /// Joint velocities θ̇1..θ̇7, rad/s.
    pub velocity_rad_s: Joints,
    /// Actuator torques τ1..τ7 (servo output after the torque limit), N·m.
    pub torque_n_m: Joints,
}

/// Serialisable dynamic state of a [`Plant`]: everything needed to resume bit-exactly (with
/// the same [`PlantConfig`] and model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// True joint angles θ1..θ7, rad.
    pub theta_rad: [f64; N_JOINTS],
    /// Joint velocities, rad/s.
    pub velocity_rad_s: [f64; N_JOINTS],
    /// Actuator torques at the end of the last step, N·m.
    pub torque_n_m: [f64; N_JOINTS],
    /// Measured joint angles of the last step, rad.
    pub measured_theta_rad: [f64; N_JOINTS],
    /// Position of the noise stream (32-bit words drawn since the seed).
    pub rng_word_pos: u64,
    /// Simulated time since [`Plant::reset`], s.
    pub time_s: f64,
    /// Steps since [`Plant::reset`].
    pub steps: u64,
}

/// The plant (see the module docs). `Clone` and `Send`; no allocation per step.
#[derive(Debug, Clone)]
pub struct Plant {
    config: PlantConfig,
    dynamics: ArmDynamics,
    omega_n_rad_s: f64,
    velocity_limit_rad_s: Joints,
    theta: Joints,
    velocity: Joints,
    torque: Joints,
    measured: Joints,
    rng: ChaCha8Rng,
    time_s: f64,
    steps: u64,
}

fn to_array(v: &Joints) -> [f64; N_JOINTS] {
    std::array::from_fn(|i| v[i])
}

fn check_joints(field: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(invalid(&format!("{field}[{i}]"), v[i], "must be finite")),
        None => Ok(()),
    }
}

impl Plant {
    /// A plant on `model` (the same kinematic model file as the controller) with `config`, at
    /// rest at the home pose (all joints 0, clamped into the limits; the controller's home).
    ///
    /// # Errors
    /// [`Error::InvalidInput`] from [`PlantConfig::validate`], or naming `substep_s` when it
    /// is too coarse for the stiffest mode: `substep_s · λ ≤ 1` (RK4 is stable to 2.8) for the
    /// fastest rate λ (rad/s) of the servo (`ωn · max(1, 2ζ)`) and of the end stops
    /// (`d / m_eff` with the stop damping `d = 2√(k M_ii)` and the effective inertia
    /// `m_eff = 1/(M⁻¹)_ii`, at the home pose).
    pub fn new(model: KinematicModel, config: PlantConfig) -> Result<Self> {
        config.validate()?;
        let inertia = ArmInertia::de_leva_male(&model, config.height_m, config.mass_kg);
        let velocity_limit_rad_s = model.velocity_limits_rad_s() * config.velocity_limit_scale;
        let home = home_of(&model);
        let mut dynamics = ArmDynamics::new(model, inertia);
        let omega_n_rad_s = config.natural_frequency_rad_s();
        if !config.ideal {
            let m = dynamics.mass_matrix(&home);
            let m_inv = m.cholesky().map(|c| c.inverse()).unwrap_or(m);
            let servo = omega_n_rad_s * (2.0 * config.damping_ratio).max(1.0);
            let k = config.end_stop_stiffness_n_m_per_rad;
            let (joint, stop) = (0..N_JOINTS)
                .map(|i| (i, 2.0 * (k * m[(i, i)]).sqrt() * m_inv[(i, i)]))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let rate = servo.max(stop);
            if config.substep_s * rate > 1.0 {
                return Err(invalid(
                    "substep_s",
                    config.substep_s,
                    &format!(
                        "too coarse for the stiffest mode ({rate:.1} rad/s: servo {servo:.1}, \
                         end stop of joint {} {stop:.1}); needs substep_s <= {:.3e} s, or lower \
                         bandwidth_hz / end_stop_stiffness_n_m_per_rad",
                        joint + 1,
                        1.0 / rate
                    ),
                ));
            }
        }
        let mut plant = Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
            dynamics,
            omega_n_rad_s,
            velocity_limit_rad_s,
            theta: home,
            velocity: Joints::zeros(),
            torque: Joints::zeros(),
            measured: home,
            time_s: 0.0,
            steps: 0,
        };
        plant.reset(&home);
        Ok(plant)
    }

    /// The settings.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The kinematic model.
    pub fn model(&self) -> &KinematicModel {
        self.dynamics.model()
    }

    /// The rigid-body dynamics (mass matrix, gravity, energies) of this plant.
    pub fn dynamics(&mut self) -> &mut ArmDynamics {
        &mut self.dynamics
    }

    /// The true joint angles θ (rad), before the sensor model.
    pub fn theta_rad(&self) -> Joints {
        self.theta
    }

    /// At rest at `theta0_rad` (rad): θ̇ = 0, time 0, the noise stream re-seeded, the torque the
    /// servo holds there (gravity compensation), the measured θ from the sensor rules applied
    /// to `theta0_rad`. Non-finite entries are replaced by the joint's range midpoint; finite
    /// entries are kept as given (outside the limits the end stops push back).
    pub fn reset(&mut self, theta0_rad: &Joints) {
        let lo = self.model().lower_limits_rad();
        let hi = self.model().upper_limits_rad();
        let theta0 = Joints::from_fn(|i, _| {
            if theta0_rad[i].is_finite() {
                theta0_rad[i]
            } else {
                0.5 * (lo[i] + hi[i])
            }
        });
        self.rng = ChaCha8Rng::seed_from_u64(self.config.seed);
        self.theta = theta0;
        self.velocity = Joints::zeros();
        let terms = self.dynamics.terms(&theta0, &Joints::zeros());
        self.torque = self.servo_torque(&terms, &theta0, &Joints::zeros(), &theta0);
        self.measured = self.sense(&theta0);
        self.time_s = 0.0;
        self.steps = 0;
    }

    /// Advances one communication step of `dt_s` seconds with the command `theta_cmd_rad`
    /// (rad, held over the step). The outputs then describe the state at the step's end.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a non-finite command (names the joint and value) or a
    /// `dt_s` that is not finite and > 0; [`Error::PlantDiverged`] when the integration leaves
    /// the finite numbers. On error the state is unchanged.
    pub fn step(&mut self, theta_cmd_rad: &Joints, dt_s: f64) -> Result<()> {
        check_joints("theta_cmd_rad", theta_cmd_rad.as_slice())?;
        if !dt_s.is_finite() || dt_s <= 0.0 {
            return Err(invalid("dt_s", dt_s, "must be finite and > 0 (s)"));
        }
        let (theta, velocity, torque) = if self.config.ideal {
            let gravity = self.dynamics.terms(theta_cmd_rad, &Joints::zeros());
            (
                *theta_cmd_rad,
                (theta_cmd_rad - self.theta) / dt_s,
                gravity.gravity_n_m,
            )
        } else {
            let n = (dt_s / self.config.substep_s * (1.0 - 1e-12))
                .ceil()
                .max(1.0);
            let h = dt_s / n;
            let (mut q, mut qd) = (self.theta, self.velocity);
            for _ in 0..n as u64 {
                (q, qd) = self.rk4(&q, &qd, theta_cmd_rad, h);
            }
            let terms = self.dynamics.terms(&q, &Joints::zeros());
            let torque = self.servo_torque(&terms, &q, &qd, theta_cmd_rad);
            (q, qd, torque)
        };
        for (name, v) in [
            ("theta_rad", &theta),
            ("velocity_rad_s", &velocity),
            ("torque_n_m", &torque),
        ] {
            if let Some(joint) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::PlantDiverged {
                    time_s: self.time_s + dt_s,
                    quantity: name,
                    joint: joint + 1,
                    value: v[joint],
                });
            }
        }
        self.theta = theta;
        self.velocity = velocity;
        self.torque = torque;
        self.measured = self.sense(&theta);
        self.time_s += dt_s;
        self.steps += 1;
        Ok(())
    }

    /// The outputs of the last step (or of [`reset`](Self::reset)).
    pub fn output(&self) -> PlantOutput {
        PlantOutput {
            measured_theta_rad: self.measured,
            velocity_rad_s: self.velocity,
            torque_n_m: self.torque,
        }
    }

    /// A copy of the dynamic state.
    pub fn state(&self) -> PlantState {
        PlantState {
            theta_rad: to_array(&self.theta),
            velocity_rad_s: to_array(&self.velocity),
            torque_n_m: to_array(&self.torque),
            measured_theta_rad: to_array(&self.measured),
            // ChaCha8's word position stays far below 2^64 in any simulation.
            rng_word_pos: u64::try_from(self.rng.get_word_pos()).unwrap_or(u64::MAX),
            time_s: self.time_s,
            steps: self.steps,
        }
    }

    /// Restores a state from [`state`](Self::state) of a plant with the same settings.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] naming the field (`state.theta_rad[3]`, …) of a non-finite
    /// value or a negative time; the state is then unchanged.
    pub fn set_state(&mut self, state: PlantState) -> Result<()> {
        check_joints("state.theta_rad", &state.theta_rad)?;
        check_joints("state.velocity_rad_s", &state.velocity_rad_s)?;
        check_joints("state.torque_n_m", &state.torque_n_m)?;
        check_joints("state.measured_theta_rad", &state.measured_theta_rad)?;
        check_range(
            "state.time_s",
            state.time_s,
            0.0,
            f64::MAX,
            "must be finite and >= 0 (s)",
        )?;
        self.theta = Joints::from(state.theta_rad);
        self.velocity = Joints::from(state.velocity_rad_s);
        self.torque = Joints::from(state.torque_n_m);
        self.measured = Joints::from(state.measured_theta_rad);
        self.rng = ChaCha8Rng::seed_from_u64(self.config.seed);
        self.rng.set_word_pos(u128::from(state.rng_word_pos));
        self.time_s = state.time_s;
        self.steps = state.steps;
        Ok(())
    }

    /// Servo torques (module docs) at `(q, q̇)` for the command `cmd`, N·m.
    fn servo_torque(&self, terms: &DynamicsTerms, q: &Joints, qd: &Joints, cmd: &Joints) -> Joints {
        let wn = self.omega_n_rad_s;
        let zeta = self.config.damping_ratio;
        let limit = self.config.torque_limit_n_m;
        let accel = Joints::from_fn(|i, _| {
            let v = self.velocity_limit_rad_s[i];
            let w_ref = (wn / (2.0 * zeta) * (cmd[i] - q[i])).clamp(-v, v);
            2.0 * zeta * wn * (w_ref - qd[i])
        });
        (terms.gravity_n_m + terms.mass * accel).map(|t| t.clamp(-limit, limit))
    }

    /// End-stop torques at `(q, q̇)`, N·m (one-sided, module docs).
    fn end_stop_torque(&self, terms: &DynamicsTerms, q: &Joints, qd: &Joints) -> Joints {
        let k = self.config.end_stop_stiffness_n_m_per_rad;
        let lo = self.model().lower_limits_rad();
        let hi = self.model().upper_limits_rad();
        Joints::from_fn(|i, _| {
            let d = 2.0 * (k * terms.mass[(i, i)]).sqrt();
            if q[i] > hi[i] {
                (-k * (q[i] - hi[i]) - d * qd[i]).min(0.0)
            } else if q[i] < lo[i] {
                (k * (lo[i] - q[i]) - d * qd[i]).max(0.0)
            } else {
                0.0
            }
        })
    }

    /// Joint accelerations at `(q, q̇)` for the held command, rad/s² (NaN when `M` is not
    /// positive definite, which only non-finite states produce).
    fn acceleration(&mut self, q: &Joints, qd: &Joints, cmd: &Joints) -> Joints {
        let terms = self.dynamics.terms(q, qd);
        let rhs = self.servo_torque(&terms, q, qd, cmd) + self.end_stop_torque(&terms, q, qd)
            - terms.bias_n_m
            - terms.gravity_n_m;
        match terms.mass.cholesky() {
            Some(ch) => ch.solve(&rhs),
            None => Joints::repeat(f64::NAN),
        }
    }

    /// One classical RK4 step of length `h` s.
    fn rk4(&mut self, q: &Joints, qd: &Joints, cmd: &Joints, h: f64) -> (Joints, Joints) {
        let a1 = self.acceleration(q, qd, cmd);
        let (q2, qd2) = (q + qd * (0.5 * h), qd + a1 * (0.5 * h));
        let a2 = self.acceleration(&q2, &qd2, cmd);
        let (q3, qd3) = (q + qd2 * (0.5 * h), qd + a2 * (0.5 * h));
        let a3 = self.acceleration(&q3, &qd3, cmd);
        let (q4, qd4) = (q + qd3 * h, qd + a3 * h);
        let a4 = self.acceleration(&q4, &qd4, cmd);
        (
            q + (qd + qd2 * 2.0 + qd3 * 2.0 + qd4) * (h / 6.0),
            qd + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
        )
    }

    /// The sensor model: noise (when σ > 0), then quantisation (when > 0).
    fn sense(&mut self, theta: &Joints) -> Joints {
        let sigma = self.config.noise_std_rad;
        let quantum = self.config.quantisation_rad;
        let mut m = *theta;
        if sigma > 0.0 {
            for x in m.iter_mut() {
                let n: f64 = self.rng.sample(StandardNormal);
                *x += sigma * n;
            }
        }
        if quantum > 0.0 {
            m.apply(|x| *x = (*x / quantum).round() * quantum);
        }
        m
    }
}

#[cfg(test)]
mod tests;
