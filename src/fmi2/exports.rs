//! The exported `fmi2*` symbols: each converts its C arguments and calls one method of
//! [`Instance`].
//!
//! # Safety
//!
//! Functions that read or write through pointer arguments are `unsafe`: the importer must pass
//! each pointer either NULL (checked: an error, never a dereference) or valid for the length that
//! FMI 2.0 gives it (`nvr` values, a NUL-terminated string, one output value), as `fmi2Functions.h`
//! requires. Component and FMU-state handles are never dereferenced: they are looked up in
//! registries ([`crate::ffi::handles`]), so any value is safe to pass, and the functions that take nothing else are
//! safe to call.
#![allow(non_snake_case, non_upper_case_globals)]

use std::ffi::CString;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::types::*;
use crate::ffi::fmu_states::{FmuStates, Names};
use crate::ffi::handles::{Registry, CAPACITY};
use crate::ffi::{self, c_string, out_ptr, slice, slice_mut, str_arg, tri, Component};
use crate::instance::{
    func, EventInfo, FmuType, Instance, LogSink, Status, StatusKind, StatusValue,
};

/// The kind bits of the FMI 2.0 registries, so that a state handle is never taken for a
/// component.
const COMPONENT_KIND: usize = 0x5;
const STATE_KIND: usize = 0xA;

/// Every live instance and FMU state, behind opaque handles.
static COMPONENTS: Registry<Component> = Registry::new(COMPONENT_KIND);
static STATES: FmuStates = FmuStates::new(
    STATE_KIND,
    Names {
        get: "fmi2GetFMUstate",
        free: "fmi2FreeFMUstate",
        size: "fmi2SerializedFMUstateSize",
        serialize: "fmi2SerializeFMUstate",
        deserialize: "fmi2DeSerializeFMUstate",
        arg: "FMUstate",
    },
);

/// The importer's logger with its environment and our instance name.
struct CLogger {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
}

impl LogSink for CLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else {
            return;
        };
        // The message is a printf format: escape '%'.
        let msg = c_string(&message.replace('%', "%%"));
        let cat = c_string(category);
        // SAFETY: the importer gave this function pointer for exactly this call.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status as fmi2Status,
                cat.as_ptr(),
                msg.as_ptr(),
            )
        }
    }
}

/// The error barrier of every function that takes an instance ([`ffi::guard`]).
fn guard(
    c: fmi2Component,
    name: &'static str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> fmi2Status {
    ffi::guard(&COMPONENTS, c, name, f) as fmi2Status
}

// ----- inquiry -------------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

// ----- creation and destruction --------------------------------------------------------------

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        // SAFETY: non-NULL, points to the importer's callback struct; copied, not kept.
        let cb = unsafe { *functions };
        let name = unsafe { str_arg(instanceName) };
        let sink = CLogger {
            logger: cb.logger,
            env: cb.componentEnvironment,
            name: c_string(name.unwrap_or("")),
        };
        let Some(name) = name else {
            sink.log(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: instanceName is NULL or not UTF-8",
            );
            return ptr::null_mut();
        };
        let fmu_type = match fmuType {
            fmi2ModelExchange => FmuType::ModelExchange,
            fmi2CoSimulation => FmuType::CoSimulation,
            other => {
                sink.log(
                    Status::Error,
                    "logStatusError",
                    &format!(
                        "fmi2Instantiate: fmuType {other} is not declared (0 = ModelExchange, \
                         1 = CoSimulation)"
                    ),
                );
                return ptr::null_mut();
            }
        };
        let Some(guid) = (unsafe { str_arg(fmuGUID) }) else {
            sink.log(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: fmuGUID is NULL or not UTF-8",
            );
            return ptr::null_mut();
        };
        match Instance::new(name, fmu_type, guid, loggingOn != 0, Box::new(sink)) {
            Ok(instance) => match COMPONENTS.insert(Box::new(Component { instance })) {
                Some(handle) => handle as fmi2Component,
                None => {
                    let sink = CLogger {
                        logger: cb.logger,
                        env: cb.componentEnvironment,
                        name: c_string(name),
                    };
                    sink.log(
                        Status::Error,
                        "logStatusError",
                        &format!("fmi2Instantiate: too many live instances ({CAPACITY})"),
                    );
                    ptr::null_mut()
                }
            },
            Err((e, sink)) => {
                sink.log(Status::Error, "logStatusError", &e.0);
                ptr::null_mut()
            }
        }
    }));
    result.unwrap_or(ptr::null_mut())
}

