//! The exported `fmi3*` symbols: each converts its C arguments and calls one method of
//! [`Instance`] (the FMI 3.0 ones are in [`crate::instance::v3`]).
//!
//! # Safety
//!
//! Functions that read or write through pointer arguments are `unsafe`: the importer must pass
//! each pointer either NULL (checked: an error, never a dereference) or valid for the length that
//! FMI 3.0 gives it (`nValues` values, a NUL-terminated string, one output value), as
//! `fmi3FunctionTypes.h` requires. Instance and FMU-state handles are never dereferenced: they
//! are looked up in registries of opaque handles, so any value is safe to pass, and the
//! functions that take nothing else are safe to call.
#![allow(non_snake_case, non_upper_case_globals, clippy::too_many_arguments)]

use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::types::*;
use crate::ffi::fmu_states::{FmuStates, Names};
use crate::ffi::handles::{Registry, CAPACITY};
use crate::ffi::{self, c_string, out_ptr, slice, slice_mut, str_arg, tri, Component};
use crate::instance::v3::{fmi3_text, func3, DiscreteStatesUpdate};
use crate::instance::{FmuType, Instance, LogSink, Status};

/// The kind bits of the FMI 3.0 registries: different from FMI 2.0's, so that a handle of the
/// other interface (in a library built with both) is refused.
const INSTANCE_KIND: usize = 0x6;
const STATE_KIND: usize = 0xB;

/// Every live instance and FMU state, behind opaque handles.
static INSTANCES: Registry<Component> = Registry::new(INSTANCE_KIND);
static STATES: FmuStates = FmuStates::new(
    STATE_KIND,
    Names {
        get: "fmi3GetFMUState",
        free: "fmi3FreeFMUState",
        size: "fmi3SerializedFMUStateSize",
        serialize: "fmi3SerializeFMUState",
        deserialize: "fmi3DeserializeFMUState",
        arg: "FMUState",
    },
);

/// The importer's logger with its environment.
struct CLogger {
    logger: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
}

impl LogSink for CLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else {
            return;
        };
        // `#` is FMI 3.0's escape character in messages (`#vr#` names a variable): escape it.
        let msg = c_string(&fmi3_text(message).replace('#', "##"));
        let cat = c_string(category);
        // SAFETY: the importer gave this function pointer for exactly this call.
        unsafe { logger(self.env, status as fmi3Status, cat.as_ptr(), msg.as_ptr()) }
    }
}

/// The error barrier of every function that takes an instance ([`ffi::guard`]).
fn guard(
    c: fmi3Instance,
    name: &'static str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> fmi3Status {
    ffi::guard(&INSTANCES, c, name, f) as fmi3Status
}

/// The error of a call with NULL output arguments (`(name, is NULL)`), off the fast path.
#[cold]
fn null_output(inst: &Instance, fname: &str, args: &[(&str, bool)]) -> Status {
    let null: Vec<&str> = args.iter().filter(|a| a.1).map(|a| a.0).collect();
    inst.log_error(&format!("{fname}: {} is NULL", null.join(", ")));
    Status::Error
}

// ----- inquiry, logging ----------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
    guard(instance, F, |inst| {
        let cats = tri!(unsafe { slice(inst, F, "categories", categories, nCategories) });
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            match unsafe { str_arg(p) } {
                Some(s) => names.push(s),
                None => {
                    inst.log_error("fmi3SetDebugLogging: a category is NULL or not UTF-8");
                    return Status::Error;
                }
            }
        }
        inst.set_debug_logging3(loggingOn != 0, &names)
    })
}

// ----- creation and destruction --------------------------------------------------------------

