//! The FMI 3.0 functions of [`Instance`]: the same core, state machine and logging as FMI 2.0,
//! with FMI 3.0's function names, allowed-state masks and argument types. [`crate::fmi3`] only
//! converts C pointers and calls into here.
//!
//! The FMI 3.0 states map onto [`FmiState`]: Step Mode is `StepComplete`; Configuration,
//! Reconfiguration, Intermediate Update, Clock Activation and Step Discarded Mode are never
//! entered (no structural parameters, no clocks, no intermediate update, doStep never
//! discards). Co-Simulation has no Event Mode (`hasEventMode = false`). As in FMI 2.0, a
//! rejected call leaves the instance as it was, so the importer may continue with it.

use super::fmu_state::FmuState;
use super::model_description::VR_TIME;
use super::variables::{self, Kind, Variable};
use super::*;

/// FMI 3.0 gets are allowed in every state (Instantiated returns the start values).
const GET3: u8 = ANY;
const SET_FLOAT: u8 = INSTANTIATED | INIT | EVENT | CONT | STEP;
const SET_OTHER: u8 = INSTANTIATED | INIT | EVENT | STEP;
/// Where the model equations can be evaluated (ME).
const EVALUATED: u8 = INIT | EVENT | CONT | TERMINATED | ERROR;
const DERIVATIVES: u8 = INIT | EVENT | CONT | STEP | TERMINATED | ERROR;

const fn none(name: &'static str, mask: u8) -> Func {
    Func {
        name,
        mask,
        me: false,
        cs: false,
    }
}

