//! The FMI 2.0 instance as safe Rust: the state machine with an allowed-state mask per function
//! (as in the Reference-FMUs), logging through the importer's callback, and FMU states.
//! [`crate::fmi2`] only converts C pointers and calls into here.

pub mod core;
pub mod documentation;
pub mod fmu_state;
pub mod model_description;
pub mod v3;
pub mod variables;

use serde::{Deserialize, Serialize};

use self::core::{Core, Quick, Rejected};
use self::variables::LogCategory;
use crate::model::System;

/// `fmi2Status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// `fmi2Type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmuType {
    ModelExchange,
    CoSimulation,
}

/// The states of the FMI 2.0 state machines (ME and CS together).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FmiState {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    Terminated,
    Error,
}

impl FmiState {
    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

const INSTANTIATED: u8 = FmiState::Instantiated.bit();
const INIT: u8 = FmiState::InitializationMode.bit();
const EVENT: u8 = FmiState::EventMode.bit();
const CONT: u8 = FmiState::ContinuousTimeMode.bit();
const STEP: u8 = FmiState::StepComplete.bit();
const TERMINATED: u8 = FmiState::Terminated.bit();
const ERROR: u8 = FmiState::Error.bit();
const ANY: u8 = INSTANTIATED | INIT | EVENT | CONT | STEP | TERMINATED | ERROR;
const GETTABLE: u8 = INIT | EVENT | CONT | STEP | TERMINATED | ERROR;

/// An FMI function: its name, the states it may be called in, and the interfaces it belongs to.
#[derive(Clone, Copy, Debug)]
pub struct Func {
    pub name: &'static str,
    mask: u8,
    me: bool,
    cs: bool,
}

const fn both(name: &'static str, mask: u8) -> Func {
    Func {
        name,
        mask,
        me: true,
        cs: true,
    }
}
const fn me(name: &'static str, mask: u8) -> Func {
    Func {
        name,
        mask,
        me: true,
        cs: false,
    }
}
const fn cs(name: &'static str, mask: u8) -> Func {
    Func {
        name,
        mask,
        me: false,
        cs: true,
    }
}

pub mod func {
    //! The allowed-state mask of every function (FMI 2.0 sections 3.2.3 and 4.2.4).
    use super::*;
    pub const SET_DEBUG_LOGGING: Func = both("fmi2SetDebugLogging", ANY);
    pub const SETUP_EXPERIMENT: Func = both("fmi2SetupExperiment", INSTANTIATED);
    pub const ENTER_INITIALIZATION_MODE: Func = both("fmi2EnterInitializationMode", INSTANTIATED);
    pub const EXIT_INITIALIZATION_MODE: Func = both("fmi2ExitInitializationMode", INIT);
    pub const TERMINATE: Func = both("fmi2Terminate", EVENT | CONT | STEP);
    pub const RESET: Func = both("fmi2Reset", ANY);
    pub const GET_REAL: Func = both("fmi2GetReal", GETTABLE);
    pub const GET_INTEGER: Func = both("fmi2GetInteger", GETTABLE);
    pub const GET_BOOLEAN: Func = both("fmi2GetBoolean", GETTABLE);
    pub const GET_STRING: Func = both("fmi2GetString", GETTABLE);
    pub const SET_REAL: Func = both("fmi2SetReal", INSTANTIATED | INIT | EVENT | CONT | STEP);
    pub const SET_INTEGER: Func = both("fmi2SetInteger", INSTANTIATED | INIT | EVENT | STEP);
    pub const SET_BOOLEAN: Func = both("fmi2SetBoolean", INSTANTIATED | INIT | EVENT | STEP);
    pub const SET_STRING: Func = both("fmi2SetString", INSTANTIATED | INIT | EVENT | STEP);
    pub const GET_FMU_STATE: Func = both("fmi2GetFMUstate", ANY);
    pub const SET_FMU_STATE: Func = both("fmi2SetFMUstate", ANY);
    pub const FREE_FMU_STATE: Func = both("fmi2FreeFMUstate", ANY);
    pub const SERIALIZED_FMU_STATE_SIZE: Func = both("fmi2SerializedFMUstateSize", ANY);
    pub const SERIALIZE_FMU_STATE: Func = both("fmi2SerializeFMUstate", ANY);
    pub const DESERIALIZE_FMU_STATE: Func = both("fmi2DeSerializeFMUstate", ANY);
    pub const GET_DIRECTIONAL_DERIVATIVE: Func = both("fmi2GetDirectionalDerivative", GETTABLE);
    pub const ENTER_EVENT_MODE: Func = me("fmi2EnterEventMode", EVENT | CONT);
    pub const NEW_DISCRETE_STATES: Func = me("fmi2NewDiscreteStates", EVENT);
    pub const ENTER_CONTINUOUS_TIME_MODE: Func = me("fmi2EnterContinuousTimeMode", EVENT);
    pub const COMPLETED_INTEGRATOR_STEP: Func = me("fmi2CompletedIntegratorStep", CONT);
    pub const SET_TIME: Func = me("fmi2SetTime", EVENT | CONT);
    pub const SET_CONTINUOUS_STATES: Func = me("fmi2SetContinuousStates", CONT);
    pub const GET_EVENT_INDICATORS: Func = me(
        "fmi2GetEventIndicators",
        INIT | EVENT | CONT | TERMINATED | ERROR,
    );
    pub const GET_CONTINUOUS_STATES: Func = me(
        "fmi2GetContinuousStates",
        INIT | EVENT | CONT | TERMINATED | ERROR,
    );
    pub const GET_DERIVATIVES: Func = me("fmi2GetDerivatives", EVENT | CONT | TERMINATED | ERROR);
    pub const GET_NOMINALS: Func = me(
        "fmi2GetNominalsOfContinuousStates",
        INSTANTIATED | EVENT | CONT | TERMINATED | ERROR,
    );
    pub const SET_REAL_INPUT_DERIVATIVES: Func =
        cs("fmi2SetRealInputDerivatives", INSTANTIATED | INIT | STEP);
    pub const GET_REAL_OUTPUT_DERIVATIVES: Func =
        cs("fmi2GetRealOutputDerivatives", STEP | TERMINATED | ERROR);
    pub const DO_STEP: Func = cs("fmi2DoStep", STEP);
    pub const CANCEL_STEP: Func = cs("fmi2CancelStep", 0);
    pub const GET_STATUS: Func = cs("fmi2GetStatus", STEP | TERMINATED | ERROR);
    pub const GET_REAL_STATUS: Func = cs("fmi2GetRealStatus", STEP | TERMINATED | ERROR);
    pub const GET_INTEGER_STATUS: Func = cs("fmi2GetIntegerStatus", STEP | TERMINATED | ERROR);
    pub const GET_BOOLEAN_STATUS: Func = cs("fmi2GetBooleanStatus", STEP | TERMINATED | ERROR);
    pub const GET_STRING_STATUS: Func = cs("fmi2GetStringStatus", STEP | TERMINATED | ERROR);
}

/// Where log messages go: the importer's logger in [`crate::fmi2`], a collector in tests.
pub trait LogSink {
    fn log(&self, status: Status, category: &str, message: &str);
}

/// Either system's core. The variants differ in size only by the state dimension; the instance
/// itself is boxed behind the FMI pointer, so boxing a variant would only add an indirection to
/// every doStep.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Serialize, Deserialize)]
pub enum AnyCore {
    Alpha(Core<4>),
    Beta(Core<6>),
}

/// `$body` with `$c` the core of either system.
macro_rules! dispatch {
    ($core:expr, $c:ident => $body:expr) => {
        match $core {
            AnyCore::Alpha($c) => $body,
            AnyCore::Beta($c) => $body,
        }
    };
}
use dispatch;

impl AnyCore {
    pub fn new(system: System, fmu_type: FmuType) -> Self {
        match system {
            System::Alpha => AnyCore::Alpha(Core::new(fmu_type)),
            System::Beta => AnyCore::Beta(Core::new(fmu_type)),
        }
    }

