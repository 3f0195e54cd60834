//! The FMI 2.0 C interface as an importer sees it: the exported symbols declared from the
//! standard's headers (fmi2FunctionTypes.h), callbacks with a per-instance environment that
//! records every log message, and the variable list read from the checked-in modelDescription.
//! Nothing here uses the crate's own FMI types, so the tests exercise the C ABI as FMPy does.

#![allow(dead_code, non_snake_case, clippy::missing_safety_doc)]

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr;
use std::sync::Mutex;

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;

pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;
pub const PENDING: c_int = 5;

pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

/// The logger is variadic in C; on the x86-64 and AArch64 ABIs a callee that ignores the
/// variadic part can be declared with the fixed arguments only (as other Rust importers do).
pub type Logger = extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<extern "C" fn(*mut c_void)>,
    pub step_finished: Option<extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

#[repr(C)]
#[derive(Default, Debug, Clone, Copy)]
pub struct EventInfo {
    pub new_discrete_states_needed: c_int,
    pub terminate_simulation: c_int,
    pub nominals_of_continuous_states_changed: c_int,
    pub values_of_continuous_states_changed: c_int,
    pub next_event_time_defined: c_int,
    pub next_event_time: f64,
}

extern "C" {
    pub fn fmi2GetTypesPlatform() -> *const c_char;
    pub fn fmi2GetVersion() -> *const c_char;
    pub fn fmi2SetDebugLogging(
        c: Component,
        logging_on: c_int,
        n: usize,
        categories: *const *const c_char,
    ) -> c_int;
    pub fn fmi2Instantiate(
        name: *const c_char,
        fmu_type: c_int,
        guid: *const c_char,
        resources: *const c_char,
        functions: *const CallbackFunctions,
        visible: c_int,
        logging_on: c_int,
    ) -> Component;
    pub fn fmi2FreeInstance(c: Component);
    pub fn fmi2SetupExperiment(
        c: Component,
        tolerance_defined: c_int,
        tolerance: f64,
        start: f64,
        stop_defined: c_int,
        stop: f64,
    ) -> c_int;
    pub fn fmi2EnterInitializationMode(c: Component) -> c_int;
    pub fn fmi2ExitInitializationMode(c: Component) -> c_int;
    pub fn fmi2Terminate(c: Component) -> c_int;
    pub fn fmi2Reset(c: Component) -> c_int;
    pub fn fmi2GetReal(c: Component, vr: *const u32, n: usize, v: *mut f64) -> c_int;
    pub fn fmi2GetInteger(c: Component, vr: *const u32, n: usize, v: *mut c_int) -> c_int;
    pub fn fmi2GetBoolean(c: Component, vr: *const u32, n: usize, v: *mut c_int) -> c_int;
    pub fn fmi2GetString(c: Component, vr: *const u32, n: usize, v: *mut *const c_char) -> c_int;
    pub fn fmi2SetReal(c: Component, vr: *const u32, n: usize, v: *const f64) -> c_int;
    pub fn fmi2SetInteger(c: Component, vr: *const u32, n: usize, v: *const c_int) -> c_int;
    pub fn fmi2SetBoolean(c: Component, vr: *const u32, n: usize, v: *const c_int) -> c_int;
    pub fn fmi2SetString(c: Component, vr: *const u32, n: usize, v: *const *const c_char) -> c_int;
    pub fn fmi2GetFMUstate(c: Component, s: *mut FmuState) -> c_int;
    pub fn fmi2SetFMUstate(c: Component, s: FmuState) -> c_int;
    pub fn fmi2FreeFMUstate(c: Component, s: *mut FmuState) -> c_int;
    pub fn fmi2SerializedFMUstateSize(c: Component, s: FmuState, size: *mut usize) -> c_int;
    pub fn fmi2SerializeFMUstate(c: Component, s: FmuState, buf: *mut u8, size: usize) -> c_int;
    pub fn fmi2DeSerializeFMUstate(
        c: Component,
        buf: *const u8,
        size: usize,
        s: *mut FmuState,
    ) -> c_int;
    pub fn fmi2GetDirectionalDerivative(
        c: Component,
        unknowns: *const u32,
        n_unknown: usize,
        knowns: *const u32,
        n_known: usize,
        dv_known: *const f64,
        dv_unknown: *mut f64,
    ) -> c_int;
    // Model Exchange
    pub fn fmi2EnterEventMode(c: Component) -> c_int;
    pub fn fmi2NewDiscreteStates(c: Component, info: *mut EventInfo) -> c_int;
    pub fn fmi2EnterContinuousTimeMode(c: Component) -> c_int;
    pub fn fmi2CompletedIntegratorStep(
        c: Component,
        no_set_prior: c_int,
        enter_event_mode: *mut c_int,
        terminate: *mut c_int,
    ) -> c_int;
    pub fn fmi2SetTime(c: Component, t: f64) -> c_int;
    pub fn fmi2SetContinuousStates(c: Component, x: *const f64, n: usize) -> c_int;
    pub fn fmi2GetDerivatives(c: Component, dx: *mut f64, n: usize) -> c_int;
    pub fn fmi2GetEventIndicators(c: Component, z: *mut f64, n: usize) -> c_int;
    pub fn fmi2GetContinuousStates(c: Component, x: *mut f64, n: usize) -> c_int;
    pub fn fmi2GetNominalsOfContinuousStates(c: Component, x: *mut f64, n: usize) -> c_int;
    // Co-Simulation
    pub fn fmi2SetRealInputDerivatives(
        c: Component,
        vr: *const u32,
        n: usize,
        order: *const c_int,
        v: *const f64,
    ) -> c_int;
    pub fn fmi2GetRealOutputDerivatives(
        c: Component,
        vr: *const u32,
        n: usize,
        order: *const c_int,
        v: *mut f64,
    ) -> c_int;
    pub fn fmi2DoStep(c: Component, t: f64, h: f64, no_set_prior: c_int) -> c_int;
    pub fn fmi2CancelStep(c: Component) -> c_int;
    pub fn fmi2GetStatus(c: Component, kind: c_int, v: *mut c_int) -> c_int;
    pub fn fmi2GetRealStatus(c: Component, kind: c_int, v: *mut f64) -> c_int;
    pub fn fmi2GetIntegerStatus(c: Component, kind: c_int, v: *mut c_int) -> c_int;
    pub fn fmi2GetBooleanStatus(c: Component, kind: c_int, v: *mut c_int) -> c_int;
    pub fn fmi2GetStringStatus(c: Component, kind: c_int, v: *mut *const c_char) -> c_int;
}