pub mod func3 {
    //! The allowed-state mask of every FMI 3.0 function (FMI 3.0.2 sections 2.3, 3.2, 4.2).
    use super::*;
    pub const SET_DEBUG_LOGGING: Func = both("fmi3SetDebugLogging", ANY);
    pub const ENTER_INITIALIZATION_MODE: Func = both("fmi3EnterInitializationMode", INSTANTIATED);
    pub const EXIT_INITIALIZATION_MODE: Func = both("fmi3ExitInitializationMode", INIT);
    pub const ENTER_EVENT_MODE: Func = me("fmi3EnterEventMode", CONT);
    pub const TERMINATE: Func = both("fmi3Terminate", EVENT | CONT | STEP);
    pub const RESET: Func = both("fmi3Reset", ANY);
    pub const GET_FLOAT64: Func = both("fmi3GetFloat64", GET3);
    pub const GET_INT32: Func = both("fmi3GetInt32", GET3);
    pub const GET_INT64: Func = both("fmi3GetInt64", GET3);
    pub const GET_BOOLEAN: Func = both("fmi3GetBoolean", GET3);
    pub const SET_FLOAT64: Func = both("fmi3SetFloat64", SET_FLOAT);
    pub const SET_INT32: Func = both("fmi3SetInt32", SET_OTHER);
    pub const SET_INT64: Func = both("fmi3SetInt64", SET_OTHER);
    pub const SET_BOOLEAN: Func = both("fmi3SetBoolean", SET_OTHER);
    /// A getter of a type this FMU has no variables of.
    pub const fn getter(name: &'static str) -> Func {
        both(name, GET3)
    }
    /// A setter of a type this FMU has no variables of.
    pub const fn setter(name: &'static str) -> Func {
        both(name, SET_OTHER)
    }
    pub const GET_NUMBER_OF_VARIABLE_DEPENDENCIES: Func =
        both("fmi3GetNumberOfVariableDependencies", ANY);
    pub const GET_VARIABLE_DEPENDENCIES: Func = both("fmi3GetVariableDependencies", ANY);
    pub const GET_FMU_STATE: Func = both("fmi3GetFMUState", ANY);
    pub const SET_FMU_STATE: Func = both("fmi3SetFMUState", ANY);
    pub const FREE_FMU_STATE: Func = both("fmi3FreeFMUState", ANY);
    pub const SERIALIZED_FMU_STATE_SIZE: Func = both("fmi3SerializedFMUStateSize", ANY);
    pub const SERIALIZE_FMU_STATE: Func = both("fmi3SerializeFMUState", ANY);
    pub const DESERIALIZE_FMU_STATE: Func = both("fmi3DeserializeFMUState", ANY);
    pub const GET_DIRECTIONAL_DERIVATIVE: Func = both("fmi3GetDirectionalDerivative", DERIVATIVES);
    pub const GET_ADJOINT_DERIVATIVE: Func = both("fmi3GetAdjointDerivative", DERIVATIVES);
    /// Refused in every state, with the reason (no structural parameters).
    pub const ENTER_CONFIGURATION_MODE: Func = both("fmi3EnterConfigurationMode", ANY);
    /// Configuration Mode is never entered.
    pub const EXIT_CONFIGURATION_MODE: Func = both("fmi3ExitConfigurationMode", 0);
    /// The clock functions (this FMU has no clocks).
    pub const fn clock(name: &'static str) -> Func {
        both(name, ANY)
    }
    /// Refused in every state, with the reason (providesEvaluateDiscreteStates = false).
    pub const EVALUATE_DISCRETE_STATES: Func = both("fmi3EvaluateDiscreteStates", ANY);
    pub const UPDATE_DISCRETE_STATES: Func = both("fmi3UpdateDiscreteStates", EVENT);
    pub const ENTER_CONTINUOUS_TIME_MODE: Func = me("fmi3EnterContinuousTimeMode", EVENT);
    pub const COMPLETED_INTEGRATOR_STEP: Func = me("fmi3CompletedIntegratorStep", CONT);
    pub const SET_TIME: Func = me("fmi3SetTime", EVENT | CONT);
    pub const SET_CONTINUOUS_STATES: Func = me("fmi3SetContinuousStates", CONT);
    pub const GET_CONTINUOUS_STATE_DERIVATIVES: Func =
        me("fmi3GetContinuousStateDerivatives", EVALUATED);
    pub const GET_EVENT_INDICATORS: Func = me("fmi3GetEventIndicators", EVALUATED);
    pub const GET_CONTINUOUS_STATES: Func = me("fmi3GetContinuousStates", EVALUATED);
    pub const GET_NOMINALS: Func = me("fmi3GetNominalsOfContinuousStates", EVALUATED);
    pub const GET_NUMBER_OF_EVENT_INDICATORS: Func = me("fmi3GetNumberOfEventIndicators", ANY);
    pub const GET_NUMBER_OF_CONTINUOUS_STATES: Func = me("fmi3GetNumberOfContinuousStates", ANY);
    /// Only from Event Mode, which Co-Simulation does not have here: refused in every state,
    /// with that reason.
    pub const ENTER_STEP_MODE: Func = cs("fmi3EnterStepMode", ANY);
    pub const GET_OUTPUT_DERIVATIVES: Func =
        cs("fmi3GetOutputDerivatives", STEP | TERMINATED | ERROR);
    pub const DO_STEP: Func = cs("fmi3DoStep", STEP);
    /// Scheduled Execution only, which this FMU does not provide.
    pub const ACTIVATE_MODEL_PARTITION: Func = none("fmi3ActivateModelPartition", 0);
}

/// FMI 3.0's name of a variable's type.
fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Float64",
        Kind::Integer => "Int32",
        Kind::Boolean => "Boolean",
        Kind::Enumeration(_) => "Enumeration (use fmi3GetInt64 / fmi3SetInt64)",
    }
}

fn describe(v: &Variable) -> String {
    format!("variable {} (valueReference {})", v.name, v.vr)
}

/// The error of a variable `v` used as one of type `wanted`.
fn wrong_type(v: &Variable, wanted: &str) -> String {
    format!(
        "{} is of type {}, not {wanted}",
        describe(v),
        type_name(v.kind)
    )
}

