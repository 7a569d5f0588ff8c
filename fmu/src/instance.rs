//! The generic side of one FMU instance, for any [`Model`]: variable storage, parameter
//! freezing, the get/set checks, step arithmetic, time, and the FMU state (snapshot/restore).
//!
//! Safe code only and no FMI type: the FFI layer (`ffi/`) converts pointers and statuses and
//! runs the state machine; this module never sees them, and it never names a model's fields
//! (the model reads and writes [`Values`]). Every instance owns all its data (no globals), so
//! instances are independent and `Send`. `ffi/` holds instances as `Box<dyn Fmu>`, so one
//! binary serves every model of [`crate::models`].
//!
//! Step semantics (every model; also in `documentation/index.html`):
//! - one internal tick is [`TICK_S`] = 1 ms; `do_step(t, h)` runs `round(h / 1 ms)` ticks when
//!   `h` is a positive multiple of 1 ms within [`STEP_REL_TOL`] of a tick, else it is an error;
//! - `t` must equal the instance's time `start + n·1 ms` within [`TIME_TOL_S`];
//! - the inputs set before `do_step` are held for all its ticks (zero-order hold); what the
//!   model does in a tick, and with invalid inputs, is the model's ([`Model::step`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::log::{Log, LogKind, Status, fail};
use crate::model::{Model, Spec};
use crate::values::Values;
use crate::vars::{Causality, Kind, TICK_S, Variable, Vr, lookup};

/// Relative tolerance (in ticks) on `h / 1 ms` being an integer.
pub const STEP_REL_TOL: f64 = 1e-6;
/// Tolerance on the communication point against the instance's time, s.
pub const TIME_TOL_S: f64 = 1e-6 * TICK_S;

/// Whether parameters may still be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Before initialisation ends: parameters writable, no engine yet.
    Configuring,
    /// After initialisation: parameters frozen, engine built.
    Running,
}

/// Everything needed to restore an instance (FMU state get/set/serialise): the variables, the
/// time, the phase and the engine's [`Model::State`] (as a JSON value, so that one type serves
/// every model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    values: Values,
    start_time_s: f64,
    n_ticks: u64,
    phase: Phase,
    model: Option<serde_json::Value>,
}

/// Number of ticks for a step of `h_s` seconds, or why it is refused.
pub fn ticks_for_step(h_s: f64) -> Result<u64, String> {
    if !h_s.is_finite() || h_s <= 0.0 {
        return Err(format!(
            "communicationStepSize = {h_s} s: must be a positive multiple of {TICK_S} s"
        ));
    }
    let n = h_s / TICK_S;
    let k = n.round();
    if k < 1.0 || (n - k).abs() > STEP_REL_TOL * k.max(1.0) || k > u32::MAX as f64 {
        return Err(format!(
            "communicationStepSize = {h_s} s is not a multiple of the {TICK_S} s tick \
             ({n} ticks); use a multiple of 1 ms"
        ));
    }
    Ok(k as u64)
}

/// One FMU instance of any model, as the FFI layer drives it (object-safe: `Box<dyn Fmu>`).
/// Implemented once, by [`Instance`].
pub trait Fmu: Send {
    /// The model's static description.
    fn spec(&self) -> &'static Spec;
    /// Back to the just-instantiated state (start values, no engine).
    fn reset(&mut self);
    /// The instance's time: start + n·1 ms, s.
    fn time_s(&self) -> f64;
    /// Records the experiment's start time (the stop time and tolerance are not used).
    fn setup_experiment(&mut self, start_time_s: f64, log: &dyn Log) -> Status;
    /// Ends initialisation: builds the engine from the parameters and resources, writes the
    /// calculated outputs and freezes the parameters.
    fn exit_initialization(&mut self, log: &dyn Log) -> Status;
    /// Reads Real variables.
    fn get_real(&self, vrs: &[Vr], out: &mut [f64], log: &dyn Log) -> Status;
    /// Reads Integer variables.
    fn get_integer(&self, vrs: &[Vr], out: &mut [i32], log: &dyn Log) -> Status;
    /// Reads Boolean variables.
    fn get_boolean(&self, vrs: &[Vr], out: &mut [bool], log: &dyn Log) -> Status;
    /// Reads String variables.
    fn get_string(&self, vrs: &[Vr], out: &mut [String], log: &dyn Log) -> Status;
    /// Writes Real inputs/parameters.
    fn set_real(&mut self, vrs: &[Vr], vals: &[f64], log: &dyn Log) -> Status;
    /// Writes Integer inputs/parameters.
    fn set_integer(&mut self, vrs: &[Vr], vals: &[i32], log: &dyn Log) -> Status;
    /// Writes Boolean inputs/parameters.
    fn set_boolean(&mut self, vrs: &[Vr], vals: &[bool], log: &dyn Log) -> Status;
    /// Writes String parameters.
    fn set_string(&mut self, vrs: &[Vr], vals: &[String], log: &dyn Log) -> Status;
    /// Runs `fmi2DoStep(t, h)`: see the module docs for the semantics.
    fn do_step(&mut self, t_s: f64, h_s: f64, log: &dyn Log) -> Status;
    /// A copy of everything that evolves (an error when the engine's state cannot be stored).
    fn snapshot(&self) -> Result<Snapshot, String>;
    /// Restores a snapshot of an instance of the same model (rebuilding the engine only when
    /// its parameters differ).
    fn restore(&mut self, s: &Snapshot, log: &dyn Log) -> Status;
}

