//! The per-tick controller shared by the FMU and the offline `freexo ik`: ONE code path.
//!
//! A [`Controller`] holds the kinematic model, its FK/Jacobian scratch [`Data`], the CTPPG-IK
//! solver, the MLS-SVR girdle predictor, a causal low-pass filter per predicted angle and the
//! last joint solution. [`Controller::tick`] runs one control tick (nominally 1 ms):
//!
//! 1. **Humerus angles** (φpo, φaz), CONVENTIONS "Humerus angles": by default those of the
//!    *exoskeleton's own upper arm*, `u = unit(O_e − O_s)` (GH centre → elbow centre) from
//!    forward kinematics of the **last solution** θ (the arm that the girdle rhythm belongs
//!    to; with a 1 ms tick it lags the human by one tick). When the caller measures the
//!    human humerus (mocap, IMU), it passes [`TickInput::humerus_rad`] instead.
//! 2. **Prediction** `[φed, φpr] = f(φpo, φaz)` with the MLS-SVR model (input order per
//!    erratum 2), through [`MlsSvrModel::predict_girdle_certified`]: the model's certified
//!    Chebyshev surrogate ([`crate::mlssvr::surrogate`], within 5e-7 rad of the exact
//!    prediction, checked when the controller is built) inside the training inputs' box, the
//!    exact allocation-free kernel sum outside it. **Outside the training data** the
//!    controller does not follow the model's extrapolation but a continuous extension
//!    ([`RhythmExtension`], a decision beyond the paper and CONVENTIONS, docs/closed-loop.md):
//!    f exactly inside the support vectors' box; across the azimuths the data never visited
//!    (the arc that holds the branch cut −3π/4 ≡ 5π/4) a linear blend from the box's upper
//!    azimuth edge to its lower one, so the target is periodic in φaz; φpo clamped into the
//!    box; and below the box's smallest φpo a blend towards one azimuth-free target at the
//!    hanging arm (φpo = 0), so the target is a continuous function of the humerus direction
//!    on the whole sphere. The model's own extrapolation jumps at the branch cut (φaz is
//!    wrapped there, the MLS-SVR is not periodic): fed back through the IK, the jump moved the
//!    arm back across the cut the next tick, and the controller chattered at up to 19 rad/s
//!    wherever the arm hung near the cut (synthetic ADL trajectory). Inside the box — every
//!    frame a model was trained on — nothing changes, bit for bit.
//! 3. **Causal low-pass** of each predicted angle: a Butterworth low-pass of order
//!    [`ControllerConfig::filter_order`] and cutoff [`ControllerConfig::filter_cutoff_hz`] at
//!    the tick rate, run sample by sample (erratum 7: the paper's zero-phase 15 Hz filter needs
//!    the future and is offline only; this one is causal and therefore lags: a 2nd-order
//!    Butterworth delays a slow signal by about `√2 / (2π f_c)` s, ≈ 15 ms at 15 Hz). The
//!    filter starts in the steady state of its first input (no start-up transient). A cutoff
//!    ≤ 0 switches it off.
//! 4. **One CTPPG-IK solve** ([`crate::ik::CtppgSolver::solve`]) to the wrist target with the
//!    filtered prediction as the girdle target θ̂ = [θ̂1, θ̂2], warm-started from the last
//!    solution (or [`TickInput::warm_start_rad`]).
//!
//! The dynamic state ([`ControllerState`]: last θ, filter delay lines) is serialisable, so the
//! FMU can save, restore and serialise it.

use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use crate::dls::DlsParams;
use crate::error::{Error, Result};
use crate::filter::{Butterworth, StreamingFilter, StreamingFilterState};
use crate::human::angles::humerus_angles;
use crate::ik::{CtppgParams, CtppgSolver, IkSolution};
use crate::kinematics::{Data, forward_kinematics};
use crate::mlssvr::MlsSvrModel;
use crate::mlssvr::surrogate::support_box;
use crate::model::{Joints, KinematicModel, N_JOINTS};
use std::f64::consts::TAU;