    pub fn system(&self) -> System {
        match self {
            AnyCore::Alpha(_) => System::Alpha,
            AnyCore::Beta(_) => System::Beta,
        }
    }

    pub fn state(&self) -> FmiState {
        dispatch!(self, c => c.state)
    }

    fn set_state(&mut self, s: FmiState) {
        dispatch!(self, c => c.state = s)
    }

    pub fn fmu_type(&self) -> FmuType {
        dispatch!(self, c => c.fmu_type)
    }

    pub fn n_states(&self) -> usize {
        self.system().n_states()
    }
}

/// The ME event-update answer (`fmi2EventInfo`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// `fmi2StatusKind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
    Other(i32),
}

/// One FMU instance: the importer-facing data and the system's core.
pub struct Instance {
    pub name: String,
    logging_on: bool,
    /// Enabled log categories, in the order of [`variables::LOG_CATEGORIES`].
    categories: [bool; variables::LOG_CATEGORIES.len()],
    sink: Box<dyn LogSink>,
    pub core: AnyCore,
}

/// Why fmi2Instantiate refused.
#[derive(Clone, Debug, PartialEq)]
pub struct InstantiateError(pub String);

impl Instance {
    /// fmi2Instantiate: picks the system by comparing `guid` with both models' GUIDs.
    pub fn new(
        name: &str,
        fmu_type: FmuType,
        guid: &str,
        logging_on: bool,
        sink: Box<dyn LogSink>,
    ) -> Result<Self, (InstantiateError, Box<dyn LogSink>)> {
        let system = [System::Alpha, System::Beta]
            .into_iter()
            .find(|&s| model_description::guid(s) == guid);
        let Some(system) = system else {
            let msg = format!(
                "fmi2Instantiate: unknown GUID '{guid}'; this library provides \
                 MotionStageAlpha {} and MotionStageBeta {}",
                model_description::guid(System::Alpha),
                model_description::guid(System::Beta)
            );
            return Err((InstantiateError(msg), sink));
        };
        Ok(Self {
            name: name.to_string(),
            logging_on,
            categories: variables::default_log_categories(),
            sink,
            core: AnyCore::new(system, fmu_type),
        })
    }