/// An FMI 3.0 variable type: the kinds of the variable table it accepts, and its name.
#[derive(Clone, Copy)]
struct Type3(fn(Kind) -> bool, &'static str);

const FLOAT64: Type3 = Type3(|k| k == Kind::Real, "Float64");
const INT32: Type3 = Type3(|k| k == Kind::Integer, "Int32");
/// The enumerations, whose values FMI 3.0 passes as Int64.
const INT64: Type3 = Type3(|k| matches!(k, Kind::Enumeration(_)), "Enumeration (Int64)");
const BOOLEAN: Type3 = Type3(|k| k == Kind::Boolean, "Boolean");

/// The FMI 3.0 form of a core message that names an FMI 2.0 function.
pub fn fmi3_text(message: &str) -> std::borrow::Cow<'_, str> {
    if !message.contains("fmi2") {
        return message.into();
    }
    const NAMES: [(&str, &str); 8] = [
        ("fmi2Get/SetInteger", "fmi3Get/SetInt64"),
        ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
        ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
        ("fmi2GetReal", "fmi3GetFloat64"),
        ("fmi2SetReal", "fmi3SetFloat64"),
        ("fmi2SetDebugLogging", "fmi3SetDebugLogging"),
        ("fmi2OK", "fmi3OK"),
        ("fmi2Error", "fmi3Error"),
    ];
    let mut s = message.to_string();
    for (a, b) in NAMES {
        s = s.replace(a, b);
    }
    s.into()
}

/// The answer of `fmi3UpdateDiscreteStates` (no events: all false).
pub type DiscreteStatesUpdate = EventInfo;

