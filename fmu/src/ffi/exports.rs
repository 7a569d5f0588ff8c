//! The 34 exported FMI 2.0 co-simulation functions (25 common + 9 co-simulation).
//!
//! Each body: null checks → conversion → one safe call → status, inside [`guard`]. The
//! `const _: fmi2…TYPE = Some(…)` lines make the compiler check every signature against the
//! standard's headers (through `fmi-sys`).

use std::ffi::c_char;
use std::ptr;

use fmi_sys::fmi2::*;

use super::{
    Component, Logger, SavedState, get_converted, guard, opt_str, set_converted, slice, slice_mut,
};
use crate::log::Status;
use crate::models;
use crate::resources::resource_dir_from_uri;
use crate::state_machine::{Function, State};

// ---------------------------------------------------------------- no instance needed ----

/// `fmi2GetTypesPlatform`: "default".
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: "2.0".
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: checks type and arguments, picks the model by the GUID
/// ([`models::instantiate`]; an unknown GUID is an error naming it), parses the resource URI
/// and returns a new, independent instance (NULL on error, after a log message).
///
/// # Safety
/// Pointer arguments are NULL or valid per the FMI 2.0 standard.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    std::panic::catch_unwind(|| {
        // SAFETY: NULL or a valid callbacks struct, read once and copied.
        let functions = unsafe { functions.as_ref() };
        // SAFETY: NULL or NUL-terminated strings valid for this call.
        let (name, guid, uri) = unsafe {
            (
                opt_str(instance_name),
                opt_str(fmu_guid),
                opt_str(fmu_resource_location),
            )
        };
        let logger = Logger::new(functions, name.unwrap_or("?"), logging_on != 0);
        let problem = if name.is_none_or(str::is_empty) {
            Some("fmi2Instantiate: instanceName is NULL or empty".to_string())
        } else if functions.is_none() {
            Some("fmi2Instantiate: functions is NULL".to_string())
        } else if fmu_type != fmi2Type_fmi2CoSimulation {
            Some(format!(
                "fmi2Instantiate: fmuType = {fmu_type}: this FMU supports co-simulation only"
            ))
        } else {
            None
        };
        if let Some(p) = problem {
            logger.error(&p);
            return ptr::null_mut();
        }
        let resource_dir = resource_dir_from_uri(uri);
        if let Err(e) = &resource_dir {
            logger.error(format_args!("fmi2Instantiate: {e}"));
            return ptr::null_mut();
        }
        let instance = match models::instantiate(guid, resource_dir) {
            Ok(i) => i,
            Err(e) => {
                logger.error(format_args!("fmi2Instantiate: {e}"));
                return ptr::null_mut();
            }
        };
        let comp = Box::new(Component {
            state: State::Instantiated,
            instance,
            logger,
            strings: Vec::new(),
        });
        Box::into_raw(comp).cast()
    })
    .unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`: frees the instance (NULL is ignored).
///
/// # Safety
/// `c` is NULL or an instance from `fmi2Instantiate` not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and is freed once.
        drop(unsafe { Box::from_raw(c.cast::<Component>()) });
    });
}

// ---------------------------------------------------------------- lifecycle ----

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// Pointer arguments valid per the FMI 2.0 standard.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guard(c, Function::SetDebugLogging, |comp| {
        // SAFETY: `categories` holds `n_categories` strings.
        let Some(ptrs) = (unsafe { slice(categories, n_categories) }) else {
            return comp.null_argument("fmi2SetDebugLogging", "categories");
        };
        // SAFETY: each entry is a NUL-terminated string.
        let names: Option<Vec<&str>> = ptrs.iter().map(|p| unsafe { opt_str(*p) }).collect();
        let Some(names) = names else {
            return comp.null_argument("fmi2SetDebugLogging", "categories[i]");
        };
        let which = (n_categories > 0).then_some(names.as_slice());
        match comp.logger.set(logging_on != 0, which) {
            Ok(()) => Status::Ok,
            Err(e) => {
                comp.logger.error(&e);
                Status::Error
            }
        }
    })
}

/// `fmi2SetupExperiment`: records the start time.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    _stop_time_defined: fmi2Boolean,
    _stop_time: fmi2Real,
) -> fmi2Status {
    guard(c, Function::SetupExperiment, |comp| {
        comp.instance.setup_experiment(start_time, &comp.logger)
    })
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, Function::EnterInitializationMode, |_| Status::Ok)
}

/// `fmi2ExitInitializationMode`: loads the resources and builds the model's engine.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, Function::ExitInitializationMode, |comp| {
        comp.instance.exit_initialization(&comp.logger)
    })
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    guard(c, Function::Terminate, |_| Status::Ok)
}

/// `fmi2Reset`: back to the just-instantiated state.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    guard(c, Function::Reset, |comp| {
        comp.instance.reset();
        Status::Ok
    })
}

// ---------------------------------------------------------------- get / set ----

macro_rules! get_set {
    ($get:ident, $set:ident, $fget:ident, $fset:ident, $ty:ty, $igt:ident, $ist:ident,
     |$x:ident| $to_c:expr, |$y:ident| $from_c:expr, $rust:ty) => {
        /// Reads variables of this type (see the variable table).
        ///
        /// # Safety
        /// `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            guard(c, Function::$fget, |comp| {
                // SAFETY: the importer passes `nvr` elements behind both pointers.
                let (Some(vr), Some(value)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
                else {
                    return comp.null_argument(stringify!($get), "vr/value");
                };
                // The closure captures the fields `instance` and `logger`, not all of `comp`.
                get_converted(
                    vr,
                    value,
                    |$x: $rust| $to_c,
                    |v, out| comp.instance.$igt(v, out, &comp.logger),
                )
            })
        }

        /// Writes inputs/parameters of this type (see the variable table).
        ///
        /// # Safety
        /// `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> fmi2Status {
            guard(c, Function::$fset, |comp| {
                // SAFETY: the importer passes `nvr` elements behind both pointers.
                let (Some(vr), Some(value)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
                else {
                    return comp.null_argument(stringify!($set), "vr/value");
                };
                set_converted(
                    vr,
                    value,
                    |$y: $ty| -> $rust { $from_c },
                    |v, x| comp.instance.$ist(v, x, &comp.logger),
                )
            })
        }
    };
}