    pub fn system(&self) -> System {
        self.core.system()
    }

    pub fn state(&self) -> FmiState {
        self.core.state()
    }

    // ----- logging -------------------------------------------------------------------------

    fn enabled(&self, category: LogCategory) -> bool {
        self.logging_on && self.categories[category.index()]
    }

    /// Errors and warnings are logged even when logging is off: they explain a failed call.
    pub fn log_error(&self, message: &str) {
        self.sink
            .log(Status::Error, LogCategory::StatusError.name(), message);
    }

    pub fn log_warning(&self, message: &str) {
        self.sink
            .log(Status::Warning, LogCategory::StatusWarning.name(), message);
    }

    fn log_call(&self, f: &Func) {
        if self.enabled(LogCategory::Calls) {
            self.sink.log(Status::Ok, LogCategory::Calls.name(), f.name);
        }
    }

    fn log_event(&self, message: &str) {
        if self.enabled(LogCategory::Events) {
            self.sink
                .log(Status::Ok, LogCategory::Events.name(), message);
        }
    }

    /// Whether `f` may be called now (its interface type and the instance's state): the
    /// call-sequence check without its messages.
    #[inline]
    fn callable(&self, f: &Func) -> bool {
        self.in_interface(f) && self.in_state(f)
    }

    /// Whether `f` belongs to the instance's interface type.
    #[inline]
    fn in_interface(&self, f: &Func) -> bool {
        match self.core.fmu_type() {
            FmuType::ModelExchange => f.me,
            FmuType::CoSimulation => f.cs,
        }
    }