/// What the logger saw for one instance.
#[derive(Default, Debug)]
pub struct LogRecord {
    pub messages: u64,
    pub errors: u64,
    /// Messages whose environment pointer was not this instance's.
    pub wrong_env: u64,
    /// Messages with a NULL or non-UTF-8 string.
    pub bad_strings: u64,
    pub last: String,
}

/// The `componentEnvironment` of an instance: a magic word and its log record.
pub struct Env {
    magic: u64,
    pub log: Mutex<LogRecord>,
    /// Keep messages (for tests that check wording); off in the fuzzer to stay fast.
    pub keep: bool,
    pub kept: Mutex<Vec<String>>,
}

const ENV_MAGIC: u64 = 0x454e_5649_524f_4e4d;

impl Env {
    pub fn new(keep: bool) -> Box<Env> {
        Box::new(Env {
            magic: ENV_MAGIC,
            log: Mutex::new(LogRecord::default()),
            keep,
            kept: Mutex::new(Vec::new()),
        })
    }

    pub fn errors(&self) -> u64 {
        self.log.lock().unwrap().errors
    }
}

extern "C" fn logger(
    env: *mut c_void,
    name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // A foreign thread must not unwind: nothing below panics except on a poisoned lock.
    if env.is_null() {
        return;
    }
    let env = unsafe { &*(env as *const Env) };
    if env.magic != ENV_MAGIC {
        return;
    }
    let ok = |p: *const c_char| !p.is_null() && unsafe { CStr::from_ptr(p) }.to_str().is_ok();
    let mut log = env.log.lock().unwrap();
    log.messages += 1;
    if status >= ERROR {
        log.errors += 1;
    }
    if !(ok(name) && ok(category) && ok(message)) {
        log.bad_strings += 1;
        return;
    }
    let m = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    log.last.clear();
    log.last.push_str(&m);
    if env.keep {
        env.kept.lock().unwrap().push(m.into_owned());
    }
}