impl Instance {
    /// fmi3InstantiateModelExchange / fmi3InstantiateCoSimulation: picks the system by comparing
    /// `token` with both models' instantiation tokens.
    pub fn new3(
        name: &str,
        fmu_type: FmuType,
        token: &str,
        logging_on: bool,
        sink: Box<dyn LogSink>,
    ) -> Result<Self, (InstantiateError, Box<dyn LogSink>)> {
        let f = match fmu_type {
            FmuType::ModelExchange => "fmi3InstantiateModelExchange",
            FmuType::CoSimulation => "fmi3InstantiateCoSimulation",
        };
        let system = [System::Alpha, System::Beta]
            .into_iter()
            .find(|&s| model_description::instantiation_token(s) == token);
        let Some(system) = system else {
            let msg = format!(
                "{f}: unknown instantiationToken '{token}'; this library provides \
                 MotionStageAlpha {} and MotionStageBeta {} (FMI 3.0)",
                model_description::instantiation_token(System::Alpha),
                model_description::instantiation_token(System::Beta)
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

    /// fmi3SetDebugLogging: with no categories `on` switches logging as a whole (with the
    /// default categories, all but `logCalls`); with categories it switches those on or off.
    pub fn set_debug_logging3(&mut self, on: bool, categories: &[&str]) -> Status {
        let f = &func3::SET_DEBUG_LOGGING;
        self.log_call(f);
        let mut enabled = self.categories;
        if categories.is_empty() {
            self.logging_on = on;
            self.categories = variables::default_log_categories();
            return Status::Ok;
        }
        for c in categories {
            match variables::LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => enabled[i] = on,
                None => {
                    let known: Vec<&str> =
                        variables::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    self.log_error(&format!(
                        "{}: unknown log category '{c}'; known are {}",
                        f.name,
                        known.join(", ")
                    ));
                    return Status::Error;
                }
            }
        }
        if on {
            self.logging_on = true;
        }
        self.categories = enabled;
        Status::Ok
    }

    /// fmi3EnterInitializationMode: the experiment (FMI 2.0's fmi2SetupExperiment) and the
    /// transition in one call.
    pub fn enter_initialization_mode3(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        self.run(&func3::ENTER_INITIALIZATION_MODE, |c| {
            dispatch!(c, c => c.setup_experiment(tolerance, start, stop))?;
            c.set_state(FmiState::InitializationMode);
            Ok(None)
        })
    }

    pub fn exit_initialization_mode3(&mut self) -> Status {
        self.exit_initialization(&func3::EXIT_INITIALIZATION_MODE)
    }

    pub fn enter_event_mode3(&mut self) -> Status {
        let f = &func3::ENTER_EVENT_MODE;
        if self.no_event_mode(
            f,
            "hasEventMode = false, instantiated with eventModeUsed = false",
        ) {
            return Status::Error;
        }
        self.enter(f, FmiState::EventMode)
    }

    /// Whether `f` is called in a Co-Simulation instance, which has no Event Mode; then it is
    /// logged as an error with `why`.
    fn no_event_mode(&self, f: &Func, why: &str) -> bool {
        if self.core.fmu_type() != FmuType::CoSimulation {
            return false;
        }
        self.log_call(f);
        self.log_error(&format!(
            "{}: this Co-Simulation FMU has no Event Mode ({why})",
            f.name
        ));
        true
    }

    pub fn terminate3(&mut self) -> Status {
        self.enter(&func3::TERMINATE, FmiState::Terminated)
    }

    /// fmi3Reset: as freshly instantiated (default parameters, time 0), same system and type.
    pub fn reset3(&mut self) -> Status {
        self.reset_as(&func3::RESET)
    }

    // ----- values --------------------------------------------------------------------------

    /// One value per value reference: every variable of this FMU is a scalar.
    fn check_count(n_vrs: usize, n_values: usize) -> Result<(), String> {
        if n_values == n_vrs {
            return Ok(());
        }
        Err(format!(
            "nValues = {n_values} but nValueReferences = {n_vrs}: every variable of this FMU is \
             a scalar"
        ))
    }

    /// Every value reference known has a variable of type `ty`; unknown ones are left to the
    /// core, whose message names the model.
    fn check_kinds(system: System, vrs: &[u32], n_values: usize, ty: Type3) -> Result<(), String> {
        Self::check_count(vrs.len(), n_values)?;
        for &vr in vrs {
            if let Some(v) = variables::find(system, vr) {
                if !(ty.0)(v.kind) {
                    return Err(wrong_type(v, ty.1));
                }
            }
        }
        Ok(())
    }

    /// A get of type `ty` through the core's `i32` values (`get`), each converted by `conv`.
    fn get_via_i32<T>(
        &mut self,
        f: &Func,
        ty: Type3,
        vrs: &[u32],
        out: &mut [T],
        get: impl FnOnce(&mut AnyCore, &mut [i32]) -> Result<(), Rejected>,
        conv: fn(i32) -> T,
    ) -> Status {
        let sys = self.system();
        self.run(f, |c| {
            Self::check_kinds(sys, vrs, out.len(), ty)?;
            let mut v = vec![0i32; vrs.len()];
            get(c, &mut v)?;
            for (o, x) in out.iter_mut().zip(v) {
                *o = conv(x);
            }
            Ok(None)
        })
    }

    /// The Float64 variables: the Reals of the variable table and the independent variable
    /// `time` ([`VR_TIME`], FMI 3.0 only). The core's call is the fast path (the same as
    /// fmi2GetReal's); `time` and the FMI 3.0 wording of a type error are worked out only when
    /// it refuses.
    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        // A rejected read is repeated on the general path below, which also reads the time.
        if let Some(Ok(())) = self.get_real_quick(&func3::GET_FLOAT64, vrs, out) {
            return Status::Ok;
        }
        let sys = self.system();
        self.run(&func3::GET_FLOAT64, |c| {
            Self::check_count(vrs.len(), out.len())?;
            let Err(e) = dispatch!(&mut *c, c => c.get_real(vrs, out)) else {
                return Ok(None);
            };
            Self::check_kinds(sys, vrs, out.len(), FLOAT64)?;
            if !vrs.contains(&VR_TIME) {
                return Err(e);
            }
            for (k, &vr) in vrs.iter().enumerate() {
                if vr == VR_TIME {
                    out[k] = dispatch!(&*c, c => c.time);
                } else {
                    dispatch!(&mut *c, c => c.get_real(&vrs[k..=k], &mut out[k..=k]))?;
                }
            }
            Ok(None)
        })
    }

    /// As fmi2SetReal (the core checks every value before it changes any), with the FMI 3.0
    /// wording of a type error. As there, the C entry first tries
    /// [`Instance::set_inputs_unchanged`], and inputs are set without the call-sequence check
    /// (their states are those where fmi3SetFloat64 is allowed, the same as fmi2SetReal's).
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if vrs.len() == values.len() && self.set_inputs_fast(vrs, values) {
            return Status::Ok;
        }
        let sys = self.system();
        self.run(&func3::SET_FLOAT64, |c| {
            Self::check_count(vrs.len(), values.len())?;
            let e = match dispatch!(c, c => c.set_real(vrs, values)) {
                Ok(w) => return Ok(w),
                Err(e) => e,
            };
            Self::check_kinds(sys, vrs, values.len(), FLOAT64)?;
            if vrs.contains(&VR_TIME) {
                return Err(format!(
                    "variable time (valueReference {VR_TIME}) is the independent variable: it \
                     cannot be set (Model Exchange: fmi3SetTime)"
                ));
            }
            Err(e)
        })
    }