    /// Whether `f` is allowed in the instance's state.
    #[inline]
    fn in_state(&self, f: &Func) -> bool {
        f.mask & self.state().bit() != 0
    }

    /// The call-sequence check. Not formatting anything unless it fails.
    fn check(&self, f: &Func) -> Result<(), Status> {
        if !self.in_interface(f) {
            self.log_error(&format!(
                "{}: not available in a {:?} instance.",
                f.name,
                self.core.fmu_type()
            ));
            return Err(Status::Error);
        }
        if !self.in_state(f) {
            self.log_error(&format!(
                "{}: Illegal call sequence (instance is in state {:?}).",
                f.name,
                self.state()
            ));
            return Err(Status::Error);
        }
        Ok(())
    }

    /// Runs `body` after the checks; a rejected call is logged as "<function>: <why>".
    fn run(
        &mut self,
        f: &Func,
        body: impl FnOnce(&mut AnyCore) -> Result<Option<String>, Rejected>,
    ) -> Status {
        self.log_call(f);
        if let Err(s) = self.check(f) {
            return s;
        }
        match body(&mut self.core) {
            Ok(None) => Status::Ok,
            Ok(Some(warning)) => {
                self.log_warning(&format!("{}: {warning}", f.name));
                Status::Warning
            }
            Err(why) => self.refuse(f, &why),
        }
    }

    /// A rejected call of `f`, logged as "<function>: <why>".
    #[cold]
    fn refuse(&self, f: &Func, why: &str) -> Status {
        self.log_error(&format!("{}: {why}", f.name));
        Status::Error
    }

    /// A transition to `to` (both versions; `f` names the function).
    fn enter(&mut self, f: &Func, to: FmiState) -> Status {
        self.run(f, |c| {
            c.set_state(to);
            Ok(None)
        })
    }

    fn exit_initialization(&mut self, f: &Func) -> Status {
        let s = self.run(f, |c| dispatch!(c, c => c.exit_initialization()));
        if s <= Status::Warning {
            self.log_event("initialized");
        }
        s
    }

    /// As freshly instantiated (default parameters, time 0), same system and type.
    fn reset_as(&mut self, f: &Func) -> Status {
        self.run(f, |c| {
            *c = AnyCore::new(c.system(), c.fmu_type());
            Ok(None)
        })
    }

    /// Marks the instance as failed after a panic inside a call.
    pub fn poison(&mut self, function: &str, what: &str) {
        self.core.set_state(FmiState::Error);
        self.log_error(&format!("{function}: internal error ({what})"));
    }

