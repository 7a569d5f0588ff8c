//! All unsafe code of the project: the FMI 2.0 co-simulation entry points.
//!
//! Every exported function is a thin body (see [`exports`]): null check → slice/string
//! conversion → one safe call into [`crate::instance`] → status conversion, run by [`guard`]
//! under `catch_unwind`, with the state machine check (`state_machine::allowed`) first and the
//! transition (`state_machine::next_state`) last. A panic becomes fmi2Fatal and a log message,
//! never an unwind into the host.
//!
//! This module never touches model fields, and it names no model: it owns the FMI-level wrapper
//! [`Component`] (state machine state, logger, string buffers) around a `Box<dyn Fmu>`, the
//! instance of whichever model of [`crate::models`] `fmi2Instantiate` picked by its GUID.
//!
//! The steady-state cycle (`fmi2Set*`/`fmi2Get*` of Real, Integer and Boolean, `fmi2DoStep`)
//! allocates nothing here: values are converted through a stack buffer ([`set_converted`],
//! [`get_converted`]), and a log message is formatted only when its category is enabled, into
//! the instance's reused buffer ([`Logger`]). `tests/python/test_fmu_alloc.py` counts the heap
//! calls of the built library through its C ABI.

pub mod exports;

use std::cell::RefCell;
use std::ffi::{CStr, CString};
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component, fmi2ComponentEnvironment, fmi2Status,
    fmi2Status_fmi2Error, fmi2Status_fmi2Fatal, fmi2Status_fmi2OK, fmi2Status_fmi2Warning,
    fmi2String,
};

use crate::instance::{Fmu, Snapshot};
use crate::log::{Log, LogKind, Status};
use crate::state_machine::{self, Function, Outcome, State};
use crate::vars::{LOG_CATEGORIES, Vr};

/// Index into [`LOG_CATEGORIES`].
#[derive(Debug, Clone, Copy)]
enum Category {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
}

/// Bytes reserved for a log message when an instance is made: a message no longer than this
/// (or than any message before it) is formatted without touching the heap.
const MESSAGE_CAPACITY: usize = 512;

/// The importer's logger callback plus this instance's own copy of its name.
pub(crate) struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    name: CString,
    enabled: [bool; 4],
    categories: [CString; 4],
    /// The NUL-terminated message handed to the callback, reused by every message.
    message: RefCell<Vec<u8>>,
}

// SAFETY: the callback and its environment pointer belong to the importer, which may call this
// instance from any one thread at a time (FMI 2.0 §2.1.4); we never share them between threads.
unsafe impl Send for Logger {}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Logger {
    fn new(functions: Option<&fmi2CallbackFunctions>, name: &str, logging_on: bool) -> Self {
        Logger {
            callback: functions.and_then(|f| f.logger),
            environment: functions.map_or(std::ptr::null_mut(), |f| f.componentEnvironment),
            name: c_string(name),
            // Errors and fatal errors are always reported; events and warnings on request.
            enabled: [logging_on, logging_on, true, true],
            categories: LOG_CATEGORIES.map(|(n, _)| c_string(n)),
            message: RefCell::new(Vec::with_capacity(MESSAGE_CAPACITY)),
        }
    }

    /// Formats `message` (a NUL in it becomes a space) into the reused buffer and hands it to
    /// the importer's callback, when the category is enabled; otherwise does nothing at all.
    fn emit(&self, category: Category, status: fmi2Status, message: fmt::Arguments<'_>) {
        if !self.enabled[category as usize] {
            return;
        }
        let Some(cb) = self.callback else { return };
        // A callback that makes this instance log again while the buffer is lent out (it must
        // not call the FMU, but a panic here would be worse) gets a buffer of its own.
        let mut own = Vec::new();
        let mut shared = self.message.try_borrow_mut();
        let buffer = match &mut shared {
            Ok(b) => &mut **b,
            Err(_) => &mut own,
        };
        buffer.clear();
        // Writing into a Vec cannot fail; a Display impl that fails truncates the message.
        let _ = fmt::Write::write_fmt(&mut NulToSpace(buffer), message);
        buffer.push(0);
        // SAFETY: the importer's logger; the format is "%s" and its one argument a valid
        // NUL-terminated string (the only NUL is the last byte), so no format directive in the
        // message is interpreted.
        unsafe {
            cb(
                self.environment,
                self.name.as_ptr(),
                status,
                self.categories[category as usize].as_ptr(),
                c"%s".as_ptr(),
                buffer.as_ptr().cast::<std::ffi::c_char>(),
            )
        };
    }

    fn error(&self, message: impl fmt::Display) {
        self.emit(
            Category::Error,
            fmi2Status_fmi2Error,
            format_args!("{message}"),
        );
    }

    fn fatal(&self, message: impl fmt::Display) {
        self.emit(
            Category::Fatal,
            fmi2Status_fmi2Fatal,
            format_args!("{message}"),
        );
    }