/// One FMU instance of the model `M`.
#[derive(Debug)]
pub struct Instance<M: Model> {
    resource_dir: Result<PathBuf, String>,
    values: Values,
    start_time_s: f64,
    n_ticks: u64,
    phase: Phase,
    /// The engine and the values it was built from (to skip rebuilding on state restore).
    engine: Option<(Values, M)>,
}

impl<M: Model> Instance<M> {
    /// A just-instantiated instance. `resource_dir` is the parsed resource location (or the
    /// parse error, reported when the resources are needed).
    pub fn new(resource_dir: Result<PathBuf, String>) -> Self {
        Instance {
            resource_dir,
            values: Values::start(table::<M>()),
            start_time_s: 0.0,
            n_ticks: 0,
            phase: Phase::Configuring,
            engine: None,
        }
    }

    /// The engine, once initialisation has ended.
    pub fn engine(&self) -> Option<&M> {
        self.engine.as_ref().map(|(_, m)| m)
    }

    fn build(&self) -> Result<M, String> {
        let dir = self.resource_dir.as_ref().map_err(Clone::clone)?;
        M::build(&self.values, dir)
    }

    fn check(&self, vr: Vr, kind: Kind, write: bool) -> Result<usize, String> {
        let row =
            lookup(table::<M>(), vr).ok_or_else(|| format!("unknown value reference {vr}"))?;
        if row.kind() != kind {
            return Err(format!(
                "value reference {vr} (`{}`) is {:?}, not {kind:?}",
                row.name,
                row.kind()
            ));
        }
        if write {
            match row.causality {
                c if c.is_output() => {
                    return Err(format!(
                        "value reference {vr} (`{}`) is an output and cannot be set",
                        row.name
                    ));
                }
                Causality::Parameter if self.phase == Phase::Running => {
                    return Err(format!(
                        "parameter `{}` (value reference {vr}) is fixed after initialisation",
                        row.name
                    ));
                }
                _ => {}
            }
        }
        Ok(vr as usize)
    }

    /// Reads variables of one kind: copies slot `i` of `store(values)` into `out`.
    fn get<T: Clone>(
        &self,
        vrs: &[Vr],
        out: &mut [T],
        kind: Kind,
        store: impl Fn(&Values) -> &[T],
        log: &dyn Log,
    ) -> Status {
        for (v, o) in vrs.iter().zip(out.iter_mut()) {
            match self.check(*v, kind, false) {
                Ok(i) => *o = store(&self.values)[i].clone(),
                Err(e) => return fail(log, e),
            }
        }
        Status::Ok
    }

    fn set<T: Clone>(
        &mut self,
        vrs: &[Vr],
        vals: &[T],
        kind: Kind,
        store: impl Fn(&mut Values) -> &mut [T],
        log: &dyn Log,
    ) -> Status {
        for (v, x) in vrs.iter().zip(vals) {
            match self.check(*v, kind, true) {
                Ok(i) => store(&mut self.values)[i] = x.clone(),
                Err(e) => return fail(log, e),
            }
        }
        Status::Ok
    }

    fn restore_running(&mut self, state: &serde_json::Value) -> Result<(), String> {
        let state: M::State = serde_json::from_value(state.clone())
            .map_err(|e| format!("not a {} state: {e}", M::spec().model_identifier))?;
        let reuse = matches!(&self.engine, Some((built, _))
            if built.same_parameters(&self.values, table::<M>()));
        if !reuse {
            self.engine = Some((self.values.clone(), self.build()?));
        }
        match self.engine.as_mut() {
            Some((_, m)) => m.set_state(state),
            None => Err("no engine".into()),
        }
    }
}

fn table<M: Model>() -> &'static [Variable] {
    (M::spec().table)()
}