    // ----- common functions ----------------------------------------------------------------

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        self.log_call(&func::SET_DEBUG_LOGGING);
        let mut enabled = if categories.is_empty() {
            variables::default_log_categories()
        } else {
            [false; variables::LOG_CATEGORIES.len()]
        };
        for c in categories {
            match variables::LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => enabled[i] = true,
                None => {
                    let known: Vec<&str> =
                        variables::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    self.log_error(&format!(
                        "fmi2SetDebugLogging: unknown log category '{c}'; known are {}",
                        known.join(", ")
                    ));
                    return Status::Error;
                }
            }
        }
        self.logging_on = on;
        self.categories = enabled;
        Status::Ok
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        self.run(&func::SETUP_EXPERIMENT, |c| {
            dispatch!(c, c => c.setup_experiment(tolerance, start, stop)).map(|_| None)
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.enter(
            &func::ENTER_INITIALIZATION_MODE,
            FmiState::InitializationMode,
        )
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        self.exit_initialization(&func::EXIT_INITIALIZATION_MODE)
    }

    pub fn terminate(&mut self) -> Status {
        self.enter(&func::TERMINATE, FmiState::Terminated)
    }

    /// fmi2Reset: as freshly instantiated (default parameters, time 0), same system and type.
    pub fn reset(&mut self) -> Status {
        self.reset_as(&func::RESET)
    }

    // ----- values --------------------------------------------------------------------------

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        // A rejected read is repeated on the general path, which logs why.
        if let Some(Ok(())) = self.get_real_quick(&func::GET_REAL, vrs, out) {
            return Status::Ok;
        }
        self.get_real_general(vrs, out)
    }

    /// Out of line, so that the fast path's frame stays small.
    #[inline(never)]
    fn get_real_general(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.run(&func::GET_REAL, |c| {
            dispatch!(c, c => c.get_real(vrs, out)).map(|_| None)
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.run(&func::GET_INTEGER, |c| {
            dispatch!(c, c => c.get_integer(vrs, out)).map(|_| None)
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.run(&func::GET_BOOLEAN, |c| {
            dispatch!(c, c => c.get_boolean(vrs, out)).map(|_| None)
        })
    }

    /// There are no String variables: any value reference is unknown.
    pub fn get_string(&mut self, vrs: &[u32]) -> Status {
        self.run(&func::GET_STRING, |_| no_strings(vrs))
    }

    /// A set of inputs and tunable parameters to the values they have, answered by
    /// [`Core::set_inputs_unchanged`]: `true` if so (it changes nothing). Only a call log
    /// (when asked for) needs the general path. The C entries try this first, and
    /// [`Self::set_real`] (or `set_float64`) when it is `false`.
    #[inline(always)]
    pub fn set_inputs_unchanged(&self, vrs: &[u32], values: &[f64]) -> bool {
        !self.enabled(LogCategory::Calls)
            && dispatch!(&self.core, c => c.set_inputs_unchanged(vrs, values))
    }

    /// The sets [`Core::set_inputs_fast`] takes: allowed in every state where it takes them,
    /// and they cannot fail, so only a call log (when asked for) needs the general path.
    #[inline(always)]
    fn set_inputs_fast(&mut self, vrs: &[u32], values: &[f64]) -> bool {
        !self.enabled(LogCategory::Calls)
            && dispatch!(&mut self.core, c => c.set_inputs_fast(vrs, values))
    }

    /// fmi2SetReal ([`Self::set_inputs_unchanged`] is tried before).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if self.set_inputs_fast(vrs, values) {
            return Status::Ok;
        }
        self.run(
            &func::SET_REAL,
            |c| dispatch!(c, c => c.set_real(vrs, values)),
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.run(&func::SET_INTEGER, |c| {
            dispatch!(c, c => c.set_integer(vrs, values)).map(|_| None)
        })
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.run(&func::SET_BOOLEAN, |c| {
            dispatch!(c, c => c.set_boolean(vrs, values)).map(|_| None)
        })
    }

    pub fn set_string(&mut self, vrs: &[u32]) -> Status {
        self.run(&func::SET_STRING, |_| no_strings(vrs))
    }

    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        self.run(&func::GET_DIRECTIONAL_DERIVATIVE, |c| {
            dispatch!(c, c => c.directional_derivative(unknowns, knowns, dv_known, dv_unknown))
                .map(|_| None)
        })
    }

    // ----- FMU state ----------------------------------------------------------------------
    // The FMI 2.0 functions; FMI 3.0's (`v3`) are the same with their own `Func`.

    pub fn get_fmu_state(
        &mut self,
        into: Option<&mut fmu_state::FmuState>,
    ) -> Result<Option<Box<fmu_state::FmuState>>, Status> {
        self.copy_fmu_state(&func::GET_FMU_STATE, into)
    }

    /// Restores `state`; `None` is a NULL or unknown handle.
    pub fn set_fmu_state(&mut self, state: Option<&fmu_state::FmuState>) -> Status {
        self.restore_fmu_state(&func::SET_FMU_STATE, "FMUstate", state)
    }

    /// Whether the importer may free a state now (the handle itself is the FFI layer's).
    pub fn free_fmu_state(&self) -> Status {
        self.allowed(&func::FREE_FMU_STATE)
    }

    pub fn serialized_fmu_state_size(
        &self,
        state: Option<&fmu_state::FmuState>,
    ) -> Result<usize, Status> {
        self.serialized(&func::SERIALIZED_FMU_STATE_SIZE, state)
            .map(|b| b.len())
    }

    /// Writes the serialized `state` into `out`, which must be large enough.
    pub fn serialize_fmu_state(
        &self,
        state: Option<&fmu_state::FmuState>,
        out: &mut [u8],
    ) -> Status {
        self.write_serialized(
            &func::SERIALIZE_FMU_STATE,
            &func::SERIALIZED_FMU_STATE_SIZE,
            state,
            out,
        )
    }

    /// Reads a serialized state into `into` (the importer's existing state object) or, with
    /// `None`, into a new one that is returned.
    pub fn deserialize_fmu_state(
        &mut self,
        bytes: &[u8],
        into: Option<&mut fmu_state::FmuState>,
    ) -> Result<Option<Box<fmu_state::FmuState>>, Status> {
        self.read_serialized(&func::DESERIALIZE_FMU_STATE, bytes, into)
    }

    /// Log and check of a call that does nothing else.
    fn allowed(&self, f: &Func) -> Status {
        self.log_call(f);
        match self.check(f) {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    }

    /// The current state into `into` or, with `None`, into a new one that is returned.
    fn copy_fmu_state(
        &mut self,
        f: &Func,
        into: Option<&mut fmu_state::FmuState>,
    ) -> Result<Option<Box<fmu_state::FmuState>>, Status> {
        self.log_call(f);
        self.check(f)?;
        match into {
            Some(s) => {
                s.core = self.core.clone();
                Ok(None)
            }
            None => Ok(Some(Box::new(fmu_state::FmuState::new(self.core.clone())))),
        }
    }

    /// Restores `state`; `None` is a NULL or unknown handle, named `arg` in the message.
    fn restore_fmu_state(
        &mut self,
        f: &Func,
        arg: &str,
        state: Option<&fmu_state::FmuState>,
    ) -> Status {
        let Some(state) = state else {
            self.log_error(&format!(
                "{}: {arg} is NULL or not a state of this FMU",
                f.name
            ));
            return Status::Error;
        };
        self.run(f, |c| {
            state.check_fits(c)?;
            *c = state.core.clone();
            Ok(None)
        })
    }

    /// The state's serialized form, after the checks of `f`; `None` is a NULL or unknown handle.
    fn serialized(&self, f: &Func, state: Option<&fmu_state::FmuState>) -> Result<Vec<u8>, Status> {
        self.log_call(f);
        self.check(f)?;
        match state {
            Some(st) => Ok(fmu_state::serialize(&st.core)),
            None => {
                self.log_error(&format!(
                    "{}: FMUstate is NULL or not a state of this FMU",
                    f.name
                ));
                Err(Status::Error)
            }
        }
    }

    /// The serialized `state` into `out`; too small a buffer is an error that points to
    /// `size` (the function that tells the size).
    fn write_serialized(
        &self,
        f: &Func,
        size: &Func,
        state: Option<&fmu_state::FmuState>,
        out: &mut [u8],
    ) -> Status {
        let bytes = match self.serialized(f, state) {
            Ok(b) => b,
            Err(s) => return s,
        };
        let Some(dest) = out.get_mut(..bytes.len()) else {
            self.log_error(&format!(
                "{}: buffer of {} bytes is too small, {} needed (see {})",
                f.name,
                out.len(),
                bytes.len(),
                size.name
            ));
            return Status::Error;
        };
        dest.copy_from_slice(&bytes);
        Status::Ok
    }

    /// Reads a serialized state (one format for both versions) into `into` or, with `None`,
    /// into a new one that is returned.
    fn read_serialized(
        &mut self,
        f: &Func,
        bytes: &[u8],
        into: Option<&mut fmu_state::FmuState>,
    ) -> Result<Option<Box<fmu_state::FmuState>>, Status> {
        self.log_call(f);
        self.check(f)?;
        let core =
            fmu_state::deserialize(bytes, self.system(), self.core.fmu_type()).map_err(|why| {
                self.log_error(&format!("{}: {why}", f.name));
                Status::Error
            })?;
        match into {
            Some(s) => {
                s.core = core;
                Ok(None)
            }
            None => Ok(Some(Box::new(fmu_state::FmuState::new(core)))),
        }
    }

    // ----- Co-Simulation -------------------------------------------------------------------

    pub fn do_step(&mut self, tc: f64, h: f64) -> Status {
        self.step_as(&func::DO_STEP, tc, h)
    }

    /// `Core::get_real` (a read of states and outputs in a tighter loop) without the general path's
    /// entry, when no call log is asked for and the call is allowed now (both versions; `f`
    /// names the function); `None`: not taken.
    #[inline]
    fn get_real_quick(
        &mut self,
        f: &Func,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Option<Result<(), Rejected>> {
        if vrs.len() != out.len() || self.enabled(LogCategory::Calls) || !self.callable(f) {
            return None;
        }
        if dispatch!(&self.core, c => c.get_signals(vrs, out)) {
            return Some(Ok(()));
        }
        Some(self.get_real_core(vrs, out))
    }

    /// Out of line, so that the signals' loop keeps a small frame.
    #[inline(never)]
    fn get_real_core(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Rejected> {
        dispatch!(&mut self.core, c => c.get_real(vrs, out))
    }

    /// One communication step (both versions; `f` names the function).
    #[inline]
    fn step_as(&mut self, f: &Func, tc: f64, h: f64) -> Status {
        // A step of a master's grid with nothing set since the last (served from the last
        // integrator step's dense output, or integrated) without the general path's entry;
        // only a call log needs that.
        if !self.enabled(LogCategory::Calls) && self.callable(f) {
            match dispatch!(&mut self.core, c => c.step_quick(tc, h)) {
                Quick::Served => return Status::Ok,
                Quick::Integrate(t_end) => {
                    return match dispatch!(&mut self.core, c => c.integrate_step(t_end)) {
                        Ok(()) => Status::Ok,
                        Err(why) => self.refuse(f, &why),
                    }
                }
                Quick::General => {}
            }
        }
        self.step_general(f, tc, h)
    }

    /// Out of line, so that the fast path's frame stays small.
    #[inline(never)]
    fn step_general(&mut self, f: &Func, tc: f64, h: f64) -> Status {
        self.run(f, |c| dispatch!(c, c => c.do_step(tc, h)).map(|_| None))
    }

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Status {
        self.run(&func::SET_REAL_INPUT_DERIVATIVES, |c| {
            dispatch!(c, c => c.set_input_derivatives(vrs, orders, values)).map(|_| None)
        })
    }

    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Status {
        self.run(&func::GET_REAL_OUTPUT_DERIVATIVES, |c| {
            dispatch!(c, c => c.get_output_derivatives(vrs, orders, out)).map(|_| None)
        })
    }

    pub fn cancel_step(&mut self) -> Status {
        self.run(&func::CANCEL_STEP, |_| Ok(None))
    }

    /// fmi2GetStatus / GetRealStatus / GetIntegerStatus / GetBooleanStatus / GetStringStatus.
    pub fn get_status(&mut self, f: &Func, kind: StatusKind) -> Result<StatusValue, Status> {
        self.log_call(f);
        self.check(f)?;
        let last = dispatch!(&self.core, c => c.last_successful_time);
        let failed = self.state() == FmiState::Error;
        let v = match (f.name, kind) {
            ("fmi2GetStatus", StatusKind::DoStepStatus) => Some(StatusValue::Status(if failed {
                Status::Error
            } else {
                Status::Ok
            })),
            ("fmi2GetRealStatus", StatusKind::LastSuccessfulTime) if !last.is_finite() => {
                self.log_error(&format!(
                    "{}: fmi2LastSuccessfulTime = {last} is not finite",
                    f.name
                ));
                return Err(Status::Error);
            }
            ("fmi2GetRealStatus", StatusKind::LastSuccessfulTime) => Some(StatusValue::Real(last)),
            ("fmi2GetBooleanStatus", StatusKind::Terminated) => Some(StatusValue::Boolean(false)),
            _ => None,
        };
        v.ok_or_else(|| {
            self.log_error(&format!(
                "{}: status kind {kind:?} is not provided (doStep is synchronous)",
                f.name
            ));
            Status::Discard
        })
    }

    // ----- Model Exchange ------------------------------------------------------------------

    pub fn enter_event_mode(&mut self) -> Status {
        self.enter(&func::ENTER_EVENT_MODE, FmiState::EventMode)
    }

    pub fn new_discrete_states(&mut self, info: &mut EventInfo) -> Status {
        self.no_discrete_states(&func::NEW_DISCRETE_STATES, info)
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        self.enter(
            &func::ENTER_CONTINUOUS_TIME_MODE,
            FmiState::ContinuousTimeMode,
        )
    }

    /// No events: never asks for event mode or termination.
    pub fn completed_integrator_step(&mut self) -> Status {
        self.run(&func::COMPLETED_INTEGRATOR_STEP, |_| Ok(None))
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        self.set_time_as(&func::SET_TIME, t)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        self.set_states_as(&func::SET_CONTINUOUS_STATES, x)
    }

    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Status {
        self.get_states_as(&func::GET_CONTINUOUS_STATES, out)
    }

    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Status {
        self.derivatives_as(&func::GET_DERIVATIVES, out)
    }

    pub fn get_nominals(&mut self, out: &mut [f64]) -> Status {
        self.nominals_as(&func::GET_NOMINALS, out)
    }

    pub fn get_event_indicators(&mut self, n: usize) -> Status {
        self.event_indicators_as(&func::GET_EVENT_INDICATORS, "ni", n)
    }

    // The Model Exchange functions of both versions; `f` names the function.

    /// No events: nothing to update, nothing asked for.
    fn no_discrete_states(&mut self, f: &Func, info: &mut EventInfo) -> Status {
        self.run(f, |_| {
            *info = EventInfo::default();
            Ok(None)
        })
    }

    fn set_time_as(&mut self, f: &Func, t: f64) -> Status {
        self.run(f, |c| dispatch!(c, c => c.set_time(t)).map(|_| None))
    }

    fn set_states_as(&mut self, f: &Func, x: &[f64]) -> Status {
        self.run(f, |c| {
            dispatch!(c, c => c.set_continuous_states(x)).map(|_| None)
        })
    }

    fn get_states_as(&mut self, f: &Func, out: &mut [f64]) -> Status {
        self.run(f, |c| {
            dispatch!(c, c => c.get_continuous_states(out)).map(|_| None)
        })
    }

    fn derivatives_as(&mut self, f: &Func, out: &mut [f64]) -> Status {
        self.run(f, |c| {
            dispatch!(c, c => c.get_derivatives(out)).map(|_| None)
        })
    }

    fn nominals_as(&mut self, f: &Func, out: &mut [f64]) -> Status {
        self.run(f, |c| dispatch!(c, c => c.get_nominals(out)).map(|_| None))
    }

    /// There are none: only `n = 0` (the argument named `arg`) is right.
    fn event_indicators_as(&mut self, f: &Func, arg: &str, n: usize) -> Status {
        self.run(f, |_| {
            if n == 0 {
                Ok(None)
            } else {
                Err(format!("{arg} = {n}: this model has 0 event indicators"))
            }
        })
    }
}

/// A value returned by the fmi2Get*Status functions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StatusValue {
    Status(Status),
    Real(f64),
    Boolean(bool),
}

fn no_strings(vrs: &[u32]) -> Result<Option<String>, Rejected> {
    match vrs.first() {
        None => Ok(None),
        Some(vr) => Err(format!(
            "unknown String valueReference {vr}: this model has no String variables"
        )),
    }
}