/// A foreign environment pointer to detect loggers called with the wrong one.
extern "C" fn calloc_cb(n: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(n, size) }
}

extern "C" fn free_cb(p: *mut c_void) {
    unsafe { libc::free(p) }
}

/// Callback table pointing at `env`. Must outlive the instance (FMI lets the FMU keep the pointer).
pub fn callbacks(env: &Env) -> Box<CallbackFunctions> {
    Box::new(CallbackFunctions {
        logger: Some(logger),
        allocate_memory: Some(calloc_cb),
        free_memory: Some(free_cb),
        step_finished: None,
        component_environment: env as *const Env as *mut c_void,
    })
}

// ----------------------------------------------------------------------------- model description

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
    Enumeration,
}

#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: Ty,
    pub causality: String,
    pub variability: String,
    pub initial: String,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// For `der(x)` variables: the 1-based index of `x`.
    pub derivative: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_identifier: String,
    pub guid: String,
    pub vars: Vec<Var>,
    /// Number of continuous states (ModelStructure/Derivatives entries).
    pub n_states: usize,
    /// Value references of the states, in state order.
    pub state_vrs: Vec<u32>,
    pub by_name: HashMap<String, usize>,
    pub xml: String,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(tag[i..j].to_string())
}

impl ModelDescription {
    /// The model description the library generates (the same text fmu-build writes into the
    /// FMU and into `modelDescription/<id>.xml`, which the FMI layer's golden test compares).
    pub fn load(model_identifier: &str) -> Self {
        use motion_stage::model::System;
        let system = match model_identifier {
            "MotionStageAlpha" => System::Alpha,
            "MotionStageBeta" => System::Beta,
            other => panic!("unknown model {other}"),
        };
        let xml = motion_stage::instance::model_description::model_description_xml(system);
        let root = &xml[xml.find("<fmiModelDescription").expect("root element")..];
        let root_tag = &root[..root.find('>').unwrap()];
        let guid = attr(root_tag, "guid").expect("guid");
        let mut vars = Vec::new();
        for chunk in xml.split("<ScalarVariable").skip(1) {
            let end = chunk.find("</ScalarVariable>").unwrap_or(chunk.len());
            let sv = &chunk[..end];
            let head = &sv[..sv.find('>').unwrap()];
            let body = &sv[sv.find('>').unwrap()..];
            let (ty, child) = [
                ("<Real", Ty::Real),
                ("<Integer", Ty::Integer),
                ("<Boolean", Ty::Boolean),
                ("<Enumeration", Ty::Enumeration),
            ]
            .iter()
            .find_map(|(t, ty)| body.find(t).map(|i| (*ty, &body[i..])))
            .expect("type element");
            let child = &child[..child.find('>').unwrap()];
            let num = |s: Option<String>| {
                s.and_then(|v| match v.as_str() {
                    "true" => Some(1.0),
                    "false" => Some(0.0),
                    v => v.parse().ok(),
                })
            };
            vars.push(Var {
                name: attr(head, "name").unwrap(),
                vr: attr(head, "valueReference").unwrap().parse().unwrap(),
                ty,
                causality: attr(head, "causality").unwrap_or_else(|| "local".into()),
                variability: attr(head, "variability").unwrap_or_else(|| "continuous".into()),
                initial: attr(head, "initial").unwrap_or_default(),
                start: num(attr(child, "start")),
                min: num(attr(child, "min")),
                max: num(attr(child, "max")),
                derivative: attr(child, "derivative").and_then(|d| d.parse().ok()),
            });
        }
        let mut by_name = HashMap::new();
        for (i, v) in vars.iter().enumerate() {
            by_name.insert(v.name.clone(), i);
        }
        // State order = order of the der(x) variables in ModelStructure/Derivatives.
        let ms = &xml[xml.find("<Derivatives").expect("Derivatives")..];
        let ms = &ms[..ms.find("</Derivatives>").unwrap()];
        let mut state_vrs = Vec::new();
        for unk in ms.split("<Unknown").skip(1) {
            let idx: usize = attr(unk, "index").unwrap().parse().unwrap();
            let der = &vars[idx - 1];
            let x = &vars[der.derivative.expect("derivative attribute") - 1];
            state_vrs.push(x.vr);
        }
        Self {
            model_identifier: model_identifier.to_string(),
            guid,
            n_states: state_vrs.len(),
            state_vrs,
            vars,
            by_name,
            xml,
        }
    }