get_set!(
    fmi2GetReal,
    fmi2SetReal,
    GetReal,
    SetReal,
    fmi2Real,
    get_real,
    set_real,
    |x| x,
    |y| y,
    f64
);
get_set!(
    fmi2GetInteger,
    fmi2SetInteger,
    GetInteger,
    SetInteger,
    fmi2Integer,
    get_integer,
    set_integer,
    |x| x,
    |y| y,
    i32
);
get_set!(
    fmi2GetBoolean,
    fmi2SetBoolean,
    GetBoolean,
    SetBoolean,
    fmi2Boolean,
    get_boolean,
    set_boolean,
    |x| x as fmi2Boolean,
    |y| y != 0,
    bool
);

/// `fmi2GetString`: the returned pointers stay valid until the next call on this instance.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    guard(c, Function::GetString, |comp| {
        // SAFETY: the importer passes `nvr` elements behind both pointers.
        let (Some(vr), Some(value)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return comp.null_argument("fmi2GetString", "vr/value");
        };
        let mut out = vec![String::new(); nvr];
        let st = comp.instance.get_string(vr, &mut out, &comp.logger);
        comp.strings = out.iter().map(|s| super::c_string(s)).collect();
        for (v, s) in value.iter_mut().zip(&comp.strings) {
            *v = s.as_ptr();
        }
        st
    })
}

/// `fmi2SetString`.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements, each a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    guard(c, Function::SetString, |comp| {
        // SAFETY: the importer passes `nvr` elements behind both pointers.
        let (Some(vr), Some(value)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return comp.null_argument("fmi2SetString", "vr/value");
        };
        // SAFETY: each entry is NULL or a NUL-terminated string.
        let vals: Option<Vec<String>> = value
            .iter()
            .map(|p| unsafe { opt_str(*p) }.map(str::to_string))
            .collect();
        let Some(vals) = vals else {
            return comp.null_argument("fmi2SetString", "value[i] (NULL or not UTF-8)");
        };
        comp.instance.set_string(vr, &vals, &comp.logger)
    })
}

// ---------------------------------------------------------------- FMU state ----