/// The shared part of the instantiate functions: arguments checked, instance registered.
///
/// # Safety
/// `instanceName` and `instantiationToken`: NULL or NUL-terminated strings.
unsafe fn instantiate(
    f: &str,
    fmu_type: FmuType,
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    refuse: Option<String>,
) -> fmi3Instance {
    let sink = CLogger {
        logger: logMessage,
        env: instanceEnvironment,
    };
    let error = |sink: &CLogger, m: &str| sink.log(Status::Error, "logStatusError", m);
    if let Some(why) = refuse {
        error(&sink, &format!("{f}: {why}"));
        return ptr::null_mut();
    }
    let name = match unsafe { str_arg(instanceName) } {
        Some(n) if !n.trim().is_empty() => n,
        _ => {
            error(
                &sink,
                &format!("{f}: instanceName is NULL, empty or not UTF-8"),
            );
            return ptr::null_mut();
        }
    };
    let Some(token) = (unsafe { str_arg(instantiationToken) }) else {
        error(
            &sink,
            &format!("{f}: instantiationToken is NULL or not UTF-8"),
        );
        return ptr::null_mut();
    };
    match Instance::new3(name, fmu_type, token, loggingOn != 0, Box::new(sink)) {
        Ok(instance) => match INSTANCES.insert(Box::new(Component { instance })) {
            Some(handle) => handle as fmi3Instance,
            None => {
                let sink = CLogger {
                    logger: logMessage,
                    env: instanceEnvironment,
                };
                error(&sink, &format!("{f}: too many live instances ({CAPACITY})"));
                ptr::null_mut()
            }
        },
        Err((e, sink)) => {
            sink.log(Status::Error, "logStatusError", &e.0);
            ptr::null_mut()
        }
    }
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate(
            "fmi3InstantiateModelExchange",
            FmuType::ModelExchange,
            instanceName,
            instantiationToken,
            loggingOn,
            instanceEnvironment,
            logMessage,
            None,
        )
    }))
    .unwrap_or(ptr::null_mut())
}

/// `eventModeUsed` must be false (`hasEventMode = false`); `requiredIntermediateVariables`
/// must be empty (no variable has `intermediateUpdate = true`); `earlyReturnAllowed` is
/// accepted and never used (doStep does not return early).
///
/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        let refuse = if eventModeUsed != 0 {
            Some(
                "eventModeUsed = true, but this FMU has no Event Mode in Co-Simulation \
                 (hasEventMode = false)"
                    .to_string(),
            )
        } else if nRequiredIntermediateVariables > 0 {
            let first = if requiredIntermediateVariables.is_null() {
                String::new()
            } else {
                // SAFETY: non-NULL and, per FMI 3.0, nRequiredIntermediateVariables long.
                format!(" (first: valueReference {})", unsafe {
                    *requiredIntermediateVariables
                })
            };
            Some(format!(
                "nRequiredIntermediateVariables = {nRequiredIntermediateVariables}{first}, but \
                 this FMU has no intermediate-update variables (providesIntermediateUpdate = \
                 false)"
            ))
        } else {
            None
        };
        unsafe {
            instantiate(
                "fmi3InstantiateCoSimulation",
                FmuType::CoSimulation,
                instanceName,
                instantiationToken,
                loggingOn,
                instanceEnvironment,
                logMessage,
                refuse,
            )
        }
    }))
    .unwrap_or(ptr::null_mut())
}

/// Not provided (the model description has no `<ScheduledExecution>`): NULL, with the reason
/// logged.
///
/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        CLogger {
            logger: logMessage,
            env: instanceEnvironment,
        }
        .log(
            Status::Error,
            "logStatusError",
            "fmi3InstantiateScheduledExecution: this FMU provides Model Exchange and \
             Co-Simulation only (no <ScheduledExecution> in its model description)",
        )
    }));
    ptr::null_mut()
}

#[no_mangle]
pub extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    // A freed or unknown handle removes nothing: a second free cannot hit a newer instance.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        drop(INSTANCES.remove(instance as usize))
    }));
}

// ----- initialization, termination, reset ----------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    guard(instance, "fmi3EnterInitializationMode", |inst| {
        inst.enter_initialization_mode3(
            (toleranceDefined != 0).then_some(tolerance),
            startTime,
            (stopTimeDefined != 0).then_some(stopTime),
        )
    })
}

#[no_mangle]
pub extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization_mode3()
    })
}

#[no_mangle]
pub extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3EnterEventMode", |i| i.enter_event_mode3())
}

#[no_mangle]
pub extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3Terminate", |i| i.terminate3())
}

#[no_mangle]
pub extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3Reset", |i| i.reset3())
}

// ----- getting and setting values ------------------------------------------------------------

/// The `valueReferences` argument of the value and clock functions.
///
/// # Safety
/// As [`slice`].
unsafe fn value_references<'a>(
    inst: &Instance,
    fname: &str,
    p: *const fmi3ValueReference,
    n: usize,
) -> Result<&'a [fmi3ValueReference], Status> {
    unsafe { slice(inst, fname, "valueReferences", p, n) }
}

