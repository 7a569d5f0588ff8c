//! What a model call returns and where it logs: [`Status`], the [`Log`] sink and its
//! [`LogKind`]s. Below [`crate::model`] and [`crate::instance`], which both use them (issue 33:
//! they were in `instance`, which `model` then depended on while `instance` depended on
//! `model`).

use std::fmt;

/// Status of a model call, before conversion to an FMI status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// Done.
    Ok,
    /// Done, with a warning logged.
    Warning,
    /// Not done; an error was logged.
    Error,
}

/// What kind of message a model call logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogKind {
    /// Lifecycle event.
    Event,
    /// Warning (the call returns [`Status::Warning`]).
    Warning,
    /// Error (the call returns [`Status::Error`]).
    Error,
}

/// Sink for the model's log messages (the FFI layer forwards them to the importer's logger).
///
/// A message comes unformatted, as `format_args!(…)`: the sink formats it only when its kind is
/// enabled, so a disabled category costs no formatting and no allocation (the steady-state
/// cycle must not touch the heap; docs/fmu.md, "Hard real time").
pub trait Log {
    /// Logs one message.
    fn log(&self, kind: LogKind, message: fmt::Arguments<'_>);
}

/// Logs an error and returns [`Status::Error`].
pub fn fail(log: &dyn Log, message: impl fmt::Display) -> Status {
    log.log(LogKind::Error, format_args!("{message}"));
    Status::Error
}