/// `fmi2GetFMUstate`: a new state object, or an update of `*state` when it is non-NULL.
///
/// # Safety
/// `state` points to NULL or to a state from this function or `fmi2DeSerializeFMUstate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    guard(c, Function::GetFMUstate, |comp| {
        // SAFETY: caller's contract.
        let Some(slot) = (unsafe { state.as_mut() }) else {
            return comp.null_argument("fmi2GetFMUstate", "FMUstate");
        };
        let saved = match comp.saved_state() {
            Ok(s) => s,
            Err(st) => return st,
        };
        // SAFETY: a non-null `*slot` is a SavedState we allocated.
        match unsafe { slot.cast::<SavedState>().as_mut() } {
            Some(old) => *old = saved,
            None => *slot = Box::into_raw(Box::new(saved)).cast(),
        }
        Status::Ok
    })
}

/// `fmi2SetFMUstate`: restores a state taken from an instance of this FMU.
///
/// # Safety
/// `state` is a state from `fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`, not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    guard(c, Function::SetFMUstate, |comp| {
        // SAFETY: caller's contract.
        let Some(saved) = (unsafe { state.cast::<SavedState>().as_ref() }) else {
            return comp.null_argument("fmi2SetFMUstate", "FMUstate");
        };
        comp.restore(saved)
    })
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL.
///
/// # Safety
/// `state` points to NULL or to a state from this FMU, not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    guard(c, Function::FreeFMUstate, |comp| {
        // SAFETY: caller's contract.
        let Some(slot) = (unsafe { state.as_mut() }) else {
            return comp.null_argument("fmi2FreeFMUstate", "FMUstate");
        };
        if !slot.is_null() {
            // SAFETY: allocated by Box::into_raw in this module.
            drop(unsafe { Box::from_raw(slot.cast::<SavedState>()) });
            *slot = ptr::null_mut();
        }
        Status::Ok
    })
}

fn serialize(comp: &Component, state: fmi2FMUstate) -> Result<Vec<u8>, Status> {
    // SAFETY: `state` is NULL or a live SavedState of this FMU (caller's contract).
    let Some(saved) = (unsafe { state.cast::<SavedState>().as_ref() }) else {
        return Err(comp.null_argument("fmi2SerializeFMUstate", "FMUstate"));
    };
    serde_json::to_vec(saved).map_err(|e| {
        comp.logger
            .error(format_args!("fmi2SerializeFMUstate: {e}"));
        Status::Error
    })
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` a live state of this FMU; `size` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guard(c, Function::SerializedFMUstateSize, |comp| {
        // SAFETY: caller's contract.
        let Some(size) = (unsafe { size.as_mut() }) else {
            return comp.null_argument("fmi2SerializedFMUstateSize", "size");
        };
        match serialize(comp, state) {
            Ok(bytes) => {
                *size = bytes.len();
                Status::Ok
            }
            Err(r) => r,
        }
    })
}

/// `fmi2SerializeFMUstate`: JSON bytes of the state; `size` must be the size reported.
///
/// # Safety
/// `state` a live state of this FMU; `buffer` holds `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    buffer: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    guard(c, Function::SerializeFMUstate, |comp| {
        let bytes = match serialize(comp, state) {
            Ok(b) => b,
            Err(r) => return r,
        };
        // SAFETY: caller's contract.
        let Some(out) = (unsafe { slice_mut(buffer.cast::<u8>(), size) }) else {
            return comp.null_argument("fmi2SerializeFMUstate", "serializedState");
        };
        if out.len() < bytes.len() {
            comp.logger.error(format_args!(
                "fmi2SerializeFMUstate: buffer of {size} bytes, need {}",
                bytes.len()
            ));
            return Status::Error;
        }
        out[..bytes.len()].copy_from_slice(&bytes);
        out[bytes.len()..].fill(0);
        Status::Ok
    })
}

/// `fmi2DeSerializeFMUstate`: a new state object (or an update of `*state`).
///
/// # Safety
/// `buffer` holds `size` bytes; `state` points to NULL or a live state of this FMU.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    guard(c, Function::DeSerializeFMUstate, |comp| {
        // SAFETY: caller's contract.
        let (Some(bytes), Some(slot)) = (unsafe { slice(buffer.cast::<u8>(), size) }, unsafe {
            state.as_mut()
        }) else {
            return comp.null_argument("fmi2DeSerializeFMUstate", "serializedState/FMUstate");
        };
        let end = bytes.iter().rposition(|b| *b != 0).map_or(0, |i| i + 1);
        let saved: SavedState = match serde_json::from_slice(&bytes[..end]) {
            Ok(s) => s,
            Err(e) => {
                comp.logger.error(format_args!(
                    "fmi2DeSerializeFMUstate: not a freexo FMU state: {e}"
                ));
                return Status::Error;
            }
        };
        // SAFETY: a non-null `*slot` is a SavedState we allocated.
        match unsafe { slot.cast::<SavedState>().as_mut() } {
            Some(old) => *old = saved,
            None => *slot = Box::into_raw(Box::new(saved)).cast(),
        }
        Status::Ok
    })
}