    /// `fmi2SetDebugLogging`: `None` = all categories.
    fn set(&mut self, on: bool, categories: Option<&[&str]>) -> Result<(), String> {
        match categories {
            None => self.enabled = [on; 4],
            Some(names) => {
                for n in names {
                    let i = LOG_CATEGORIES
                        .iter()
                        .position(|(c, _)| c == n)
                        .ok_or_else(|| {
                            format!(
                                "fmi2SetDebugLogging: unknown log category `{n}` (declared: {})",
                                LOG_CATEGORIES.map(|(c, _)| c).join(", ")
                            )
                        })?;
                    self.enabled[i] = on;
                }
            }
        }
        Ok(())
    }
}

/// A `fmt::Write` into a byte buffer that replaces NUL bytes by spaces (a C string ends at the
/// first NUL).
struct NulToSpace<'a>(&'a mut Vec<u8>);

impl fmt::Write for NulToSpace<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.0
            .extend(s.bytes().map(|b| if b == 0 { b' ' } else { b }));
        Ok(())
    }
}

impl Log for Logger {
    fn log(&self, kind: LogKind, message: fmt::Arguments<'_>) {
        match kind {
            LogKind::Event => self.emit(Category::Events, fmi2Status_fmi2OK, message),
            LogKind::Warning => self.emit(Category::Warning, fmi2Status_fmi2Warning, message),
            LogKind::Error => self.error(message),
        }
    }
}

/// A saved FMU state: the model's GUID, the machine state and the instance's snapshot.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct SavedState {
    guid: String,
    state: State,
    snapshot: Snapshot,
}

/// The FMI-level wrapper of one instance (what an `fmi2Component` points to).
pub(crate) struct Component {
    state: State,
    instance: Box<dyn Fmu>,
    logger: Logger,
    /// Buffers behind the pointers returned by the last `fmi2GetString`.
    strings: Vec<CString>,
}

fn to_fmi(status: Status) -> fmi2Status {
    match status {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Error => fmi2Status_fmi2Error,
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "non-string panic payload".into())
}

/// Runs one entry point: null check on `c`, state machine check, `body`, transition; all under
/// `catch_unwind`.
fn guard(
    c: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Component) -> Status,
) -> fmi2Status {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a non-null `c` is a pointer returned by `fmi2Instantiate` and not yet freed
        // (FMI 2.0 calling contract); the importer calls one instance from one thread at a time.
        let Some(comp) = (unsafe { c.cast::<Component>().as_mut() }) else {
            return fmi2Status_fmi2Error;
        };
        if !state_machine::allowed(function, comp.state) {
            comp.logger.error(format_args!(
                "fmi2{function:?}: not allowed in state {:?} (call sequence error)",
                comp.state
            ));
            return fmi2Status_fmi2Error;
        }
        let status = body(comp);
        let outcome = match status {
            Status::Error => Outcome::Error,
            Status::Ok | Status::Warning => Outcome::Ok,
        };
        comp.state = state_machine::next_state(function, comp.state, outcome);
        to_fmi(status)
    }));
    result.unwrap_or_else(|p| {
        let msg = format!("fmi2{function:?}: internal panic: {}", panic_message(&*p));
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: as above; the body's borrow ended with the unwind.
            if let Some(comp) = unsafe { c.cast::<Component>().as_mut() } {
                comp.state = state_machine::next_state(function, comp.state, Outcome::Fatal);
                comp.logger.fatal(&msg);
            }
        }));
        fmi2Status_fmi2Fatal
    })
}

/// Borrows a C string; `None` for NULL or invalid UTF-8.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string valid for the call.
unsafe fn opt_str<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: caller's contract.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

/// Borrows `n` elements at `p` (an empty slice for `n == 0`); `None` for NULL with `n > 0`.
///
/// # Safety
/// A non-null `p` points to `n` valid elements for the call.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: caller's contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable variant of [`slice`].
///
/// # Safety
/// A non-null `p` points to `n` valid, writable elements for the call.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: caller's contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// Elements converted at a time between the importer's FMI type and the instance's, in a stack
/// buffer: fmi2Get*/fmi2Set* of any length allocate nothing.
const CHUNK: usize = 64;

/// `fmi2Set*`: hands `values`, converted by `convert`, to `set` (the instance's setter) chunk by
/// chunk; stops at the first chunk that fails, as the instance stops at the first bad value
/// reference. `vrs` and `values` have the same length.
fn set_converted<C: Copy, R: Copy + Default>(
    vrs: &[Vr],
    values: &[C],
    convert: impl Fn(C) -> R,
    mut set: impl FnMut(&[Vr], &[R]) -> Status,
) -> Status {
    let mut buffer = [R::default(); CHUNK];
    let mut status = Status::Ok;
    for (v, x) in vrs.chunks(CHUNK).zip(values.chunks(CHUNK)) {
        for (b, c) in buffer.iter_mut().zip(x) {
            *b = convert(*c);
        }
        status = status.max(set(v, &buffer[..x.len()]));
        if status == Status::Error {
            break;
        }
    }
    status
}