/// The gets (`values: *mut`, [`slice_mut`]) and sets (`*const`, [`slice`]) of the types this
/// FMU has variables of.
macro_rules! values {
    ($fname:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: $ptr,
            nValues: usize,
        ) -> fmi3Status {
            values!(@body $fname, instance, valueReferences, nValueReferences, values, nValues, $slice, $method)
        }
    };
    (@body $fname:ident, $c:ident, $vr:ident, $nvr:ident, $values:ident, $n:ident, $slice:ident, $method:ident) => {{
        const F: &str = stringify!($fname);
        guard($c, F, |inst| {
            let vrs = tri!(unsafe { value_references(inst, F, $vr, $nvr) });
            let vals = tri!(unsafe { $slice(inst, F, "values", $values, $n) });
            inst.$method(vrs, vals)
        })
    }};
}

values!(fmi3GetFloat64, *mut fmi3Float64, slice_mut, get_float64);
values!(fmi3GetInt32, *mut fmi3Int32, slice_mut, get_int32);
values!(fmi3GetInt64, *mut fmi3Int64, slice_mut, get_int64);
values!(fmi3GetBoolean, *mut fmi3Boolean, slice_mut, get_boolean3);
values!(fmi3SetInt32, *const fmi3Int32, slice, set_int32);
values!(fmi3SetInt64, *const fmi3Int64, slice, set_int64);
values!(fmi3SetBoolean, *const fmi3Boolean, slice, set_boolean3);

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: the importer's arguments, as FMI 3.0 defines them.
    let done = unsafe {
        ffi::set_inputs_unchanged(
            &INSTANCES,
            instance,
            valueReferences,
            nValueReferences,
            values,
            nValues,
        )
    };
    if done {
        return fmi3OK;
    }
    // SAFETY: as above.
    unsafe { set_float64_general(instance, valueReferences, nValueReferences, values, nValues) }
}

/// fmi3SetFloat64 past its shortcut for unchanged inputs ([`ffi::set_inputs_unchanged`]): out
/// of line, so that the shortcut needs no stack frame of its own.
///
/// # Safety
/// As [`fmi3SetFloat64`].
#[inline(never)]
unsafe fn set_float64_general(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    values!(@body fmi3SetFloat64, instance, valueReferences, nValueReferences, values, nValues, slice, set_float64)
}

/// The gets and sets of the types this FMU has no variables of (the arguments between
/// `nValueReferences` and `nValues` are never read): no value references is a call that does
/// nothing, any value reference an error naming it and its type.
macro_rules! no_variables {
    ($fname:ident, $ty:literal, $func:ident, $($arg:ident: $argty:ty),*) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            $($arg: $argty,)*
            nValues: usize,
        ) -> fmi3Status {
            const F: &str = stringify!($fname);
            $(let _ = $arg;)*
            guard(instance, F, |inst| {
                let vrs =
                    tri!(unsafe { value_references(inst, F, valueReferences, nValueReferences) });
                inst.no_variables_of(&func3::$func(F), $ty, vrs, nValues)
            })
        }
    };
}

no_variables!(fmi3GetFloat32, "Float32", getter, values: *mut fmi3Float32);
no_variables!(fmi3GetInt8, "Int8", getter, values: *mut fmi3Int8);
no_variables!(fmi3GetUInt8, "UInt8", getter, values: *mut fmi3UInt8);
no_variables!(fmi3GetInt16, "Int16", getter, values: *mut fmi3Int16);
no_variables!(fmi3GetUInt16, "UInt16", getter, values: *mut fmi3UInt16);
no_variables!(fmi3GetUInt32, "UInt32", getter, values: *mut fmi3UInt32);
no_variables!(fmi3GetUInt64, "UInt64", getter, values: *mut fmi3UInt64);
no_variables!(fmi3GetString, "String", getter, values: *mut fmi3String);
no_variables!(fmi3GetBinary, "Binary", getter, valueSizes: *mut usize, values: *mut fmi3Binary);
no_variables!(fmi3SetFloat32, "Float32", setter, values: *const fmi3Float32);
no_variables!(fmi3SetInt8, "Int8", setter, values: *const fmi3Int8);
no_variables!(fmi3SetUInt8, "UInt8", setter, values: *const fmi3UInt8);
no_variables!(fmi3SetInt16, "Int16", setter, values: *const fmi3Int16);
no_variables!(fmi3SetUInt16, "UInt16", setter, values: *const fmi3UInt16);
no_variables!(fmi3SetUInt32, "UInt32", setter, values: *const fmi3UInt32);
no_variables!(fmi3SetUInt64, "UInt64", setter, values: *const fmi3UInt64);
no_variables!(fmi3SetString, "String", setter, values: *const fmi3String);
no_variables!(fmi3SetBinary, "Binary", setter, valueSizes: *const usize, values: *const fmi3Binary);