// ---------------------------------------------------------------- unsupported ----

/// `fmi2GetDirectionalDerivative`: unsupported (providesDirectionalDerivative="false").
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _v_unknown_ref: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    guard(c, Function::GetDirectionalDerivative, |comp| {
        comp.unsupported("fmi2GetDirectionalDerivative")
    })
}

/// `fmi2SetRealInputDerivatives`: unsupported (canInterpolateInputs="false").
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    guard(c, Function::SetRealInputDerivatives, |comp| {
        comp.unsupported("fmi2SetRealInputDerivatives")
    })
}

/// `fmi2GetRealOutputDerivatives`: unsupported (maxOutputDerivativeOrder="0").
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    guard(c, Function::GetRealOutputDerivatives, |comp| {
        comp.unsupported("fmi2GetRealOutputDerivatives")
    })
}

// ---------------------------------------------------------------- stepping ----

/// `fmi2DoStep`: `round(h / 1 ms)` ticks (see `instance.rs` for the semantics).
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    guard(c, Function::DoStep, |comp| {
        comp.instance.do_step(
            current_communication_point,
            communication_step_size,
            &comp.logger,
        )
    })
}

/// `fmi2CancelStep`: never allowed (steps are synchronous).
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    guard(c, Function::CancelStep, |comp| {
        comp.unsupported("fmi2CancelStep")
    })
}

/// `fmi2GetStatus`: unsupported (no asynchronous steps).
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Status,
) -> fmi2Status {
    guard(c, Function::GetStatus, |comp| {
        comp.unsupported("fmi2GetStatus")
    })
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` → the instance's time; other kinds error.
///
/// # Safety
/// `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    guard(c, Function::GetRealStatus, |comp| {
        // SAFETY: caller's contract.
        let Some(v) = (unsafe { value.as_mut() }) else {
            return comp.null_argument("fmi2GetRealStatus", "value");
        };
        if s != fmi2StatusKind_fmi2LastSuccessfulTime {
            return comp.unsupported("fmi2GetRealStatus (kinds other than fmi2LastSuccessfulTime)");
        }
        *v = comp.instance.time_s();
        Status::Ok
    })
}

/// `fmi2GetIntegerStatus`: unsupported.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    guard(c, Function::GetIntegerStatus, |comp| {
        comp.unsupported("fmi2GetIntegerStatus")
    })
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` → false (the FMU never asks to stop).
///
/// # Safety
/// `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guard(c, Function::GetBooleanStatus, |comp| {
        // SAFETY: caller's contract.
        let Some(v) = (unsafe { value.as_mut() }) else {
            return comp.null_argument("fmi2GetBooleanStatus", "value");
        };
        if s != fmi2StatusKind_fmi2Terminated {
            return comp.unsupported("fmi2GetBooleanStatus (kinds other than fmi2Terminated)");
        }
        *v = fmi2False as fmi2Boolean;
        Status::Ok
    })
}

/// `fmi2GetStringStatus`: unsupported.
///
/// # Safety
/// `c` as for every instance function.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    _s: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    guard(c, Function::GetStringStatus, |comp| {
        comp.unsupported("fmi2GetStringStatus")
    })
}

// The compiler checks each signature against the standard's function types.
const _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
const _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
const _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
const _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
const _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
const _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
const _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
const _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
const _: fmi2TerminateTYPE = Some(fmi2Terminate);
const _: fmi2ResetTYPE = Some(fmi2Reset);
const _: fmi2GetRealTYPE = Some(fmi2GetReal);
const _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
const _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
const _: fmi2GetStringTYPE = Some(fmi2GetString);
const _: fmi2SetRealTYPE = Some(fmi2SetReal);
const _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
const _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
const _: fmi2SetStringTYPE = Some(fmi2SetString);
const _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
const _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
const _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
const _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
const _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
const _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
const _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
const _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
const _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
const _: fmi2DoStepTYPE = Some(fmi2DoStep);
const _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
const _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
const _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
const _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
const _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
const _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