    /// The Int32 variables are the Integer forms of the options (`reference_source_int`,
    /// `solver_int`).
    pub fn get_int32(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        let sys = self.system();
        self.run(&func3::GET_INT32, |c| {
            Self::check_kinds(sys, vrs, out.len(), INT32)?;
            dispatch!(c, c => c.get_integer(vrs, out)).map(|_| None)
        })
    }

    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let sys = self.system();
        self.run(&func3::SET_INT32, |c| {
            Self::check_kinds(sys, vrs, values.len(), INT32)?;
            dispatch!(c, c => c.set_integer(vrs, values)).map(|_| None)
        })
    }

    /// The enumerations (`reference_source`, `solver`), whose values FMI 3.0 passes as Int64.
    pub fn get_int64(&mut self, vrs: &[u32], out: &mut [i64]) -> Status {
        let get = |c: &mut AnyCore, v: &mut [i32]| dispatch!(c, c => c.get_integer(vrs, v));
        self.get_via_i32(&func3::GET_INT64, INT64, vrs, out, get, i64::from)
    }

    pub fn set_int64(&mut self, vrs: &[u32], values: &[i64]) -> Status {
        let sys = self.system();
        self.run(&func3::SET_INT64, |c| {
            Self::check_kinds(sys, vrs, values.len(), INT64)?;
            let mut narrow = Vec::with_capacity(values.len());
            for (&vr, &x) in vrs.iter().zip(values) {
                match i32::try_from(x) {
                    Ok(n) => narrow.push(n),
                    Err(_) => {
                        let v = variables::find(sys, vr);
                        let allowed = v.and_then(|v| v.option_type()).map(|e| e.mapping());
                        return Err(format!(
                            "{} = {x}: allowed are {}",
                            v.map_or_else(|| format!("valueReference {vr}"), describe),
                            allowed.unwrap_or_default()
                        ));
                    }
                }
            }
            dispatch!(c, c => c.set_integer(vrs, &narrow)).map(|_| None)
        })
    }

    pub fn get_boolean3(&mut self, vrs: &[u32], out: &mut [u8]) -> Status {
        let get = |c: &mut AnyCore, v: &mut [i32]| dispatch!(c, c => c.get_boolean(vrs, v));
        self.get_via_i32(&func3::GET_BOOLEAN, BOOLEAN, vrs, out, get, |x| {
            u8::from(x != 0)
        })
    }

    pub fn set_boolean3(&mut self, vrs: &[u32], values: &[u8]) -> Status {
        let sys = self.system();
        self.run(&func3::SET_BOOLEAN, |c| {
            Self::check_kinds(sys, vrs, values.len(), BOOLEAN)?;
            let wide: Vec<i32> = values.iter().map(|&b| i32::from(b != 0)).collect();
            dispatch!(c, c => c.set_boolean(vrs, &wide)).map(|_| None)
        })
    }

    /// A get or set of a type (`ty`) this FMU has no variables of: nothing to do for no value
    /// references, an error naming the first one otherwise.
    pub fn no_variables_of(&mut self, f: &Func, ty: &str, vrs: &[u32], n_values: usize) -> Status {
        let sys = self.system();
        self.run(f, |_| {
            Self::check_count(vrs.len(), n_values)?;
            match vrs.first() {
                None => Ok(None),
                Some(&vr) => Err(match variables::find(sys, vr) {
                    Some(v) => wrong_type(v, ty),
                    None => format!(
                        "unknown valueReference {vr}: MotionStage{} has no {ty} variables",
                        core::capitalized(sys)
                    ),
                }),
            }
        })
    }

    /// The clock functions: this FMU has no clocks.
    pub fn no_clocks(&mut self, f: &Func, vrs: &[u32]) -> Status {
        self.run(f, |_| match vrs.first() {
            None => Ok(None),
            Some(vr) => Err(format!(
                "valueReference {vr} is not a Clock: this FMU has no clocks"
            )),
        })
    }

    /// A function this FMU does not provide (its capability flag is false): always an error
    /// with `why`.
    pub fn not_provided(&mut self, f: &Func, why: &str) -> Status {
        self.run(f, |_| Err(why.to_string()))
    }

    // ----- FMU state ----------------------------------------------------------------------

    pub fn get_fmu_state3(
        &mut self,
        into: Option<&mut FmuState>,
    ) -> Result<Option<Box<FmuState>>, Status> {
        self.copy_fmu_state(&func3::GET_FMU_STATE, into)
    }

    /// Restores `state`; `None` is a NULL or unknown handle.
    pub fn set_fmu_state3(&mut self, state: Option<&FmuState>) -> Status {
        self.restore_fmu_state(&func3::SET_FMU_STATE, "FMUState", state)
    }

    pub fn free_fmu_state3(&self) -> Status {
        self.allowed(&func3::FREE_FMU_STATE)
    }

    pub fn serialized_fmu_state_size3(&self, state: Option<&FmuState>) -> Result<usize, Status> {
        self.serialized(&func3::SERIALIZED_FMU_STATE_SIZE, state)
            .map(|b| b.len())
    }

    /// Writes the serialized `state` into `out`, which must be large enough.
    pub fn serialize_fmu_state3(&self, state: Option<&FmuState>, out: &mut [u8]) -> Status {
        self.write_serialized(
            &func3::SERIALIZE_FMU_STATE,
            &func3::SERIALIZED_FMU_STATE_SIZE,
            state,
            out,
        )
    }

    /// Reads a serialized state (the format of FMI 2.0) into `into` or, with `None`, into a
    /// new one that is returned.
    pub fn deserialize_fmu_state3(
        &mut self,
        bytes: &[u8],
        into: Option<&mut FmuState>,
    ) -> Result<Option<Box<FmuState>>, Status> {
        self.read_serialized(&func3::DESERIALIZE_FMU_STATE, bytes, into)
    }

    // ----- partial derivatives -------------------------------------------------------------

    fn check_seed_lengths(
        n_unknowns: usize,
        n_knowns: usize,
        n_seed: usize,
        n_sensitivity: usize,
        seed_of: usize,
        sensitivity_of: usize,
    ) -> Result<(), String> {
        if n_seed != seed_of || n_sensitivity != sensitivity_of {
            return Err(format!(
                "nSeed = {n_seed}, nSensitivity = {n_sensitivity} for {n_unknowns} unknowns \
                 and {n_knowns} knowns: expected nSeed = {seed_of}, nSensitivity = \
                 {sensitivity_of} (every variable is a scalar)"
            ));
        }
        Ok(())
    }

    /// `sensitivity = J seed`, J the analytic Jacobian of the unknowns with respect to the
    /// knowns (the same as fmi2GetDirectionalDerivative).
    pub fn directional_derivative3(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Status {
        self.run(&func3::GET_DIRECTIONAL_DERIVATIVE, |c| {
            let (nu, nk) = (unknowns.len(), knowns.len());
            Self::check_seed_lengths(nu, nk, seed.len(), sensitivity.len(), nk, nu)?;
            dispatch!(c, c => c.directional_derivative(unknowns, knowns, seed, sensitivity))
                .map(|_| None)
        })
    }

    /// `sensitivity = seed^T J`: column `j` of J from the directional derivative with the unit
    /// seed on known `j`, so that both functions use the one analytic Jacobian.
    pub fn adjoint_derivative3(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Status {
        self.run(&func3::GET_ADJOINT_DERIVATIVE, |c| {
            let (nu, nk) = (unknowns.len(), knowns.len());
            Self::check_seed_lengths(nu, nk, seed.len(), sensitivity.len(), nu, nk)?;
            if let Some(d) = seed.iter().find(|d| !d.is_finite()) {
                return Err(format!("seed = {d}: allowed are finite values"));
            }
            let mut unit = vec![0.0; nk];
            let mut column = vec![0.0; nu];
            for j in 0..nk {
                unit.iter_mut().for_each(|u| *u = 0.0);
                unit[j] = 1.0;
                dispatch!(&*c, c => c.directional_derivative(unknowns, knowns, &unit, &mut column))?;
                sensitivity[j] = seed.iter().zip(&column).map(|(s, d)| s * d).sum();
            }
            if let Some(d) = sensitivity.iter().find(|d| !d.is_finite()) {
                return Err(format!("adjoint derivative {d} is not finite"));
            }
            Ok(None)
        })
    }

    // ----- Model Exchange ------------------------------------------------------------------

    pub fn update_discrete_states3(&mut self, info: &mut DiscreteStatesUpdate) -> Status {
        let f = &func3::UPDATE_DISCRETE_STATES;
        if self.no_event_mode(f, "hasEventMode = false") {
            return Status::Error;
        }
        self.no_discrete_states(f, info)
    }

    pub fn enter_continuous_time_mode3(&mut self) -> Status {
        self.enter(
            &func3::ENTER_CONTINUOUS_TIME_MODE,
            FmiState::ContinuousTimeMode,
        )
    }

    /// No events: never asks for Event Mode or termination.
    pub fn completed_integrator_step3(&mut self) -> Status {
        self.run(&func3::COMPLETED_INTEGRATOR_STEP, |_| Ok(None))
    }

    pub fn set_time3(&mut self, t: f64) -> Status {
        self.set_time_as(&func3::SET_TIME, t)
    }

    pub fn set_continuous_states3(&mut self, x: &[f64]) -> Status {
        self.set_states_as(&func3::SET_CONTINUOUS_STATES, x)
    }

    pub fn get_continuous_states3(&mut self, out: &mut [f64]) -> Status {
        self.get_states_as(&func3::GET_CONTINUOUS_STATES, out)
    }

    pub fn get_continuous_state_derivatives3(&mut self, out: &mut [f64]) -> Status {
        self.derivatives_as(&func3::GET_CONTINUOUS_STATE_DERIVATIVES, out)
    }

    pub fn get_nominals3(&mut self, out: &mut [f64]) -> Status {
        self.nominals_as(&func3::GET_NOMINALS, out)
    }

    pub fn get_event_indicators3(&mut self, n: usize) -> Status {
        self.event_indicators_as(&func3::GET_EVENT_INDICATORS, "nEventIndicators", n)
    }

    /// fmi3GetNumberOfContinuousStates (`events = false`) or fmi3GetNumberOfEventIndicators.
    pub fn number_of3(&mut self, events: bool) -> Result<usize, Status> {
        let (f, n) = if events {
            (&func3::GET_NUMBER_OF_EVENT_INDICATORS, 0)
        } else {
            (
                &func3::GET_NUMBER_OF_CONTINUOUS_STATES,
                self.core.n_states(),
            )
        };
        self.log_call(f);
        self.check(f)?;
        Ok(n)
    }

    // ----- Co-Simulation -------------------------------------------------------------------

    /// One communication step; the time reached (the last successful time) is returned with
    /// every status, as `fmi3DoStep`'s `lastSuccessfulTime`.
    pub fn do_step3(&mut self, tc: f64, h: f64) -> (Status, f64) {
        let s = self.step_as(&func3::DO_STEP, tc, h);
        (s, dispatch!(&self.core, c => c.last_successful_time))
    }

    pub fn get_output_derivatives3(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Status {
        self.run(&func3::GET_OUTPUT_DERIVATIVES, |c| {
            Self::check_count(vrs.len(), out.len())?;
            dispatch!(c, c => c.get_output_derivatives(vrs, orders, out)).map(|_| None)
        })
    }
}
