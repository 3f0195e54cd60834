//! One model instance of either system, as safe Rust: values, FMI state, integrator. Every
//! method returns `Err(message)` for a rejected call and then leaves the instance unchanged;
//! [`super::Instance`] adds the state-machine checks and the logging.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::variables::{self, Causality, EnumType, Kind, Slot, Variability, Variable};
use super::{FmiState, FmuType};
use crate::analysis;
use crate::model::{Inputs, Options, Params, Stage, StageModel, System};
use crate::ode::OdeSystem;
use crate::solver::{Integrator, Method, Settings};

/// Default of the `rel_tol` parameter.
pub const DEFAULT_REL_TOL: f64 = 1e-6;

/// Relative tolerance on time comparisons (communication point, stop time).
const TIME_RTOL: f64 = 1e-9;

/// Most internal steps one fmi2DoStep may take; more end the call with fmi2Error and a message
/// naming this limit. It bounds the time of one call for any parameter values (docs/
/// RELIABILITY.md, section 8); the solver's own default (1e6) is for long runs of the Rust API.
pub const MAX_INTERNAL_STEPS_PER_DO_STEP: u64 = 100_000;

/// Everything that makes up the instance's state; cloned for `fmi2GetFMUstate` and serialized
/// for `fmi2SerializeFMUstate`.
#[derive(Clone, Serialize, Deserialize)]
pub struct Core<const N: usize> {
    pub fmu_type: FmuType,
    pub state: FmiState,
    pub stage: Stage<N>,
    /// Continuous state at `time`.
    pub x: SVector<f64, N>,
    pub time: f64,
    /// Input values as last set (CS: at `time`, with `slopes` for the next step).
    pub inputs: Inputs,
    /// First derivatives of the inputs for the next `fmi2DoStep` (reset to 0 after it).
    pub slopes: Inputs,
    pub method: Method,
    pub rel_tol: f64,
    /// `rel_tol` was set explicitly: it wins over the tolerance of fmi2SetupExperiment.
    pub rel_tol_set: bool,
    pub setup_tolerance: Option<f64>,
    pub max_step: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub integrator: Integrator<N>,
    /// Inputs or parameters changed since the last step: the integrator must restart.
    pub dirty: bool,
    /// `(lambda_max, linearly_stable)` for the current parameters, `None` when outdated.
    pub stability: Option<(f64, bool)>,
    /// Per option ([`variables::EnumType::ALL`]) and form (Enumeration, Integer): the
    /// non-default value last set through that form. It decides what a set through the other
    /// form means; it matters only before initialization (the options are fixed parameters),
    /// so it is not part of a serialized FMU state.
    #[serde(skip)]
    pub option_sets: [[Option<i32>; 2]; 2],
}

/// A rejected call: the message names the variable, the value and what is allowed.
pub type Rejected = String;

fn describe(v: &Variable) -> String {
    format!("variable {} (valueReference {})", v.name, v.vr)
}