#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    // A freed or unknown handle removes nothing: a second free cannot hit a newer instance.
    let _ = catch_unwind(AssertUnwindSafe(|| drop(COMPONENTS.remove(c as usize))));
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    guard(c, "fmi2SetDebugLogging", |inst| {
        let cats = tri!(unsafe {
            slice(
                inst,
                "fmi2SetDebugLogging",
                "categories",
                categories,
                nCategories,
            )
        });
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => {
                    inst.log_error("fmi2SetDebugLogging: a category is NULL or not UTF-8");
                    return Status::Error;
                }
            }
        }
        inst.set_debug_logging(loggingOn != 0, &names)
    })
}

// ----- initialization, termination, reset ----------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    guard(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        )
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2Terminate", |i| i.terminate())
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2Reset", |i| i.reset())
}

// ----- getting and setting values ------------------------------------------------------------

/// The gets (`value: *mut`, [`slice_mut`]) and sets (`*const`, [`slice`]) of the types this
/// FMU has variables of.
macro_rules! values {
    ($fname:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: $ptr,
        ) -> fmi2Status {
            values!(@body $fname, c, vr, nvr, value, $slice, $method)
        }
    };
    (@body $fname:ident, $c:ident, $vr:ident, $nvr:ident, $value:ident, $slice:ident, $method:ident) => {{
        const F: &str = stringify!($fname);
        guard($c, F, |inst| {
            let vrs = tri!(unsafe { slice(inst, F, "vr", $vr, $nvr) });
            let vals = tri!(unsafe { $slice(inst, F, "value", $value, $nvr) });
            inst.$method(vrs, vals)
        })
    }};
}

values!(fmi2GetReal, *mut fmi2Real, slice_mut, get_real);
values!(fmi2GetInteger, *mut fmi2Integer, slice_mut, get_integer);
values!(fmi2GetBoolean, *mut fmi2Boolean, slice_mut, get_boolean);

/// fmi2SetReal past its shortcut for unchanged inputs ([`ffi::set_inputs_unchanged`]): out of
/// line, so that the shortcut needs no stack frame of its own.
///
/// # Safety
/// As [`fmi2SetReal`].
#[inline(never)]
unsafe fn set_real_general(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    values!(@body fmi2SetReal, c, vr, nvr, value, slice, set_real)
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: the importer's arguments, as FMI 2.0 defines them.
    if unsafe { ffi::set_inputs_unchanged(&COMPONENTS, c, vr, nvr, value, nvr) } {
        return fmi2OK;
    }
    // SAFETY: as above.
    unsafe { set_real_general(c, vr, nvr, value) }
}