// ----- clocks (none) -------------------------------------------------------------------------

/// The clock functions, whose array arguments all have `nValueReferences` elements: nothing to
/// do for none, an error for any value reference (this FMU has no clocks).
macro_rules! no_clocks {
    ($fname:ident, $($arg:ident: $ty:ty),*) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            $($arg: $ty),*
        ) -> fmi3Status {
            const F: &str = stringify!($fname);
            $(let _ = $arg;)*
            guard(instance, F, |inst| {
                let vrs =
                    tri!(unsafe { value_references(inst, F, valueReferences, nValueReferences) });
                inst.no_clocks(&func3::clock(F), vrs)
            })
        }
    };
}

no_clocks!(fmi3GetClock, values: *mut fmi3Clock);
no_clocks!(fmi3SetClock, values: *const fmi3Clock);
no_clocks!(fmi3GetIntervalDecimal, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetIntervalFraction, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier);
no_clocks!(fmi3GetShiftDecimal, shifts: *mut fmi3Float64);
no_clocks!(fmi3GetShiftFraction, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64);
no_clocks!(fmi3SetIntervalDecimal, intervals: *const fmi3Float64);
no_clocks!(fmi3SetIntervalFraction, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);
no_clocks!(fmi3SetShiftDecimal, shifts: *const fmi3Float64);
no_clocks!(fmi3SetShiftFraction, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64);

// ----- variable dependencies (not provided) --------------------------------------------------

const NO_PER_ELEMENT_DEPENDENCIES: &str =
    "not provided (providesPerElementDependencies = false): every variable is a scalar, and \
     its dependencies are those of the model description's <ModelStructure>";

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    instance: fmi3Instance,
    _valueReference: fmi3ValueReference,
    _nDependencies: *mut usize,
) -> fmi3Status {
    guard(instance, "fmi3GetNumberOfVariableDependencies", |inst| {
        inst.not_provided(
            &func3::GET_NUMBER_OF_VARIABLE_DEPENDENCIES,
            NO_PER_ELEMENT_DEPENDENCIES,
        )
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: fmi3Instance,
    _dependent: fmi3ValueReference,
    _elementIndicesOfDependent: *mut usize,
    _independents: *mut fmi3ValueReference,
    _elementIndicesOfIndependents: *mut usize,
    _dependencyKinds: *mut fmi3DependencyKind,
    _nDependencies: usize,
) -> fmi3Status {
    guard(instance, "fmi3GetVariableDependencies", |inst| {
        inst.not_provided(
            &func3::GET_VARIABLE_DEPENDENCIES,
            NO_PER_ELEMENT_DEPENDENCIES,
        )
    })
}

// ----- FMU state -----------------------------------------------------------------------------

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    guard(instance, STATES.names.get, |inst| unsafe {
        STATES.get(inst, FMUState, |i, into| i.get_fmu_state3(into))
    })
}

#[no_mangle]
pub extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
    guard(instance, "fmi3SetFMUState", |inst| {
        inst.set_fmu_state3(STATES.state(FMUState))
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    guard(instance, STATES.names.free, |inst| unsafe {
        STATES.free(inst, FMUState, inst.free_fmu_state3())
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    guard(instance, STATES.names.size, |inst| unsafe {
        STATES.size(inst, FMUState, size, |i, s| i.serialized_fmu_state_size3(s))
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    guard(instance, STATES.names.serialize, |inst| unsafe {
        STATES.serialize(inst, FMUState, serializedState, size, |i, s, out| {
            i.serialize_fmu_state3(s, out)
        })
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    guard(instance, STATES.names.deserialize, |inst| unsafe {
        STATES.deserialize(inst, serializedState, size, FMUState, |i, bytes, into| {
            i.deserialize_fmu_state3(bytes, into)
        })
    })
}

// ----- partial derivatives -------------------------------------------------------------------

macro_rules! derivative {
    ($fname:ident, $method:ident) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            unknowns: *const fmi3ValueReference,
            nUnknowns: usize,
            knowns: *const fmi3ValueReference,
            nKnowns: usize,
            seed: *const fmi3Float64,
            nSeed: usize,
            sensitivity: *mut fmi3Float64,
            nSensitivity: usize,
        ) -> fmi3Status {
            const F: &str = stringify!($fname);
            guard(instance, F, |inst| {
                let u = tri!(unsafe { slice(inst, F, "unknowns", unknowns, nUnknowns) });
                let k = tri!(unsafe { slice(inst, F, "knowns", knowns, nKnowns) });
                let s = tri!(unsafe { slice(inst, F, "seed", seed, nSeed) });
                let out =
                    tri!(unsafe { slice_mut(inst, F, "sensitivity", sensitivity, nSensitivity) });
                inst.$method(u, k, s, out)
            })
        }
    };
}

derivative!(fmi3GetDirectionalDerivative, directional_derivative3);
derivative!(fmi3GetAdjointDerivative, adjoint_derivative3);

// ----- configuration mode (no structural parameters) ----------------------------------------

#[no_mangle]
pub extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3EnterConfigurationMode", |inst| {
        inst.not_provided(
            &func3::ENTER_CONFIGURATION_MODE,
            "this FMU has no structural parameters, so there is no Configuration Mode",
        )
    })
}

#[no_mangle]
pub extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3ExitConfigurationMode", |inst| {
        inst.not_provided(
            &func3::EXIT_CONFIGURATION_MODE,
            "this FMU has no Configuration Mode",
        )
    })
}