impl<M: Model> Fmu for Instance<M> {
    fn spec(&self) -> &'static Spec {
        M::spec()
    }

    fn reset(&mut self) {
        let dir = std::mem::replace(&mut self.resource_dir, Err(String::new()));
        *self = Instance::new(dir);
    }

    fn time_s(&self) -> f64 {
        self.start_time_s + self.n_ticks as f64 * TICK_S
    }

    fn setup_experiment(&mut self, start_time_s: f64, log: &dyn Log) -> Status {
        if !start_time_s.is_finite() {
            return fail(
                log,
                format_args!("startTime = {start_time_s}: must be finite"),
            );
        }
        self.start_time_s = start_time_s;
        self.n_ticks = 0;
        Status::Ok
    }

    fn exit_initialization(&mut self, log: &dyn Log) -> Status {
        match self.build() {
            Ok(m) => {
                m.initialise_outputs(&mut self.values);
                let files: Vec<String> = table::<M>()
                    .iter()
                    .filter(|v| v.causality == Causality::Parameter && v.name.ends_with("_file"))
                    .map(|v| format!("{} {}", v.name, self.values.string(v.vr)))
                    .collect();
                log.log(
                    LogKind::Event,
                    format_args!(
                        "{} initialised: {}",
                        M::spec().model_identifier,
                        files.join(", ")
                    ),
                );
                self.engine = Some((self.values.clone(), m));
                self.phase = Phase::Running;
                Status::Ok
            }
            Err(e) => fail(log, e),
        }
    }

    fn get_real(&self, vrs: &[Vr], out: &mut [f64], log: &dyn Log) -> Status {
        self.get(vrs, out, Kind::Real, |v| &v.real, log)
    }
    fn get_integer(&self, vrs: &[Vr], out: &mut [i32], log: &dyn Log) -> Status {
        self.get(vrs, out, Kind::Integer, |v| &v.integer, log)
    }
    fn get_boolean(&self, vrs: &[Vr], out: &mut [bool], log: &dyn Log) -> Status {
        self.get(vrs, out, Kind::Boolean, |v| &v.boolean, log)
    }
    fn get_string(&self, vrs: &[Vr], out: &mut [String], log: &dyn Log) -> Status {
        self.get(vrs, out, Kind::String, |v| &v.string, log)
    }
    fn set_real(&mut self, vrs: &[Vr], vals: &[f64], log: &dyn Log) -> Status {
        self.set(vrs, vals, Kind::Real, |v| &mut v.real, log)
    }
    fn set_integer(&mut self, vrs: &[Vr], vals: &[i32], log: &dyn Log) -> Status {
        self.set(vrs, vals, Kind::Integer, |v| &mut v.integer, log)
    }
    fn set_boolean(&mut self, vrs: &[Vr], vals: &[bool], log: &dyn Log) -> Status {
        self.set(vrs, vals, Kind::Boolean, |v| &mut v.boolean, log)
    }
    fn set_string(&mut self, vrs: &[Vr], vals: &[String], log: &dyn Log) -> Status {
        self.set(vrs, vals, Kind::String, |v| &mut v.string, log)
    }

    fn do_step(&mut self, t_s: f64, h_s: f64, log: &dyn Log) -> Status {
        let now = self.time_s();
        if !t_s.is_finite() || (t_s - now).abs() > TIME_TOL_S.max(1e-12 * now.abs()) {
            return fail(
                log,
                format_args!(
                    "currentCommunicationPoint = {t_s} s but the instance is at {now} s \
                     (start + {} ticks of 1 ms)",
                    self.n_ticks
                ),
            );
        }
        let n = match ticks_for_step(h_s) {
            Ok(n) => n,
            Err(e) => return fail(log, e),
        };
        let Some((_, engine)) = self.engine.as_mut() else {
            return fail(log, "no engine: initialisation did not complete");
        };
        let status = engine.step(&mut self.values, n, now, log);
        if status != Status::Error {
            self.n_ticks += n;
        }
        status
    }

    fn snapshot(&self) -> Result<Snapshot, String> {
        let model = match &self.engine {
            Some((_, m)) => Some(serde_json::to_value(m.state()).map_err(|e| {
                format!("{} state cannot be stored: {e}", M::spec().model_identifier)
            })?),
            None => None,
        };
        Ok(Snapshot {
            values: self.values.clone(),
            start_time_s: self.start_time_s,
            n_ticks: self.n_ticks,
            phase: self.phase,
            model,
        })
    }

    fn restore(&mut self, s: &Snapshot, log: &dyn Log) -> Status {
        if s.values.len() != table::<M>().len() {
            return fail(log, "FMU state was taken from a different variable table");
        }
        let previous = std::mem::replace(&mut self.values, s.values.clone());
        match (&s.phase, &s.model) {
            (Phase::Running, Some(state)) => {
                if let Err(e) = self.restore_running(state) {
                    self.values = previous;
                    return fail(log, format_args!("FMU state: {e}"));
                }
            }
            _ => self.engine = None,
        }
        self.start_time_s = s.start_time_s;
        self.n_ticks = s.n_ticks;
        self.phase = s.phase;
        log.log(
            LogKind::Event,
            format_args!("FMU state restored at t = {} s", self.time_s()),
        );
        Status::Ok
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::models::controller::{ControllerFmu, vr};
    use std::cell::RefCell;
    use std::fmt;

    /// A log that keeps every message (tests of the models use it too).
    #[derive(Default)]
    pub(crate) struct Collect(pub RefCell<Vec<(LogKind, String)>>);
    impl Log for Collect {
        fn log(&self, kind: LogKind, message: fmt::Arguments<'_>) {
            self.0.borrow_mut().push((kind, message.to_string()));
        }
    }

    #[test]
    fn step_arithmetic() {
        assert_eq!(ticks_for_step(0.001), Ok(1));
        assert_eq!(ticks_for_step(0.0010000000000000009), Ok(1));
        assert_eq!(ticks_for_step(0.000999999999999), Ok(1));
        assert_eq!(ticks_for_step(0.01), Ok(10));
        assert_eq!(ticks_for_step(1.0), Ok(1000));
        assert!(ticks_for_step(0.0015).is_err());
        assert!(ticks_for_step(0.0005).is_err());
        assert!(ticks_for_step(0.0).is_err());
        assert!(ticks_for_step(-0.001).is_err());
        assert!(ticks_for_step(f64::NAN).is_err());
        assert!(ticks_for_step(f64::INFINITY).is_err());
    }

    #[test]
    fn time_is_start_plus_ticks_not_a_running_sum() {
        let log = Collect::default();
        let mut inst = Instance::<ControllerFmu>::new(Err("no resources in this test".into()));
        assert_eq!(inst.setup_experiment(0.5, &log), Status::Ok);
        inst.n_ticks = 10_000;
        assert_eq!(inst.time_s(), 0.5 + 10.0);
        // A running sum of 0.001 drifts; the instance accepts t within tolerance of n·1 ms.
        let mut t = 0.5;
        for _ in 0..10_000 {
            t += 0.001;
        }
        assert!((t - inst.time_s()).abs() < TIME_TOL_S);
    }

    #[test]
    fn unknown_vr_kind_mismatch_and_outputs_are_errors() {
        let log = Collect::default();
        let mut inst = Instance::<ControllerFmu>::new(Err("none".into()));
        let mut out = [0.0];
        assert_eq!(inst.get_real(&[9999], &mut out, &log), Status::Error);
        assert_eq!(inst.get_real(&[vr::ENABLE], &mut out, &log), Status::Error);
        assert_eq!(inst.set_real(&[vr::THETA_1], &[1.0], &log), Status::Error);
        assert_eq!(
            inst.set_real(&[vr::DAMPING_POSITION], &[0.01], &log),
            Status::Ok
        );
        assert_eq!(
            inst.get_real(&[vr::DAMPING_POSITION], &mut out, &log),
            Status::Ok
        );
        assert_eq!(out[0], 0.01);
        let msgs = log.0.borrow();
        assert!(msgs[0].1.contains("9999"));
        assert!(msgs[1].1.contains("enable"));
        assert!(msgs[2].1.contains("output"));
    }

    #[test]
    fn missing_resources_fail_initialisation_with_the_reason() {
        let log = Collect::default();
        let mut inst = Instance::<ControllerFmu>::new(Err("fmuResourceLocation is NULL".into()));
        assert_eq!(inst.exit_initialization(&log), Status::Error);
        assert!(log.0.borrow()[0].1.contains("NULL"));
    }

    #[test]
    fn non_finite_values_survive_a_serialised_snapshot_bit_exactly() {
        let log = Collect::default();
        let mut inst = Instance::<ControllerFmu>::new(Err("none".into()));
        let weird = [f64::NAN, f64::INFINITY, -0.0, 0.1 + 0.2];
        let vrs = [vr::TARGET_PX, vr::TARGET_PY, vr::TARGET_PZ, vr::GAIN_K];
        assert_eq!(inst.set_real(&vrs, &weird, &log), Status::Ok);
        let snap = inst.snapshot().unwrap();
        let back: Snapshot = serde_json::from_slice(&serde_json::to_vec(&snap).unwrap()).unwrap();
        let mut fresh = Instance::<ControllerFmu>::new(Err("none".into()));
        assert_eq!(fresh.restore(&back, &log), Status::Ok);
        let mut out = [0.0; 4];
        fresh.get_real(&vrs, &mut out, &log);
        for (a, b) in out.iter().zip(weird) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}