    pub fn var(&self, name: &str) -> &Var {
        &self.vars[*self
            .by_name
            .get(name)
            .unwrap_or_else(|| panic!("no variable {name}"))]
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    pub fn by_vr(&self, vr: u32, ty: Ty) -> Option<&Var> {
        self.vars.iter().find(|v| v.vr == vr && v.ty == ty)
    }
}

/// A live FMU instance with the environment and callbacks it points to.
pub struct Fmu {
    pub c: Component,
    pub env: Box<Env>,
    _cb: Box<CallbackFunctions>,
    pub fmu_type: c_int,
}

// The instance is used by one thread at a time (FMI 2.0 allows moving it between threads).
unsafe impl Send for Fmu {}

impl Fmu {
    /// The instance's FMU state, serialized (the state itself is freed again).
    pub fn serialized_state(&self) -> Vec<u8> {
        let mut s: FmuState = ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, OK);
        let mut n = 0;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) }, OK);
        let mut b = vec![0u8; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr(), n) },
            OK
        );
        assert_eq!(unsafe { fmi2FreeFMUstate(self.c, &mut s) }, OK);
        b
    }

    pub fn instantiate(md: &ModelDescription, fmu_type: c_int, name: &str, keep: bool) -> Fmu {
        Self::try_instantiate(md, fmu_type, name, keep).expect("fmi2Instantiate returned NULL")
    }

    pub fn try_instantiate(
        md: &ModelDescription,
        fmu_type: c_int,
        name: &str,
        keep: bool,
    ) -> Option<Fmu> {
        let env = Env::new(keep);
        let cb = callbacks(&env);
        let name = CString::new(name).unwrap();
        let guid = CString::new(md.guid.as_str()).unwrap();
        let res = CString::new(format!("file://{}/", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                res.as_ptr(),
                &*cb,
                0,
                0,
            )
        };
        if c.is_null() {
            return None;
        }
        Some(Fmu {
            c,
            env,
            _cb: cb,
            fmu_type,
        })
    }

    pub fn setup(&self, stop: Option<f64>) -> c_int {
        unsafe {
            fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                0.0,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn init(&self) {
        assert_eq!(self.setup(None), OK);
        assert_eq!(unsafe { fmi2EnterInitializationMode(self.c) }, OK);
        assert_eq!(unsafe { fmi2ExitInitializationMode(self.c) }, OK);
    }

    pub fn set_real(&self, vrs: &[u32], v: &[f64]) -> c_int {
        assert_eq!(vrs.len(), v.len());
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) }
    }
}