// ----- discrete states and events (none) -----------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3EvaluateDiscreteStates", |inst| {
        inst.not_provided(
            &func3::EVALUATE_DISCRETE_STATES,
            "not provided (providesEvaluateDiscreteStates = false; this FMU has no discrete \
             states)",
        )
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: fmi3Instance,
    discreteStatesNeedUpdate: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
    valuesOfContinuousStatesChanged: *mut fmi3Boolean,
    nextEventTimeDefined: *mut fmi3Boolean,
    nextEventTime: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    guard(instance, F, |inst| {
        let a = tri!(unsafe {
            out_ptr(
                inst,
                F,
                "discreteStatesNeedUpdate",
                discreteStatesNeedUpdate,
            )
        });
        let b = tri!(unsafe { out_ptr(inst, F, "terminateSimulation", terminateSimulation) });
        let c = tri!(unsafe {
            out_ptr(
                inst,
                F,
                "nominalsOfContinuousStatesChanged",
                nominalsOfContinuousStatesChanged,
            )
        });
        let d = tri!(unsafe {
            out_ptr(
                inst,
                F,
                "valuesOfContinuousStatesChanged",
                valuesOfContinuousStatesChanged,
            )
        });
        let e = tri!(unsafe { out_ptr(inst, F, "nextEventTimeDefined", nextEventTimeDefined) });
        let t = tri!(unsafe { out_ptr(inst, F, "nextEventTime", nextEventTime) });
        let mut info = DiscreteStatesUpdate::default();
        let s = inst.update_discrete_states3(&mut info);
        if s <= Status::Warning {
            *a = u8::from(info.new_discrete_states_needed);
            *b = u8::from(info.terminate_simulation);
            *c = u8::from(info.nominals_of_continuous_states_changed);
            *d = u8::from(info.values_of_continuous_states_changed);
            *e = u8::from(info.next_event_time_defined);
            *t = info.next_event_time;
        }
        s
    })
}

// ----- Model Exchange ------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode3()
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: fmi3Instance,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    enterEventMode: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
) -> fmi3Status {
    const F: &str = "fmi3CompletedIntegratorStep";
    guard(instance, F, |inst| {
        let enter = tri!(unsafe { out_ptr(inst, F, "enterEventMode", enterEventMode) });
        let term = tri!(unsafe { out_ptr(inst, F, "terminateSimulation", terminateSimulation) });
        let s = inst.completed_integrator_step3();
        if s <= Status::Warning {
            *enter = fmi3False;
            *term = fmi3False;
        }
        s
    })
}

#[no_mangle]
pub extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    guard(instance, "fmi3SetTime", |i| i.set_time3(time))
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    instance: fmi3Instance,
    continuousStates: *const fmi3Float64,
    nContinuousStates: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetContinuousStates";
    guard(instance, F, |inst| {
        let x = tri!(unsafe {
            slice(
                inst,
                F,
                "continuousStates",
                continuousStates,
                nContinuousStates,
            )
        });
        inst.set_continuous_states3(x)
    })
}