/// The girdle target the controller follows, as a function of the humerus angles: the model's
/// prediction `f` inside the training inputs' box and a continuous extension outside it (module
/// docs, step 2). Angles in rad; `f` maps [φpo, φaz] → [φed, φpr].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RhythmExtension {
    /// Lower corner [φpo, φaz] of the training inputs' box (the support vectors'), rad.
    pub lo_rad: [f64; 2],
    /// Upper corner [φpo, φaz] of the training inputs' box, rad.
    pub hi_rad: [f64; 2],
    /// Target [φed, φpr] at the hanging arm (φpo = 0): the mean over the azimuth circle of the
    /// extension at the box's smallest φpo, rad.
    pub pole_rad: [f64; 2],
}

/// Azimuths averaged for [`RhythmExtension::pole_rad`] (midpoints of equal arcs).
const POLE_AZIMUTHS: usize = 360;

impl RhythmExtension {
    /// The extension of `f` for `predictor`'s training inputs' box (its support vectors',
    /// in input units).
    ///
    /// # Errors
    /// [`Error::ShapeMismatch`] when the predictor is not 2 → 2 or has no support vectors;
    /// `f`'s errors.
    pub fn new(predictor: &MlsSvrModel, f: impl Fn([f64; 2]) -> Result<[f64; 2]>) -> Result<Self> {
        let sv = predictor.support_vectors();
        let Some((lo_rad, hi_rad)) = support_box(predictor) else {
            return Err(Error::ShapeMismatch {
                field: "controller predictor support vectors".into(),
                expected: "n ≥ 1 rows of [phi_po, phi_az]".into(),
                found: format!("{}×{}", sv.nrows(), sv.ncols()),
            });
        };
        let mut r = Self {
            lo_rad,
            hi_rad,
            pole_rad: [0.0; 2],
        };
        let mut sum = [0.0; 2];
        for k in 0..POLE_AZIMUTHS {
            let az = lo_rad[1] + TAU * (k as f64 + 0.5) / POLE_AZIMUTHS as f64;
            let y = r.ring(lo_rad[0], az, &f)?;
            sum[0] += y[0];
            sum[1] += y[1];
        }
        r.pole_rad = sum.map(|v| v / POLE_AZIMUTHS as f64);
        Ok(r)
    }

    /// True when `x` = [φpo, φaz] (rad) lies in the training inputs' box, where
    /// [`eval`](Self::eval) is `f(x)` itself.
    #[must_use]
    pub fn contains(&self, x: [f64; 2]) -> bool {
        (0..2).all(|a| x[a] >= self.lo_rad[a] && x[a] <= self.hi_rad[a])
    }

    /// The girdle target [φed, φpr] (rad) at humerus angles `x` = [φpo, φaz] (rad; φaz on
    /// any branch): `f(x)` inside the box; outside, φpo clamped into the box's range, φaz
    /// outside the box's azimuths blended linearly in angle from `f` at the upper azimuth edge
    /// to `f` at the lower one across the unvisited arc, and below the box's smallest φpo a
    /// linear blend (in φpo) towards [`pole_rad`](Self::pole_rad) at φpo = 0. Non-finite
    /// inputs go to `f` unchanged (which gives NaN).
    ///
    /// # Errors
    /// `f`'s errors.
    pub fn eval(&self, x: [f64; 2], f: impl Fn([f64; 2]) -> Result<[f64; 2]>) -> Result<[f64; 2]> {
        if self.contains(x) || !x.iter().all(|v| v.is_finite()) {
            return f(x);
        }
        let po = x[0].clamp(self.lo_rad[0], self.hi_rad[0]);
        let y = self.ring(po, x[1], &f)?;
        if x[0] >= self.lo_rad[0] {
            return Ok(y);
        }
        let w = (x[0] / self.lo_rad[0]).max(0.0);
        Ok([0, 1].map(|t| w * y[t] + (1.0 - w) * self.pole_rad[t]))
    }

    /// The extension at a φpo inside the box's range, any φaz (rad).
    fn ring(
        &self,
        po: f64,
        az: f64,
        f: &impl Fn([f64; 2]) -> Result<[f64; 2]>,
    ) -> Result<[f64; 2]> {
        let (lo, hi) = (self.lo_rad[1], self.hi_rad[1]);
        if az >= lo && az <= hi {
            return f([po, az]);
        }
        let width = hi - lo;
        let d = (az - lo).rem_euclid(TAU);
        if d <= width {
            return f([po, lo + d]);
        }
        let arc = TAU - width;
        let s = ((d - width) / arc).clamp(0.0, 1.0);
        let (a, b) = (f([po, hi])?, f([po, lo])?);
        Ok([0, 1].map(|t| (1.0 - s) * a[t] + s * b[t]))
    }
}