/// `fmi2Get*`: reads through `get` (the instance's getter) chunk by chunk into a stack buffer
/// and writes the values, converted by `convert`, to `out`; stops at the first chunk that fails
/// (its values up to the bad reference are written, as before). `vrs` and `out` have the same
/// length.
fn get_converted<C, R: Copy + Default>(
    vrs: &[Vr],
    out: &mut [C],
    convert: impl Fn(R) -> C,
    mut get: impl FnMut(&[Vr], &mut [R]) -> Status,
) -> Status {
    let mut buffer = [R::default(); CHUNK];
    let mut status = Status::Ok;
    for (v, o) in vrs.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
        status = status.max(get(v, &mut buffer[..o.len()]));
        for (o, b) in o.iter_mut().zip(&buffer) {
            *o = convert(*b);
        }
        if status == Status::Error {
            break;
        }
    }
    status
}

impl Component {
    fn null_argument(&self, function: &str, argument: &str) -> Status {
        self.logger
            .error(format_args!("{function}: argument `{argument}` is NULL"));
        Status::Error
    }

    fn unsupported(&self, function: &str) -> Status {
        self.logger.error(format_args!(
            "{function}: not supported by this FMU (see its capability flags)"
        ));
        Status::Error
    }

    fn saved_state(&self) -> Result<SavedState, Status> {
        match self.instance.snapshot() {
            Ok(snapshot) => Ok(SavedState {
                guid: self.instance.spec().guid.to_string(),
                state: self.state,
                snapshot,
            }),
            Err(e) => {
                self.logger.error(format_args!("fmi2GetFMUstate: {e}"));
                Err(Status::Error)
            }
        }
    }

    fn restore(&mut self, s: &SavedState) -> Status {
        let guid = self.instance.spec().guid;
        if s.guid != guid {
            self.logger.error(format_args!(
                "FMU state belongs to GUID {}, not {guid} ({})",
                s.guid,
                self.instance.spec().model_identifier
            ));
            return Status::Error;
        }
        let st = self.instance.restore(&s.snapshot, &self.logger);
        if st != Status::Error {
            // Restoring sets the machine state itself; `next_state` keeps it for this call.
            self.state = s.state;
        }
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_in_a_body_becomes_fatal_and_blocks_all_but_free() {
        let comp = Box::new(Component {
            state: State::StepComplete,
            instance: crate::models::instantiate(
                Some(crate::models::controller::GUID),
                Err("none".into()),
            )
            .unwrap(),
            logger: Logger::new(None, "t", true),
            strings: Vec::new(),
        });
        let c = Box::into_raw(comp).cast::<std::ffi::c_void>();
        let st = guard(c, Function::GetReal, |_| panic!("boom"));
        assert_eq!(st, fmi2Status_fmi2Fatal);
        let st = guard(c, Function::GetReal, |_| Status::Ok);
        assert_eq!(
            st, fmi2Status_fmi2Error,
            "Fatal state must refuse further calls"
        );
        // SAFETY: `c` came from Box::into_raw above.
        let comp = unsafe { Box::from_raw(c.cast::<Component>()) };
        assert_eq!(comp.state, State::Fatal);
    }

    #[test]
    fn get_and_set_convert_in_chunks_and_stop_at_the_first_error() {
        let n = 2 * CHUNK + 22;
        let vrs: Vec<Vr> = (0..n as Vr).collect();
        let values: Vec<i32> = (0..n as i32).map(|i| i % 2).collect();
        let mut seen = Vec::new();
        let st = set_converted(
            &vrs,
            &values,
            |x| x != 0,
            |v, x| {
                assert!(v.len() == x.len() && v.len() <= CHUNK);
                seen.extend(v.iter().copied().zip(x.iter().copied()));
                Status::Warning
            },
        );
        assert_eq!(st, Status::Warning);
        assert_eq!(seen.len(), n);
        assert!(seen.iter().all(|(v, b)| *b == (v % 2 == 1)));
        let mut calls = 0;
        let st = set_converted(
            &vrs,
            &values,
            |x| x != 0,
            |_, _| {
                calls += 1;
                if calls == 2 {
                    Status::Error
                } else {
                    Status::Ok
                }
            },
        );
        assert_eq!(
            (st, calls),
            (Status::Error, 2),
            "the third chunk must not be set"
        );

        let mut out = vec![-1; n];
        let st = get_converted(
            &vrs,
            &mut out,
            |b: bool| i32::from(b),
            |v, o| {
                for (o, v) in o.iter_mut().zip(v) {
                    *o = v % 3 == 0;
                }
                Status::Ok
            },
        );
        assert_eq!(st, Status::Ok);
        assert!(
            out.iter()
                .enumerate()
                .all(|(i, x)| *x == i32::from(i % 3 == 0))
        );
    }

    #[test]
    fn null_component_is_an_error_not_a_crash() {
        let st = guard(std::ptr::null_mut(), Function::DoStep, |_| Status::Ok);
        assert_eq!(st, fmi2Status_fmi2Error);
    }
}