macro_rules! me_array_getter {
    ($fname:ident, $arg:literal, $method:ident) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            values: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            const F: &str = stringify!($fname);
            guard(instance, F, |inst| {
                let out = tri!(unsafe { slice_mut(inst, F, $arg, values, n) });
                inst.$method(out)
            })
        }
    };
}

me_array_getter!(
    fmi3GetContinuousStateDerivatives,
    "derivatives",
    get_continuous_state_derivatives3
);
me_array_getter!(
    fmi3GetContinuousStates,
    "continuousStates",
    get_continuous_states3
);
me_array_getter!(fmi3GetNominalsOfContinuousStates, "nominals", get_nominals3);

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: fmi3Instance,
    eventIndicators: *mut fmi3Float64,
    nEventIndicators: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetEventIndicators";
    guard(instance, F, |inst| {
        tri!(unsafe {
            slice_mut(
                inst,
                F,
                "eventIndicators",
                eventIndicators,
                nEventIndicators,
            )
        });
        inst.get_event_indicators3(nEventIndicators)
    })
}

macro_rules! me_count {
    ($fname:ident, $arg:literal, $events:expr) => {
        /// # Safety
        /// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: fmi3Instance, n: *mut usize) -> fmi3Status {
            const F: &str = stringify!($fname);
            guard(instance, F, |inst| {
                let out = tri!(unsafe { out_ptr(inst, F, $arg, n) });
                *out = tri!(inst.number_of3($events));
                Status::Ok
            })
        }
    };
}

me_count!(fmi3GetNumberOfEventIndicators, "nEventIndicators", true);
me_count!(fmi3GetNumberOfContinuousStates, "nContinuousStates", false);

// ----- Co-Simulation -------------------------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    guard(instance, "fmi3EnterStepMode", |inst| {
        inst.not_provided(
            &func3::ENTER_STEP_MODE,
            "this FMU has no Event Mode in Co-Simulation (hasEventMode = false): it is in Step \
             Mode from fmi3ExitInitializationMode on",
        )
    })
}

/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetOutputDerivatives";
    guard(instance, F, |inst| {
        let vrs = tri!(unsafe { value_references(inst, F, valueReferences, nValueReferences) });
        let ord = tri!(unsafe { slice(inst, F, "orders", orders, nValueReferences) });
        let out = tri!(unsafe { slice_mut(inst, F, "values", values, nValues) });
        inst.get_output_derivatives3(vrs, ord, out)
    })
}

/// One communication step to `currentCommunicationPoint + communicationStepSize`, never
/// returning early; `lastSuccessfulTime` is the time reached (the step's end on success, the
/// last communication point when the step failed).
///
/// # Safety
/// Pointer arguments: NULL or valid as FMI 3.0 defines them (see the module documentation).
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    guard(instance, F, |inst| {
        // One test for the four output pointers on the path of every step; the message names
        // the NULL one.
        if eventHandlingNeeded.is_null()
            || terminateSimulation.is_null()
            || earlyReturn.is_null()
            || lastSuccessfulTime.is_null()
        {
            return null_output(
                inst,
                F,
                &[
                    ("eventHandlingNeeded", eventHandlingNeeded.is_null()),
                    ("terminateSimulation", terminateSimulation.is_null()),
                    ("earlyReturn", earlyReturn.is_null()),
                    ("lastSuccessfulTime", lastSuccessfulTime.is_null()),
                ],
            );
        }
        let (s, t) = inst.do_step3(currentCommunicationPoint, communicationStepSize);
        // SAFETY: non-NULL output arguments point to writable values of their types.
        unsafe {
            *eventHandlingNeeded = fmi3False;
            *terminateSimulation = fmi3False;
            *earlyReturn = fmi3False;
            *lastSuccessfulTime = t;
        }
        s
    })
}

// ----- Scheduled Execution (not provided) ----------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi3ActivateModelPartition(
    instance: fmi3Instance,
    _clockReference: fmi3ValueReference,
    _activationTime: fmi3Float64,
) -> fmi3Status {
    guard(instance, "fmi3ActivateModelPartition", |inst| {
        inst.not_provided(
            &func3::ACTIVATE_MODEL_PARTITION,
            "Scheduled Execution only, which this FMU does not provide",
        )
    })
}

/// Every exported function's name, in the order of `fmi3Functions.h` (FMI 3.0.2); the binary
/// check and the tests compare the library's exports with it.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];