/// Settings of a [`Controller`] (the FMU's parameters). Build with
/// [`ControllerConfig::for_model`] and change fields; [`Controller::new`] validates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    /// Girdle gain k of `Δθ_{1,2} = k(θ̂ − θ)_{1,2}` per iteration (dimensionless, in (0, 2);
    /// the product of the paper's two gains, erratum 1).
    pub girdle_gain: f64,
    /// Orientation tolerance on |e_ω|, rad.
    pub orientation_tol_rad: f64,
    /// Girdle tolerance on max|θi − θ̂i|, rad (paper §4.3: 3.5e-3).
    pub girdle_tol_rad: f64,
    /// Position tolerance on |e_v|, m.
    pub position_tol_m: f64,
    /// Stall criterion on max|Δθi| of a step, rad.
    pub step_tol_rad: f64,
    /// Iteration cap per tick (≥ 1).
    pub max_iterations: u32,
    /// Largest joint change per iteration (inf-norm), rad.
    pub max_step_rad: f64,
    /// Largest DLS damping λmax of the orientation step (= its switch-on threshold ε), rad/rad.
    pub orientation_damping: f64,
    /// Largest DLS damping λmax of the position step (= its threshold ε), m/rad.
    pub position_damping: f64,
    /// Joint lower limits θ1..θ7, rad (replace the model file's).
    pub joint_lower_rad: [f64; N_JOINTS],
    /// Joint upper limits θ1..θ7, rad (replace the model file's).
    pub joint_upper_rad: [f64; N_JOINTS],
    /// Restrict each tick's joint change to the model's velocity limits × `tick_s`.
    pub velocity_window: bool,
    /// Cutoff of the causal low-pass on the predicted girdle angles, Hz (≤ 0: no filter).
    pub filter_cutoff_hz: f64,
    /// Butterworth order of that filter (1..=12).
    pub filter_order: usize,
    /// Tick length, s (the filter's sample period; the velocity window's dt).
    pub tick_s: f64,
}

impl ControllerConfig {
    /// Defaults for `model`: CTPPG-IK's defaults (see [`CtppgParams`]), the model's joint
    /// limits, no velocity window, a 2nd-order 15 Hz causal filter, 1 ms tick.
    pub fn for_model(model: &KinematicModel) -> Self {
        let lo = model.lower_limits_rad();
        let hi = model.upper_limits_rad();
        Self {
            girdle_gain: 1.0,
            orientation_tol_rad: 1e-6,
            girdle_tol_rad: 3.5e-3,
            position_tol_m: 1e-6,
            step_tol_rad: 1e-7,
            max_iterations: 50,
            max_step_rad: 0.5,
            orientation_damping: 0.05,
            position_damping: 0.002,
            joint_lower_rad: std::array::from_fn(|i| lo[i]),
            joint_upper_rad: std::array::from_fn(|i| hi[i]),
            velocity_window: false,
            filter_cutoff_hz: 15.0,
            filter_order: 2,
            tick_s: 1e-3,
        }
    }

    fn solver(&self) -> Result<CtppgSolver> {
        let params = CtppgParams::default()
            .girdle_gain(self.girdle_gain)
            .girdle_tol_rad(self.girdle_tol_rad)
            .stop(|s| {
                s.orientation_tol_rad(self.orientation_tol_rad)
                    .position_tol_m(self.position_tol_m)
                    .step_tol_rad(self.step_tol_rad)
                    .max_iterations(self.max_iterations)
                    .max_step_rad(self.max_step_rad)
                    .tick_s(self.velocity_window.then_some(self.tick_s))
            })
            .orientation_dls(DlsParams::new(
                self.orientation_damping,
                self.orientation_damping,
            ))
            .position_dls(DlsParams::new(self.position_damping, self.position_damping))
            .check()?;
        Ok(CtppgSolver::new(params))
    }