values!(fmi2SetInteger, *const fmi2Integer, slice, set_integer);
values!(fmi2SetBoolean, *const fmi2Boolean, slice, set_boolean);

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    guard(c, "fmi2GetString", |inst| {
        let vrs = tri!(unsafe { slice(inst, "fmi2GetString", "vr", vr, nvr) });
        tri!(unsafe { slice_mut(inst, "fmi2GetString", "value", value, nvr) });
        inst.get_string(vrs)
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    guard(c, "fmi2SetString", |inst| {
        let vrs = tri!(unsafe { slice(inst, "fmi2SetString", "vr", vr, nvr) });
        tri!(unsafe { slice(inst, "fmi2SetString", "value", value, nvr) });
        inst.set_string(vrs)
    })
}

// ----- FMU state -----------------------------------------------------------------------------

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guard(c, STATES.names.get, |inst| unsafe {
        STATES.get(inst, FMUstate, |i, into| i.get_fmu_state(into))
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    guard(c, "fmi2SetFMUstate", |inst| {
        inst.set_fmu_state(STATES.state(FMUstate))
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    guard(c, STATES.names.free, |inst| unsafe {
        STATES.free(inst, FMUstate, inst.free_fmu_state())
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    guard(c, STATES.names.size, |inst| unsafe {
        STATES.size(inst, FMUstate, size, |i, s| i.serialized_fmu_state_size(s))
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let buffer = serializedState as *mut u8;
    guard(c, STATES.names.serialize, |inst| unsafe {
        STATES.serialize(inst, FMUstate, buffer, size, |i, s, out| {
            i.serialize_fmu_state(s, out)
        })
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let buffer = serializedState as *const u8;
    guard(c, STATES.names.deserialize, |inst| unsafe {
        STATES.deserialize(inst, buffer, size, FMUstate, |i, bytes, into| {
            i.deserialize_fmu_state(bytes, into)
        })
    })
}

// ----- directional derivatives ---------------------------------------------------------------

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    guard(c, F, |inst| {
        let unknowns = tri!(unsafe { slice(inst, F, "vUnknown_ref", vUnknown_ref, nUnknown) });
        let knowns = tri!(unsafe { slice(inst, F, "vKnown_ref", vKnown_ref, nKnown) });
        let dv_known = tri!(unsafe { slice(inst, F, "dvKnown", dvKnown, nKnown) });
        let dv_unknown = tri!(unsafe { slice_mut(inst, F, "dvUnknown", dvUnknown, nUnknown) });
        inst.directional_derivative(unknowns, knowns, dv_known, dv_unknown)
    })
}

// ----- Model Exchange ------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2EnterEventMode", |i| i.enter_event_mode())
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    eventInfo: *mut fmi2EventInfo,
) -> fmi2Status {
    guard(c, "fmi2NewDiscreteStates", |inst| {
        let out =
            tri!(unsafe { out_ptr(inst, "fmi2NewDiscreteStates", "fmi2EventInfo", eventInfo) });
        let mut info = EventInfo::default();
        let s = inst.new_discrete_states(&mut info);
        if s <= Status::Warning {
            let b = |v: bool| v as fmi2Boolean;
            *out = fmi2EventInfo {
                newDiscreteStatesNeeded: b(info.new_discrete_states_needed),
                terminateSimulation: b(info.terminate_simulation),
                nominalsOfContinuousStatesChanged: b(info.nominals_of_continuous_states_changed),
                valuesOfContinuousStatesChanged: b(info.values_of_continuous_states_changed),
                nextEventTimeDefined: b(info.next_event_time_defined),
                nextEventTime: info.next_event_time,
            };
        }
        s
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode()
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    guard(c, F, |inst| {
        let enter = tri!(unsafe { out_ptr(inst, F, "enterEventMode", enterEventMode) });
        let term = tri!(unsafe { out_ptr(inst, F, "terminateSimulation", terminateSimulation) });
        let s = inst.completed_integrator_step();
        if s <= Status::Warning {
            *enter = fmi2False;
            *term = fmi2False;
        }
        s
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    guard(c, "fmi2SetTime", |i| i.set_time(time))
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    guard(c, "fmi2SetContinuousStates", |inst| {
        let xs = tri!(unsafe { slice(inst, "fmi2SetContinuousStates", "x", x, nx) });
        inst.set_continuous_states(xs)
    })
}

macro_rules! me_array_getter {
    ($fname:ident, $arg:literal, $method:ident) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            c: fmi2Component,
            values: *mut fmi2Real,
            n: usize,
        ) -> fmi2Status {
            guard(c, stringify!($fname), |inst| {
                let out = tri!(unsafe { slice_mut(inst, stringify!($fname), $arg, values, n) });
                inst.$method(out)
            })
        }
    };
}

me_array_getter!(fmi2GetDerivatives, "derivatives", get_derivatives);
me_array_getter!(fmi2GetContinuousStates, "x", get_continuous_states);
me_array_getter!(fmi2GetNominalsOfContinuousStates, "x_nominal", get_nominals);

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    eventIndicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    guard(c, "fmi2GetEventIndicators", |inst| {
        tri!(unsafe {
            slice_mut(
                inst,
                "fmi2GetEventIndicators",
                "eventIndicators",
                eventIndicators,
                ni,
            )
        });
        inst.get_event_indicators(ni)
    })
}

// ----- Co-Simulation -------------------------------------------------------------------------

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    guard(c, F, |inst| {
        let vrs = tri!(unsafe { slice(inst, F, "vr", vr, nvr) });
        let orders = tri!(unsafe { slice(inst, F, "order", order, nvr) });
        let values = tri!(unsafe { slice(inst, F, "value", value, nvr) });
        inst.set_real_input_derivatives(vrs, orders, values)
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    guard(c, F, |inst| {
        let vrs = tri!(unsafe { slice(inst, F, "vr", vr, nvr) });
        let orders = tri!(unsafe { slice(inst, F, "order", order, nvr) });
        let out = tri!(unsafe { slice_mut(inst, F, "value", value, nvr) });
        inst.get_real_output_derivatives(vrs, orders, out)
    })
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    guard(c, "fmi2DoStep", |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    guard(c, "fmi2CancelStep", |i| i.cancel_step())
}

fn status_kind(s: fmi2StatusKind) -> StatusKind {
    match s {
        fmi2DoStepStatus => StatusKind::DoStepStatus,
        fmi2PendingStatus => StatusKind::PendingStatus,
        fmi2LastSuccessfulTime => StatusKind::LastSuccessfulTime,
        fmi2Terminated => StatusKind::Terminated,
        other => StatusKind::Other(other),
    }
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    guard(c, "fmi2GetStatus", |inst| {
        let out = tri!(unsafe { out_ptr(inst, "fmi2GetStatus", "value", value) });
        match tri!(inst.get_status(&func::GET_STATUS, status_kind(s))) {
            StatusValue::Status(v) => *out = v as fmi2Status,
            _ => return Status::Discard,
        }
        Status::Ok
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    guard(c, "fmi2GetRealStatus", |inst| {
        let out = tri!(unsafe { out_ptr(inst, "fmi2GetRealStatus", "value", value) });
        match tri!(inst.get_status(&func::GET_REAL_STATUS, status_kind(s))) {
            StatusValue::Real(v) => *out = v,
            _ => return Status::Discard,
        }
        Status::Ok
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    guard(c, "fmi2GetIntegerStatus", |inst| {
        tri!(unsafe { out_ptr(inst, "fmi2GetIntegerStatus", "value", value) });
        match inst.get_status(&func::GET_INTEGER_STATUS, status_kind(s)) {
            Ok(_) => Status::Discard,
            Err(st) => st,
        }
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    guard(c, "fmi2GetBooleanStatus", |inst| {
        let out = tri!(unsafe { out_ptr(inst, "fmi2GetBooleanStatus", "value", value) });
        match tri!(inst.get_status(&func::GET_BOOLEAN_STATUS, status_kind(s))) {
            StatusValue::Boolean(v) => *out = v as fmi2Boolean,
            _ => return Status::Discard,
        }
        Status::Ok
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 2.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    guard(c, "fmi2GetStringStatus", |inst| {
        tri!(unsafe { out_ptr(inst, "fmi2GetStringStatus", "value", value) });
        match inst.get_status(&func::GET_STRING_STATUS, status_kind(s)) {
            Ok(_) => Status::Discard,
            Err(st) => st,
        }
    })
}