impl<const N: usize> Core<N>
where
    Stage<N>: StageModel<N>,
{
    pub fn new(fmu_type: FmuType) -> Self {
        let stage = Stage::<N>::new(Params::default(), Options::default());
        let x = SVector::<f64, N>::zeros();
        let settings =
            Settings::with_nominals(Method::default(), DEFAULT_REL_TOL, &stage.state_nominals());
        Self {
            fmu_type,
            state: FmiState::Instantiated,
            stage,
            x,
            time: 0.0,
            inputs: Inputs::default(),
            slopes: Inputs::default(),
            method: Method::default(),
            rel_tol: DEFAULT_REL_TOL,
            rel_tol_set: false,
            setup_tolerance: None,
            max_step: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
            integrator: Integrator::new(settings, 0.0, x),
            dirty: true,
            stability: None,
            option_sets: [[None; 2]; 2],
        }
    }

    pub fn system(&self) -> System {
        <Stage<N> as StageModel<N>>::SYSTEM
    }

    fn lookup(&self, vr: u32) -> Result<&'static Variable, Rejected> {
        variables::find(self.system(), vr).ok_or_else(|| {
            format!(
                "unknown valueReference {vr} for MotionStage{}",
                capitalized(self.system())
            )
        })
    }

    fn kind_error(v: &Variable, wanted: &str) -> Rejected {
        let is = match v.kind {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::Enumeration(_) => "Enumeration (use fmi2Get/SetInteger)",
        };
        format!("{} is of type {is}, not {wanted}", describe(v))
    }

    // ----- values --------------------------------------------------------------------------

    /// The stability verdict, computed when outdated.
    fn stability(&mut self) -> (f64, bool) {
        if let Some(s) = self.stability {
            return s;
        }
        let s = match analysis::linear_stability(self.system(), &self.stage.params) {
            Ok(st) => (st.lambda_max, st.stable),
            Err(_) => (f64::NAN, false),
        };
        self.stability = Some(s);
        s
    }

    /// Recomputes lambda_max; a warning text when there is no slipping equilibrium.
    pub fn update_stability(&mut self) -> Option<String> {
        self.stability = None;
        match analysis::linear_stability(self.system(), &self.stage.params) {
            Ok(st) => {
                self.stability = Some((st.lambda_max, st.stable));
                None
            }
            Err(e) => {
                self.stability = Some((f64::NAN, false));
                Some(format!(
                    "linear stability analysis not available ({e}): lambda_max is undefined \
                     (fmi2GetReal refuses it), linearly_stable = false"
                ))
            }
        }
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Rejected> {
        let mut outputs = None;
        let mut derivs = None;
        for (k, &vr) in vrs.iter().enumerate() {
            // The states straight from the state vector (a non-finite one takes the general
            // path below, which refuses it with the message).
            if let Some(&x) = variables::state_index(self.system(), vr).and_then(|i| self.x.get(i))
            {
                if x.is_finite() {
                    out[k] = x;
                    continue;
                }
            }
            let v = self.lookup(vr)?;
            if v.kind != Kind::Real {
                return Err(Self::kind_error(v, "Real"));
            }
            out[k] = match v.slot {
                Slot::Param(id) => self.stage.params.value(id),
                Slot::RelTol => self.rel_tol,
                Slot::MaxStep => self.max_step,
                Slot::Input(i) => self.inputs.to_array()[i],
                Slot::State(s) => s.index(self.system()).map_or(f64::NAN, |i| self.x[i]),
                Slot::Derivative(s) => {
                    let f = *derivs.get_or_insert_with(|| self.stage.rhs(self.time, &self.x));
                    s.index(self.system()).map_or(f64::NAN, |i| f[i])
                }
                Slot::Output(o) => {
                    let y = *outputs.get_or_insert_with(|| self.stage.outputs(self.time, &self.x));
                    y.get(o)
                }
                Slot::LambdaMax => self.stability().0,
                _ => return Err(Self::kind_error(v, "Real")),
            };
            // Never OK with a non-finite value. lambda_max is undefined when no slipping
            // equilibrium exists (v_r = 0; a warning was logged at exitInitializationMode).
            if !out[k].is_finite() {
                return Err(if v.slot == Slot::LambdaMax {
                    format!(
                        "{} is undefined: no linear analysis at the slipping equilibrium for \
                         v_r = {} and the current parameters",
                        describe(v),
                        self.stage.params.v_r
                    )
                } else {
                    format!(
                        "{} = {} is not finite at t = {}",
                        describe(v),
                        out[k],
                        self.time
                    )
                });
            }
        }
        Ok(())
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Rejected> {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr)?;
            out[k] = match v.option_type() {
                Some(e) => self.option_value(e),
                None => return Err(Self::kind_error(v, "Integer")),
            };
        }
        Ok(())
    }

    /// The 1-based value of option `e`, as both its forms report it.
    fn option_value(&self, e: EnumType) -> i32 {
        match e {
            EnumType::ReferenceSource => {
                variables::reference_source_value(self.stage.options.reference_source)
            }
            EnumType::Solver => variables::method_value(self.method),
        }
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Rejected> {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr)?;
            out[k] = match v.slot {
                Slot::UseInternalController => self.stage.options.use_internal_controller,
                Slot::UseFeedforward => self.stage.options.use_feedforward,
                Slot::LinearlyStable => self.stability().1,
                _ => return Err(Self::kind_error(v, "Boolean")),
            } as i32;
        }
        Ok(())
    }

    /// Whether `v` may be set now (FMI 2.0 section 4.2.4 / 3.2.3). The sets masters make at
    /// every step (inputs, tunable parameters between steps) are decided inline.
    #[inline]
    fn check_settable(&self, v: &Variable) -> Result<(), Rejected> {
        use FmiState::*;
        let st = self.state;
        let allowed = match (v.causality, v.variability) {
            (Causality::Input, _) => matches!(
                st,
                StepComplete | EventMode | ContinuousTimeMode | Instantiated | InitializationMode
            ),
            (Causality::Parameter, Variability::Tunable) => match self.fmu_type {
                FmuType::CoSimulation => st == StepComplete,
                FmuType::ModelExchange => st == EventMode,
            },
            _ => false,
        };
        if allowed {
            Ok(())
        } else {
            self.check_settable_slow(v)
        }
    }

    #[cold]
    fn check_settable_slow(&self, v: &Variable) -> Result<(), Rejected> {
        use FmiState::*;
        let st = self.state;
        let before_init = matches!(st, Instantiated | InitializationMode);
        let ok = match (v.causality, v.variability) {
            (Causality::Parameter, Variability::Fixed) => before_init,
            (Causality::Parameter, Variability::Tunable) => {
                before_init
                    || match self.fmu_type {
                        FmuType::CoSimulation => st == StepComplete,
                        FmuType::ModelExchange => st == EventMode,
                    }
            }
            (Causality::Input, _) => {
                before_init || matches!(st, StepComplete | EventMode | ContinuousTimeMode)
            }
            (Causality::Output, _) if v.is_state() => before_init,
            _ => {
                return Err(format!(
                    "{} is {}: it cannot be set",
                    describe(v),
                    match v.causality {
                        Causality::CalculatedParameter => "a calculated parameter",
                        Causality::Local => "a state derivative",
                        _ => "a calculated output",
                    }
                ))
            }
        };
        if ok {
            return Ok(());
        }
        let allowed = match (v.causality, v.variability, self.fmu_type) {
            (Causality::Parameter, Variability::Fixed, _) => {
                "it is a fixed parameter, settable only before fmi2ExitInitializationMode"
            }
            (Causality::Parameter, _, FmuType::CoSimulation) => {
                "it is a tunable parameter, settable before fmi2ExitInitializationMode and \
                 between communication steps"
            }
            (Causality::Parameter, _, FmuType::ModelExchange) => {
                "it is a tunable parameter, settable before fmi2ExitInitializationMode and in \
                 Event Mode"
            }
            (Causality::Output, _, _) => {
                "it is a state, whose start value is settable only before \
                 fmi2ExitInitializationMode"
            }
            _ => "inputs are not settable in this state",
        };
        Err(format!(
            "{} cannot be set in state {:?}: {allowed}",
            describe(v),
            st
        ))
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Option<String>, Rejected> {
        if self.inputs_unchanged(vrs, values) {
            return Ok(None);
        }
        self.set_real_checked(vrs, values)
    }

    /// Whether every value is that of a settable Real input or tunable parameter, bit for bit,
    /// after initialization, where such a set changes nothing: the call of a master that sets
    /// every connected input before every step, answered without the general path's setup.
    #[inline]
    fn inputs_unchanged(&self, vrs: &[u32], values: &[f64]) -> bool {
        use FmiState::*;
        let now = self.inputs.to_array();
        matches!(self.state, StepComplete | EventMode | ContinuousTimeMode)
            && vrs.iter().zip(values).all(|(&vr, &value)| {
                let Some(v) = variables::find(self.system(), vr) else {
                    return false;
                };
                let current = match v.slot {
                    Slot::Input(i) => now[i],
                    Slot::Param(id) => self.stage.params.value(id),
                    _ => return false,
                };
                v.kind == Kind::Real
                    && current.to_bits() == value.to_bits()
                    && self.check_settable(v).is_ok()
            })
    }

    #[inline(never)]
    fn set_real_checked(
        &mut self,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<Option<String>, Rejected> {
        let before_init = matches!(
            self.state,
            FmiState::Instantiated | FmiState::InitializationMode
        );
        // Pass 1: check everything, so that a rejected call changes nothing. A parameter or
        // input set to the value it has (bit for bit: -0.0 is a change from 0.0, NaN is
        // refused) changes nothing and needs no further check: masters that set every
        // connected input before every step pay for the call only.
        // The parameters as this call would leave them, copied at the first changed one.
        let mut params: Option<Params> = None;
        let mut any_change = before_init;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.lookup(vr)?;
            if v.kind != Kind::Real {
                return Err(Self::kind_error(v, "Real"));
            }
            self.check_settable(v)?;
            if !value.is_finite() {
                return Err(format!(
                    "{} = {value}: allowed are finite values only",
                    describe(v)
                ));
            }
            match v.slot {
                Slot::Param(id)
                    if params
                        .as_ref()
                        .unwrap_or(&self.stage.params)
                        .value(id)
                        .to_bits()
                        != value.to_bits() =>
                {
                    id.check(value)?;
                    *params.get_or_insert(self.stage.params).value_mut(id) = value;
                    any_change = true;
                }
                Slot::Input(i) => {
                    any_change |= self.inputs.to_array()[i].to_bits() != value.to_bits();
                }
                Slot::RelTol => {
                    let (lo, hi) = (v.min().unwrap_or(0.0), v.max.unwrap_or(1.0));
                    if !(lo..=hi).contains(&value) {
                        return Err(format!(
                            "{} = {value}: allowed is {lo:e} <= rel_tol <= {hi}",
                            describe(v)
                        ));
                    }
                }
                Slot::MaxStep if value < 0.0 => {
                    return Err(format!(
                        "{} = {value}: allowed is max_step >= 0 (0: no limit)",
                        describe(v)
                    ));
                }
                _ => {}
            }
        }
        if !any_change {
            return Ok(None);
        }
        if let (Some(params), false) = (params, before_init) {
            params
                .validate()
                .map_err(|e| format!("rejected, the parameters would be invalid: {e}"))?;
        }
        // Pass 2: apply; values that did not change leave the integrator alone.
        let mut retuned = false;
        let mut changed = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(v) = variables::find(self.system(), vr) else {
                continue;
            };
            match v.slot {
                Slot::Param(id) if self.stage.params.value(id).to_bits() != value.to_bits() => {
                    *self.stage.params.value_mut(id) = value;
                    retuned = true;
                }
                Slot::RelTol => {
                    self.rel_tol = value;
                    self.rel_tol_set = true;
                }
                Slot::MaxStep => self.max_step = value,
                Slot::Input(i) => {
                    let mut a = self.inputs.to_array();
                    if a[i].to_bits() != value.to_bits() {
                        a[i] = value;
                        self.inputs = Inputs::from_array(a);
                        // The state stays continuous: the integrator keeps its step size
                        // controller (synced below, so the next step needs no `dirty`).
                        // Before initialization there is nothing to keep: exit rebuilds it.
                        if !matches!(
                            self.state,
                            FmiState::Instantiated | FmiState::InitializationMode
                        ) {
                            self.integrator.input_changed();
                        }
                        changed = true;
                    }
                }
                Slot::State(s) => {
                    if let Some(i) = s.index(self.system()) {
                        self.x[i] = value;
                    }
                }
                _ => {}
            }
        }
        if changed || retuned || before_init {
            self.sync_input_signal();
        }
        if retuned {
            self.dirty = true;
            if before_init {
                self.stability = None;
            } else {
                return Ok(self.update_stability());
            }
        }
        Ok(None)
    }

    /// Sets options through their Enumeration or Integer form. Both forms hold one value; a set
    /// of the default through one form does not undo a non-default value set through the other
    /// (tools that write every parameter write the untouched form's default), and two different
    /// non-default values through the two forms are refused.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Rejected> {
        // Pass 1: check everything and work out the new option values, so that a rejected
        // call changes nothing.
        let mut sets = self.option_sets;
        let mut chosen = EnumType::ALL.map(|e| self.option_value(e));
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.lookup(vr)?;
            let (Kind::Integer | Kind::Enumeration(_), Some(e)) = (v.kind, v.option_type()) else {
                return Err(Self::kind_error(v, "Integer"));
            };
            self.check_settable(v)?;
            let n = e.items().len() as i32;
            if !(1..=n).contains(&value) {
                return Err(format!(
                    "{} = {value}: allowed are {}",
                    describe(v),
                    e.mapping()
                ));
            }
            let (k, form) = (e.index(), usize::from(v.kind == Kind::Integer));
            let is_default = value == e.default_value();
            if let Some(held) = sets[k][1 - form].filter(|&h| h != value) {
                if is_default {
                    sets[k][form] = None;
                    continue;
                }
                let other = variables::of_system(self.system())
                    .find(|o| o.option_type() == Some(e) && o.kind != v.kind)
                    .map_or_else(String::new, describe);
                return Err(format!(
                    "{} = {value} conflicts with {other} = {held} set before: both are forms \
                     of one option ({}); set one of them, or both to the same value",
                    describe(v),
                    e.mapping()
                ));
            }
            sets[k][form] = (!is_default).then_some(value);
            chosen[k] = value;
        }
        // Pass 2: apply; an option set to the value it has changes nothing.
        // Every value was checked against the items above.
        let reference_source =
            variables::reference_source_of(chosen[EnumType::ReferenceSource.index()])
                .unwrap_or(self.stage.options.reference_source);
        let method = variables::method_of(chosen[EnumType::Solver.index()]).unwrap_or(self.method);
        self.option_sets = sets;
        if reference_source != self.stage.options.reference_source || method != self.method {
            self.stage.options.reference_source = reference_source;
            self.method = method;
            self.dirty = true;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Rejected> {
        for &vr in vrs {
            let v = self.lookup(vr)?;
            if v.kind != Kind::Boolean {
                return Err(Self::kind_error(v, "Boolean"));
            }
            self.check_settable(v)?;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(v) = variables::find(self.system(), vr) else {
                continue;
            };
            let flag = match v.slot {
                Slot::UseInternalController => &mut self.stage.options.use_internal_controller,
                Slot::UseFeedforward => &mut self.stage.options.use_feedforward,
                _ => continue,
            };
            // A set to the value it has changes nothing (the integrator continues).
            if *flag != (value != 0) {
                *flag = value != 0;
                self.dirty = true;
            }
        }
        Ok(())
    }

    /// Makes `stage.input` the signal of the current step: held values plus slopes from `time`.
    fn sync_input_signal(&mut self) {
        self.stage.input.t0 = self.time;
        self.stage.input.value = self.inputs;
        self.stage.input.slope = self.slopes;
    }

    // ----- life cycle ----------------------------------------------------------------------

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), Rejected> {
        if !start.is_finite() {
            return Err(format!("startTime = {start}: allowed is a finite time"));
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(format!("tolerance = {tol}: allowed is a finite value > 0"));
            }
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(format!(
                    "stopTime = {stop}: allowed is a finite time >= startTime ({start})"
                ));
            }
        }
        self.setup_tolerance = tolerance;
        self.time = start;
        self.last_successful_time = start;
        self.stop_time = stop;
        self.sync_input_signal();
        Ok(())
    }

    /// The relative tolerance in force: explicit `rel_tol`, else the experiment's, else default.
    pub fn effective_rtol(&self) -> f64 {
        match (self.rel_tol_set, self.setup_tolerance) {
            (false, Some(t)) => t.clamp(1e-12, 0.1),
            _ => self.rel_tol,
        }
    }

    /// The integrator settings fmi2ExitInitializationMode derives from the parameters (only
    /// fixed parameters enter them, so they hold until the next reset).
    pub fn integrator_settings(&self) -> Settings<N> {
        let mut settings = Settings::with_nominals(
            self.method,
            self.effective_rtol(),
            &self.stage.state_nominals(),
        );
        settings.max_step = if self.max_step > 0.0 {
            self.max_step
        } else {
            f64::INFINITY
        };
        settings.max_steps = MAX_INTERNAL_STEPS_PER_DO_STEP;
        settings
    }

    pub fn exit_initialization(&mut self) -> Result<Option<String>, Rejected> {
        self.stage
            .params
            .validate()
            .map_err(|e| format!("{e}; fix it before leaving Initialization Mode"))?;
        let warning = self.update_stability();
        let settings = self.integrator_settings();
        self.sync_input_signal();
        self.integrator = Integrator::new(settings, self.time, self.x);
        self.dirty = false;
        self.last_successful_time = self.time;
        self.state = match self.fmu_type {
            FmuType::CoSimulation => FmiState::StepComplete,
            FmuType::ModelExchange => FmiState::EventMode,
        };
        Ok(warning)
    }

    // ----- Co-Simulation -------------------------------------------------------------------

    /// One communication step to exactly `tc + h`. No allocation unless it fails.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Result<(), Rejected> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!(
                "communicationStepSize = {h}: allowed is a finite value > 0"
            ));
        }
        let tol = TIME_RTOL * self.time.abs().max(h);
        if !tc.is_finite() || (tc - self.time).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint = {tc} does not match the FMU's time {} \
                 (allowed difference {tol:e})",
                self.time
            ));
        }
        // The step ends on the importer's clock, `tc + h`: summing step sizes here would drift
        // from it (1e-12 relative after 1e5 steps of 1 ms). `tc` equals the FMU's time within
        // the tolerance, so a restored state fed the same `tc` continues identically.
        let t_end = tc + h;
        if t_end <= self.time {
            return Err(format!(
                "communicationStepSize = {h} is below the time resolution at t = {}",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t_end > stop + TIME_RTOL * stop.abs().max(h) {
                return Err(format!(
                    "step to t = {t_end} ends past stopTime = {stop} set in fmi2SetupExperiment"
                ));
            }
        }
        if self.dirty {
            self.sync_input_signal();
            self.integrator.invalidate();
            self.dirty = false;
        }
        if let Err(e) = self.integrator.integrate_to(&self.stage, t_end) {
            self.state = FmiState::Error;
            return Err(format!(
                "integration from t = {} to {t_end} failed: {e}; outputs stay at the last \
                 successful time {}",
                self.time, self.last_successful_time
            ));
        }
        let x = self.integrator.state();
        if !x.iter().all(|v| v.is_finite()) {
            self.state = FmiState::Error;
            return Err(format!(
                "non-finite state at t = {t_end}; outputs stay at the last successful time {}",
                self.last_successful_time
            ));
        }
        self.x = x;
        // Interpolated inputs continue to the communication point, then are held.
        if self.slopes != Inputs::default() {
            self.inputs = self.stage.input.at(t_end);
            self.slopes = Inputs::default();
            self.dirty = true;
        }
        self.time = t_end;
        self.last_successful_time = t_end;
        self.stage.input.t0 = t_end;
        self.stage.input.value = self.inputs;
        Ok(())
    }

    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Rejected> {
        for k in 0..vrs.len() {
            let v = self.lookup(vrs[k])?;
            if v.causality != Causality::Input {
                return Err(format!("{} is not an input", describe(v)));
            }
            if orders[k] != 1 {
                return Err(format!(
                    "order {} for {}: allowed is 1 (first derivative only)",
                    orders[k],
                    describe(v)
                ));
            }
            if !values[k].is_finite() {
                return Err(format!(
                    "derivative of {} = {}: allowed are finite values only",
                    describe(v),
                    values[k]
                ));
            }
        }
        let mut a = self.slopes.to_array();
        for k in 0..vrs.len() {
            if let Some(Variable {
                slot: Slot::Input(i),
                ..
            }) = variables::find(self.system(), vrs[k])
            {
                a[*i] = values[k];
            }
        }
        self.slopes = Inputs::from_array(a);
        self.dirty = true;
        self.sync_input_signal();
        Ok(())
    }

    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Result<(), Rejected> {
        let f = self.stage.rhs(self.time, &self.x);
        let dy = self.stage.output_derivatives(self.time, &self.x);
        for k in 0..vrs.len() {
            let v = self.lookup(vrs[k])?;
            if v.causality != Causality::Output {
                return Err(format!("{} is not an output", describe(v)));
            }
            if orders[k] != 1 {
                return Err(format!(
                    "order {} for {}: allowed is 1 (maxOutputDerivativeOrder)",
                    orders[k],
                    describe(v)
                ));
            }
            out[k] = match v.slot {
                Slot::State(s) => s.index(self.system()).map_or(f64::NAN, |i| f[i]),
                Slot::Output(o) => dy[o.index()],
                _ => f64::NAN,
            };
            if !out[k].is_finite() {
                return Err(format!(
                    "derivative of {} = {} is not finite at t = {}",
                    describe(v),
                    out[k],
                    self.time
                ));
            }
        }
        Ok(())
    }

    // ----- Model Exchange ------------------------------------------------------------------

    pub fn set_time(&mut self, t: f64) -> Result<(), Rejected> {
        if !t.is_finite() {
            return Err(format!("time = {t}: allowed is a finite time"));
        }
        self.time = t;
        self.sync_input_signal();
        Ok(())
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Rejected> {
        self.check_len("nx", x.len())?;
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "state {} = {v}: allowed are finite values only",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i]
            ));
        }
        self.x.as_mut_slice().copy_from_slice(x);
        Ok(())
    }

    fn check_len(&self, what: &str, n: usize) -> Result<(), Rejected> {
        if n == N {
            Ok(())
        } else {
            Err(format!(
                "{what} = {n}: this model has {N} continuous states"
            ))
        }
    }

    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        if let Some((i, v)) = self.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "state {} = {v} is not finite at t = {}",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i],
                self.time
            ));
        }
        out.copy_from_slice(self.x.as_slice());
        Ok(())
    }

    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        let f = self.stage.rhs(self.time, &self.x);
        out.copy_from_slice(f.as_slice());
        if out.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(format!("non-finite derivative at t = {}", self.time))
        }
    }

    pub fn get_nominals(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        let nominals = self.stage.state_nominals();
        if let Some((i, v)) = nominals
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(format!(
                "nominal of state {} = {v} is not a finite value > 0",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i]
            ));
        }
        out.copy_from_slice(nominals.as_slice());
        Ok(())
    }

    // ----- directional derivatives ---------------------------------------------------------

    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), Rejected> {
        if let Some(d) = dv_known.iter().find(|d| !d.is_finite()) {
            return Err(format!("dvKnown = {d}: allowed are finite values"));
        }
        let sys = self.system();
        let mut seed_x = SVector::<f64, N>::zeros();
        let mut seed_u = SVector::<f64, 4>::zeros();
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.lookup(vr)?;
            match v.slot {
                Slot::State(s) => seed_x[s.index(sys).unwrap_or(0)] += dv,
                Slot::Input(i) => seed_u[i] += dv,
                _ => {
                    return Err(format!(
                        "{} as a known: allowed are states and inputs",
                        describe(v)
                    ))
                }
            }
        }
        let dx =
            self.stage.jacobian(self.time, &self.x) * seed_x + self.stage.input_jacobian() * seed_u;
        let s = self.stage.output_jacobian(&self.x);
        let seed_ref = self.stage.reference_input_jacobian() * seed_u;
        let dy = s.dx * seed_x + s.dref * seed_ref;
        for (k, &vr) in unknowns.iter().enumerate() {
            let v = self.lookup(vr)?;
            dv_unknown[k] = match v.slot {
                Slot::Derivative(st) => dx[st.index(sys).unwrap_or(0)],
                Slot::State(st) => seed_x[st.index(sys).unwrap_or(0)],
                Slot::Output(o) => dy[o.index()],
                _ => {
                    return Err(format!(
                        "{} as an unknown: allowed are state derivatives and outputs",
                        describe(v)
                    ))
                }
            };
        }
        if let Some(d) = dv_unknown.iter().find(|d| !d.is_finite()) {
            return Err(format!(
                "directional derivative {d} is not finite at t = {}",
                self.time
            ));
        }
        Ok(())
    }
}

pub fn capitalized(s: System) -> &'static str {
    match s {
        System::Alpha => "Alpha",
        System::Beta => "Beta",
    }
}