    fn filter(&self) -> Result<Option<StreamingFilter>> {
        if !self.tick_s.is_finite() || self.tick_s <= 0.0 {
            return Err(Error::InvalidInput {
                field: "tick_s".into(),
                value: self.tick_s.to_string(),
                reason: "must be finite and > 0".into(),
            });
        }
        if self.filter_cutoff_hz.is_nan() {
            return Err(Error::InvalidInput {
                field: "filter_cutoff_hz".into(),
                value: "NaN".into(),
                reason: "must be a number (<= 0 switches the filter off)".into(),
            });
        }
        if self.filter_cutoff_hz <= 0.0 {
            return Ok(None);
        }
        let bw =
            Butterworth::low_pass(self.filter_order, self.filter_cutoff_hz, 1.0 / self.tick_s)?;
        Ok(Some(bw.streaming()?))
    }
}

/// Column names of a wrist-target trajectory table, in [`TickInput::target`]'s order: position
/// `target_px, target_py, target_pz` (m, thorax/base frame), then the unit quaternion
/// `target_qw, target_qx, target_qy, target_qz`. The FMU's input names and the CSV tables fed to
/// it (`freexo ik --fmu-inputs`, the ADL trajectory, closed-loop runs) use these.
pub const TARGET_COLUMNS: [&str; 7] = [
    "target_px",
    "target_py",
    "target_pz",
    "target_qw",
    "target_qx",
    "target_qy",
    "target_qz",
];

/// Inputs of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickInput {
    /// Wrist-centre target pose in the thorax (base) frame, metres / unit quaternion.
    pub target: Isometry3<f64>,
    /// Warm start θ (rad) instead of the last solution (e.g. measured joint angles).
    pub warm_start_rad: Option<Joints>,
    /// Measured humerus angles [φpo, φaz] (rad) instead of the exoskeleton's upper arm.
    pub humerus_rad: Option<[f64; 2]>,
}

/// Outputs of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// The CTPPG-IK solution: θ (rad), iterations, orientation error (rad), girdle errors
    /// `θ̂ − θ` (rad), position error (m), termination.
    pub solution: IkSolution,
    /// Humerus angles [φpo, φaz] used as the predictor's input, rad.
    pub humerus_rad: [f64; 2],
    /// Unfiltered girdle target [φed, φpr], rad: the MLS-SVR prediction inside its training
    /// box, its [`RhythmExtension`] outside.
    pub predicted_rad: [f64; 2],
    /// Filtered prediction = the girdle target θ̂ given to the IK, rad.
    pub girdle_target_rad: [f64; 2],
}

/// Serialisable dynamic state of a [`Controller`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    /// Last solution θ1..θ7, rad.
    pub theta_rad: [f64; N_JOINTS],
    /// Filter delay lines of φed and φpr (`None` when the filter is off).
    pub filters: Option<[StreamingFilterState; 2]>,
    /// Whether the filters have seen their first sample (they start in its steady state).
    pub filters_primed: bool,
    /// Ticks run since construction or [`Controller::reset`].
    pub ticks: u64,
}

/// The per-tick controller (see the module docs).
#[derive(Debug, Clone)]
pub struct Controller {
    model: KinematicModel,
    data: Data,
    solver: CtppgSolver,
    predictor: MlsSvrModel,
    rhythm: RhythmExtension,
    filters: Option<[StreamingFilter; 2]>,
    /// Scratch of the same layout as `filters`: a tick filters on it and swaps it in only when
    /// the IK succeeds (so an error leaves the state unchanged; `clone_from` reuses its
    /// buffers, so a tick does not allocate).
    filters_next: Option<[StreamingFilter; 2]>,
    filters_primed: bool,
    theta: Joints,
    home: Joints,
    ticks: u64,
    config: ControllerConfig,
}

/// The home pose: every joint at 0 clamped into its limits (θ6 = 0 is the extended elbow).
pub(crate) fn home_of(model: &KinematicModel) -> Joints {
    model.clamp_to_limits(&Joints::zeros())
}

