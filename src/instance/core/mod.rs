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

mod cosim;
pub use cosim::Quick;
mod me;
mod values;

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
}

pub fn capitalized(s: System) -> &'static str {
    match s {
        System::Alpha => "Alpha",
        System::Beta => "Beta",
    }
}