impl Controller {
    /// A controller for `model` (its joint limits replaced by the config's) and `predictor`
    /// (a 2-input, 2-output MLS-SVR model), starting at the home pose.
    ///
    /// # Errors
    /// Invalid settings (named field and value), limits rejected by the model, or a predictor
    /// that is not 2→2.
    pub fn new(
        model: &KinematicModel,
        predictor: MlsSvrModel,
        config: ControllerConfig,
    ) -> Result<Self> {
        if predictor.dim_in() != 2 || predictor.dim_out() != 2 {
            return Err(Error::ShapeMismatch {
                field: "controller predictor".into(),
                expected: "2 inputs [phi_po, phi_az], 2 outputs [phi_ed, phi_pr]".into(),
                found: format!(
                    "{} inputs, {} outputs",
                    predictor.dim_in(),
                    predictor.dim_out()
                ),
            });
        }
        let mut spec = model.spec().clone();
        for (j, js) in spec.joints.iter_mut().enumerate() {
            js.lower_rad = config.joint_lower_rad[j];
            js.upper_rad = config.joint_upper_rad[j];
        }
        let model = KinematicModel::new(spec)?;
        let solver = config.solver()?;
        let filters = config.filter()?.map(|f| [f.clone(), f]);
        let home = home_of(&model);
        // Build (or share) the certified surrogate now, not in the first tick.
        let _ = predictor.girdle_surrogate();
        let rhythm = RhythmExtension::new(&predictor, |x| predictor.predict_girdle_certified(x))?;
        // `data` always holds FK at `data.q()` (see `tick`).
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &home);
        Ok(Self {
            data,
            model,
            solver,
            predictor,
            rhythm,
            filters_next: filters.clone(),
            filters,
            filters_primed: false,
            theta: home,
            home,
            ticks: 0,
            config,
        })
    }

    /// The model in use (with the config's joint limits).
    pub fn model(&self) -> &KinematicModel {
        &self.model
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The CTPPG-IK solver built from the settings.
    pub fn solver(&self) -> &CtppgSolver {
        &self.solver
    }

    /// The predictor.
    pub fn predictor(&self) -> &MlsSvrModel {
        &self.predictor
    }

    /// The girdle target's extension outside the predictor's training box (module docs).
    pub fn rhythm(&self) -> &RhythmExtension {
        &self.rhythm
    }

    /// The home pose θ (rad): all joints 0, clamped into the limits.
    pub fn home_rad(&self) -> Joints {
        self.home
    }

    /// The last solution θ (rad); the home pose before the first tick.
    pub fn theta_rad(&self) -> Joints {
        self.theta
    }

    /// Runs one tick (see the module docs).
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for non-finite inputs or a non-finite prediction; the state is
    /// then unchanged (the caller holds its last output).
    pub fn tick(&mut self, input: &TickInput) -> Result<TickOutput> {
        let q_start = input.warm_start_rad.unwrap_or(self.theta);
        let humerus_rad = match input.humerus_rad {
            Some(h) => h,
            None => {
                // The last solve left FK (and the Jacobian) at its solution in `data`, which
                // is `q_start` unless a warm start was given or the state was set: compute FK
                // only when `data` holds another configuration (bitwise; FK is a function
                // of θ, so the humerus angles are the same either way).
                if self
                    .data
                    .q()
                    .iter()
                    .zip(q_start.iter())
                    .any(|(a, b)| a.to_bits() != b.to_bits())
                {
                    forward_kinematics(&self.model, &mut self.data, &q_start);
                }
                let h = humerus_angles(self.data.gh_centre_m(), self.data.elbow_centre_m())?;
                [h.phi_po_rad, h.phi_az_rad]
            }
        };
        let predictor = &self.predictor;
        let predicted_rad = self
            .rhythm
            .eval(humerus_rad, |x| predictor.predict_girdle_certified(x))?;
        if predicted_rad.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidInput {
                field: "humerus angles [phi_po, phi_az]".into(),
                value: format!("{humerus_rad:?}"),
                reason: "the girdle prediction is not finite".into(),
            });
        }
        // Filter on a copy so that an IK error leaves the state unchanged.
        self.filters_next.clone_from(&self.filters);
        let girdle_target_rad = match self.filters_next.as_mut() {
            None => predicted_rad,
            Some(f) => {
                if !self.filters_primed {
                    f[0].reset_to(predicted_rad[0]);
                    f[1].reset_to(predicted_rad[1]);
                }
                [f[0].step(predicted_rad[0]), f[1].step(predicted_rad[1])]
            }
        };
        let solution = self.solver.solve(
            &self.model,
            &mut self.data,
            &input.target,
            girdle_target_rad,
            &q_start,
        )?;
        std::mem::swap(&mut self.filters, &mut self.filters_next);
        self.filters_primed = true;
        self.theta = solution.q;
        self.ticks += 1;
        Ok(TickOutput {
            solution,
            humerus_rad,
            predicted_rad,
            girdle_target_rad,
        })
    }

    /// Runs [`tick`](Self::tick) over a trajectory of wrist targets (one per tick), as the
    /// offline `freexo ik` does; stops at the first error.
    ///
    /// # Errors
    /// As [`tick`](Self::tick), with the failing sample's index in the field name.
    pub fn run(&mut self, targets: &[Isometry3<f64>]) -> Result<Vec<TickOutput>> {
        targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                self.tick(&TickInput {
                    target: *t,
                    warm_start_rad: None,
                    humerus_rad: None,
                })
                .map_err(|e| Error::InvalidInput {
                    field: format!("target[{i}]"),
                    value: format!("{:?}", t.translation.vector.as_slice()),
                    reason: e.to_string(),
                })
            })
            .collect()
    }

    /// A copy of the dynamic state.
    pub fn state(&self) -> ControllerState {
        ControllerState {
            theta_rad: std::array::from_fn(|i| self.theta[i]),
            filters: self.filters.as_ref().map(|f| [f[0].state(), f[1].state()]),
            filters_primed: self.filters_primed,
            ticks: self.ticks,
        }
    }

    /// Restores a state from [`state`](Self::state) of a controller with the same settings.
    ///
    /// # Errors
    /// [`Error::InvalidInput`] for a non-finite θ or a filter layout that does not match.
    pub fn set_state(&mut self, state: &ControllerState) -> Result<()> {
        if let Some(v) = state.theta_rad.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidInput {
                field: "controller state theta_rad".into(),
                value: v.to_string(),
                reason: "must be finite".into(),
            });
        }
        match (self.filters.as_mut(), &state.filters) {
            (Some(f), Some(s)) => {
                f[0].set_state(&s[0])?;
                f[1].set_state(&s[1])?;
            }
            (None, None) => {}
            _ => {
                return Err(Error::InvalidInput {
                    field: "controller state filters".into(),
                    value: format!("{}", state.filters.is_some()),
                    reason: "filter on/off differs from this controller's settings".into(),
                });
            }
        }
        self.theta = Joints::from_column_slice(&state.theta_rad);
        self.filters_primed = state.filters_primed;
        self.ticks = state.ticks;
        Ok(())
    }

    /// Back to the just-constructed state (home pose, filters unprimed).
    pub fn reset(&mut self) {
        self.theta = self.home;
        self.filters_primed = false;
        if let Some(f) = self.filters.as_mut() {
            f[0].reset();
            f[1].reset();
        }
        self.ticks = 0;
    }

    /// Wrist-centre pose at θ, thorax frame (FK; uses the controller's scratch).
    pub fn wrist_pose(&mut self, theta: &Joints) -> Isometry3<f64> {
        forward_kinematics(&self.model, &mut self.data, theta);
        self.data.wrist_pose()
    }

    /// GH and elbow centres at θ, thorax frame, metres.
    pub fn gh_and_elbow_m(&mut self, theta: &Joints) -> (Vector3<f64>, Vector3<f64>) {
        forward_kinematics(&self.model, &mut self.data, theta);
        (self.data.gh_centre_m(), self.data.elbow_centre_m())
    }
}

/// A synthetic ADL-like wrist trajectory for tests, benches and the FMU's input CSV: the
/// model's wrist-centre poses along smooth joint motions (reach forward, lift to the mouth,
/// side reach) at `1 / tick_s` samples per second for `duration_s`. The girdle joints follow
/// `rhythm` of the exoskeleton's own humerus angles, so a controller whose predictor learned
/// `rhythm` can track it. Returns (θ per sample, wrist pose per sample).
pub fn synthetic_adl_trajectory(
    model: &KinematicModel,
    duration_s: f64,
    tick_s: f64,
    rhythm: impl Fn([f64; 2]) -> [f64; 2],
) -> (Vec<Joints>, Vec<Isometry3<f64>>) {
    let n = (duration_s / tick_s).round().max(1.0) as usize;
    let mut data = Data::new(model);
    let mut thetas = Vec::with_capacity(n);
    let mut poses = Vec::with_capacity(n);
    let tau = std::f64::consts::TAU;
    for k in 0..n {
        let t = k as f64 * tick_s;
        // A slow (0.2 Hz) cycle through three ADL-like postures, smooth in time.
        let w = tau * 0.2 * t;
        let mut q = Joints::zeros();
        q[2] = 0.35 + 0.35 * w.sin();
        q[3] = 0.55 + 0.35 * (0.5 * w).sin();
        q[4] = 0.20 * (0.7 * w).cos();
        q[5] = 1.10 + 0.55 * (w + 0.6).sin();
        q[6] = 0.30 * (0.9 * w).sin();
        let q = model.clamp_to_limits(&q);
        // Girdle joints from the rhythm of the resulting humerus direction (θ1,2 do not
        // change the upper arm's direction, only its position).
        forward_kinematics(model, &mut data, &q);
        let mut q = q;
        if let Ok(h) = humerus_angles(data.gh_centre_m(), data.elbow_centre_m()) {
            let g = rhythm([h.phi_po_rad, h.phi_az_rad]);
            q[0] = g[0];
            q[1] = g[1];
        }
        let q = model.clamp_to_limits(&q);
        forward_kinematics(model, &mut data, &q);
        thetas.push(q);
        poses.push(data.wrist_pose());
    }
    (thetas, poses)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlssvr::{MlsSvr, synthetic};

    fn small_model() -> MlsSvrModel {
        let d = synthetic::girdle_trials(4, 60, 10.0, 0.0, 7);
        MlsSvr::params()
            .gamma(100.0)
            .lambda(1.0)
            .p(2.0)
            .fit(&d.x, &d.y)
            .unwrap()
    }

    fn controller(cutoff_hz: f64) -> Controller {
        let model = KinematicModel::free_default();
        let mut cfg = ControllerConfig::for_model(&model);
        cfg.filter_cutoff_hz = cutoff_hz;
        Controller::new(&model, small_model(), cfg).unwrap()
    }

    #[test]
    fn tracks_a_synthetic_adl_trajectory_with_girdle_within_tolerance() {
        let mut c = controller(15.0);
        let (_, poses) = synthetic_adl_trajectory(c.model(), 2.0, 1e-3, synthetic::girdle_rhythm);
        let out = c.run(&poses).unwrap();
        let ok = out
            .iter()
            .skip(50)
            .filter(|o| {
                o.solution
                    .girdle_error_rad
                    .iter()
                    .all(|e| e.abs() <= 3.5e-3)
            })
            .count();
        assert!(
            ok as f64 >= 0.99 * (out.len() - 50) as f64,
            "{ok} of {}",
            out.len() - 50
        );
        let worst_ori = out
            .iter()
            .skip(50)
            .map(|o| o.solution.orientation_error_rad)
            .fold(0.0, f64::max);
        assert!(worst_ori < 1e-3, "orientation error {worst_ori} rad");
    }

    #[test]
    fn rhythm_extension_is_the_model_inside_its_box_and_continuous_on_the_sphere() {
        use crate::human::angles::wrap_azimuth;
        use std::f64::consts::PI;
        let m = small_model();
        let f = |x: [f64; 2]| -> Result<[f64; 2]> {
            let mut o = [0.0; 2];
            m.predict_into(&x, &mut o)?;
            Ok(o)
        };
        let ext = RhythmExtension::new(&m, f).unwrap();
        let (lo, hi) = (ext.lo_rad, ext.hi_rad);
        assert!(lo[0] > 0.0 && hi[1] - lo[1] < 2.0 * PI, "{lo:?} {hi:?}");
        // Inside the box: the model itself, bit for bit.
        for (u, v) in [(0.0, 0.0), (0.3, 0.7), (1.0, 1.0), (0.5, 0.2)] {
            let x = [lo[0] + u * (hi[0] - lo[0]), lo[1] + v * (hi[1] - lo[1])];
            assert_eq!(ext.eval(x, f).unwrap(), f(x).unwrap());
        }
        // At the hanging arm: one target whatever the azimuth.
        for a in [-2.0, 0.0, 1.0, 3.0] {
            assert_eq!(ext.eval([0.0, a], f).unwrap(), ext.pole_rad);
        }
        // Continuous on the sphere: humerus directions along small circles about the pole
        // (every azimuth, the branch cut included) and along meridians through the pole, in
        // steps of 1e-4 rad of arc: the target never moves by more than a Lipschitz-sized
        // step (no jump at the branch cut, the box's edges or the pole).
        let g = |dir: Vector3<f64>| {
            let u = dir.normalize();
            let po = (-u.y).acos();
            let az = wrap_azimuth(u.x.atan2(u.z));
            ext.eval([po, az], f).unwrap()
        };
        let dir =
            |po: f64, az: f64| Vector3::new(po.sin() * az.sin(), -po.cos(), po.sin() * az.cos());
        let step = 1e-4;
        let mut worst = 0.0f64;
        let mut sweep = |pts: &mut dyn Iterator<Item = Vector3<f64>>| {
            let mut prev: Option<[f64; 2]> = None;
            for d in pts {
                let y = g(d);
                if let Some(p) = prev {
                    worst = worst.max((y[0] - p[0]).abs()).max((y[1] - p[1]).abs());
                }
                prev = Some(y);
            }
        };
        for po in [
            0.05,
            lo[0] * 0.5,
            lo[0],
            0.5 * (lo[0] + hi[0]),
            hi[0],
            hi[0] + 0.2,
        ] {
            let n = (2.0 * PI * po.sin() / step).ceil() as usize;
            sweep(&mut (0..=n).map(|k| dir(po, -0.75 * PI + 2.0 * PI * k as f64 / n as f64)));
        }
        for az in [-0.75 * PI, 0.0, 0.5 * (lo[1] + hi[1]), 2.0] {
            let n = (2.0 / step) as usize;
            // From φpo = 1 on one side of the pole to φpo = 1 on the other.
            sweep(&mut (0..=n).map(|k| {
                let t = -1.0 + 2.0 * k as f64 / n as f64;
                dir(t.abs(), if t < 0.0 { az + PI } else { az })
            }));
        }
        assert!(
            worst < 1e-3,
            "largest target change per 1e-4 rad of arc: {worst}"
        );
    }

    #[test]
    fn state_round_trip_reproduces_the_next_ticks() {
        let mut a = controller(15.0);
        let (_, poses) = synthetic_adl_trajectory(a.model(), 0.2, 1e-3, synthetic::girdle_rhythm);
        a.run(&poses[..100]).unwrap();
        let saved = serde_json::to_string(&a.state()).unwrap();
        let rest_a = a.run(&poses[100..]).unwrap();
        let mut b = controller(15.0);
        b.set_state(&serde_json::from_str(&saved).unwrap()).unwrap();
        let rest_b = b.run(&poses[100..]).unwrap();
        for (x, y) in rest_a.iter().zip(&rest_b) {
            assert_eq!(x.solution.q, y.solution.q);
        }
    }

    #[test]
    fn causal_filter_lags_and_unfiltered_does_not() {
        let mut f = controller(5.0);
        let mut u = controller(0.0);
        let (_, poses) = synthetic_adl_trajectory(f.model(), 0.3, 1e-3, synthetic::girdle_rhythm);
        let of = f.run(&poses).unwrap();
        let ou = u.run(&poses).unwrap();
        assert!(ou.iter().all(|o| o.girdle_target_rad == o.predicted_rad));
        let differs = of
            .iter()
            .skip(1)
            .any(|o| (o.girdle_target_rad[0] - o.predicted_rad[0]).abs() > 1e-9);
        assert!(differs, "a 5 Hz filter must change a moving prediction");
    }

    #[test]
    fn non_finite_target_is_an_error_and_keeps_the_state() {
        let mut c = controller(15.0);
        let before = c.state();
        let mut bad = Isometry3::identity();
        bad.translation.vector.x = f64::NAN;
        let r = c.tick(&TickInput {
            target: bad,
            warm_start_rad: None,
            humerus_rad: None,
        });
        assert!(r.is_err());
        assert_eq!(c.state(), before);
    }

    #[test]
    fn bad_settings_are_rejected_with_their_name() {
        let model = KinematicModel::free_default();
        let mut cfg = ControllerConfig::for_model(&model);
        cfg.girdle_gain = 3.0;
        let e = Controller::new(&model, small_model(), cfg)
            .unwrap_err()
            .to_string();
        assert!(e.contains("girdle_gain"), "{e}");
    }
}
