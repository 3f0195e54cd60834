//! The one table of FMU variables. It drives `fmi2Get*`/`fmi2Set*` at run time (through typed
//! [`Slot`]s), the generated `modelDescription/*.xml`, the documentation page and the README's
//! variable table; value references are explicit constants, never derived from order. The rows
//! of the real parameters take name, unit, range, tunability, system and description from the
//! parameter table [`crate::model::PARAMS`].
//!
//! Start values are not written here: the XML reads them from a freshly instantiated model, so
//! the defaults live only in [`crate::model::PARAMS`], [`crate::model::Options`] and the
//! instance.

use crate::model::params::{TUNABLES, TUNABLE_COUNT};
use crate::model::{Bound, InputVar, ParamId, ReferenceSource, System};
use crate::solver::Method;

/// The reference sources in the order of the `ReferenceSource` enumeration (1-based there).
pub const REFERENCE_SOURCES: [ReferenceSource; 2] =
    [ReferenceSource::InternalRamp, ReferenceSource::External];

/// Base type of a variable as FMI 2.0 names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    /// An enumeration with its `TypeDefinitions` entry (accessed through `fmi2Get/SetInteger`).
    Enumeration(EnumType),
}

/// The enumerations of `TypeDefinitions`; items are numbered from 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnumType {
    ReferenceSource,
    /// Items are [`Method::ALL`] named by [`Method::name`], so a renamed method changes the
    /// XML (and with it the GUID).
    Solver,
}

impl EnumType {
    pub const ALL: [EnumType; 2] = [EnumType::ReferenceSource, EnumType::Solver];

    pub fn type_name(self) -> &'static str {
        match self {
            EnumType::ReferenceSource => "ReferenceSource",
            EnumType::Solver => "SolverMethod",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            EnumType::ReferenceSource => "where the reference trajectory comes from",
            EnumType::Solver => "internal integrator used in Co-Simulation",
        }
    }

    /// `(name, description)` per item, in value order 1, 2, ...
    pub fn items(self) -> Vec<(&'static str, &'static str)> {
        match self {
            EnumType::ReferenceSource => REFERENCE_SOURCES
                .iter()
                .map(|r| match r {
                    ReferenceSource::InternalRamp => ("internal_ramp", "r = v_r t"),
                    ReferenceSource::External => ("external", "r, r_dot, r_ddot from the inputs"),
                })
                .collect(),
            EnumType::Solver => Method::ALL
                .iter()
                .map(|m| (m.name(), m.description()))
                .collect(),
        }
    }

    /// Position in [`EnumType::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The value of a freshly instantiated model (1-based item number).
    pub fn default_value(self) -> i32 {
        match self {
            EnumType::ReferenceSource => {
                reference_source_value(crate::model::Options::default().reference_source)
            }
            EnumType::Solver => method_value(Method::default()),
        }
    }

    /// `"1 = a, 2 = b, ..."`: the value mapping as the XML, the documentation and the error
    /// messages state it.
    pub fn mapping(self) -> String {
        self.items()
            .iter()
            .enumerate()
            .map(|(i, (name, _))| format!("{} = {name}", i + 1))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// 1-based value of `r` in the `ReferenceSource` enumeration and its Integer form.
pub fn reference_source_value(r: ReferenceSource) -> i32 {
    REFERENCE_SOURCES
        .iter()
        .position(|&a| a == r)
        .map_or(1, |i| i as i32 + 1)
}

/// The reference source with 1-based value `value`, if there is one.
pub fn reference_source_of(value: i32) -> Option<ReferenceSource> {
    let i = usize::try_from(value).ok()?.checked_sub(1)?;
    REFERENCE_SOURCES.get(i).copied()
}

/// The method with 1-based value `value`, if there is one.
pub fn method_of(value: i32) -> Option<Method> {
    let i = usize::try_from(value).ok()?.checked_sub(1)?;
    Method::ALL.get(i).copied()
}

/// 1-based value of `m` in the `SolverMethod` enumeration and its Integer form.
pub fn method_value(m: Method) -> i32 {
    Method::ALL
        .iter()
        .position(|&a| a == m)
        .map_or(1, |i| i as i32 + 1)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

impl Causality {
    /// As FMI 2.0 writes it.
    pub const fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    /// As FMI 2.0 writes it.
    pub const fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// As FMI 2.0 writes it.
    pub const fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

pub use crate::model::{OutputVar, StateVar};

/// Where a variable's value lives in the instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// A real parameter of [`crate::model::Params`].
    Param(ParamId),
    RelTol,
    MaxStep,
    ReferenceSource,
    Solver,
    UseInternalController,
    UseFeedforward,
    /// An input of [`crate::model::Inputs`].
    Input(InputVar),
    State(StateVar),
    Derivative(StateVar),
    Output(OutputVar),
    LambdaMax,
    LinearlyStable,
}

/// One scalar variable of the FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    /// Upper bound for the XML; lower bounds of real parameters come from
    /// [`crate::model::PARAMS`] (see [`Variable::min`]).
    pub max: Option<f64>,
    pub min_override: Option<f64>,
    pub description: &'static str,
    /// Only System beta has it (bearing, isolator).
    pub beta_only: bool,
    pub slot: Slot,
}

impl Variable {
    pub const fn in_system(&self, system: System) -> bool {
        !self.beta_only || matches!(system, System::Beta)
    }

    /// Whether the XML gives a start value (FMI 2.0: exact/approx variables and inputs).
    pub fn has_start(&self) -> bool {
        self.causality == Causality::Input || self.initial == Some(Initial::Exact)
    }

    /// Lower bound for the XML: `0` for parameters that must be `> 0` or `>= 0` (strictness is
    /// checked at run time by [`crate::model::Params::validate`]).
    pub fn min(&self) -> Option<f64> {
        if self.min_override.is_some() {
            return self.min_override;
        }
        match self.slot {
            Slot::Param(id) => match id.spec().bound {
                Bound::Positive | Bound::NonNegative => Some(0.0),
                Bound::Any => None,
            },
            _ => None,
        }
    }

    pub fn is_state(&self) -> bool {
        matches!(self.slot, Slot::State(_))
    }

    /// The enumerated option this variable holds, in its Enumeration or its Integer form (both
    /// forms share the slot, so they always read the same value).
    pub fn option_type(&self) -> Option<EnumType> {
        match self.slot {
            Slot::ReferenceSource => Some(EnumType::ReferenceSource),
            Slot::Solver => Some(EnumType::Solver),
            _ => None,
        }
    }

    /// The description with, for the Integer form of an option, its value mapping.
    pub fn full_description(&self) -> std::borrow::Cow<'static, str> {
        match (self.kind, self.option_type()) {
            (Kind::Integer, Some(e)) => format!("{}: {}", self.description, e.mapping()).into(),
            _ => self.description.into(),
        }
    }
}

const BASE: Variable = Variable {
    name: "",
    vr: 0,
    kind: Kind::Real,
    causality: Causality::Parameter,
    variability: Variability::Fixed,
    initial: Some(Initial::Exact),
    unit: None,
    display_unit: None,
    max: None,
    min_override: None,
    description: "",
    beta_only: false,
    slot: Slot::Param(ParamId::MT),
};

/// The variable of a real parameter: all of it comes from the parameter table
/// [`crate::model::PARAMS`].
const fn param(id: ParamId) -> Variable {
    let s = id.spec();
    Variable {
        name: s.name,
        vr: s.vr,
        variability: if s.tunable {
            Variability::Tunable
        } else {
            Variability::Fixed
        },
        unit: Some(s.unit),
        display_unit: s.display_unit,
        description: s.description,
        beta_only: s.beta_only,
        slot: Slot::Param(id),
        ..BASE
    }
}

const fn input(
    input: InputVar,
    vr: u32,
    unit: &'static str,
    display: Option<&'static str>,
    description: &'static str,
) -> Variable {
    Variable {
        name: input.name(),
        vr,
        causality: Causality::Input,
        variability: Variability::Continuous,
        initial: None,
        unit: Some(unit),
        display_unit: display,
        description,
        slot: Slot::Input(input),
        ..BASE
    }
}

const fn state(
    name: &'static str,
    vr: u32,
    s: StateVar,
    unit: &'static str,
    display: Option<&'static str>,
    beta_only: bool,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Exact),
        unit: Some(unit),
        display_unit: display,
        description,
        beta_only,
        slot: Slot::State(s),
        ..BASE
    }
}

const fn derivative(
    name: &'static str,
    vr: u32,
    s: StateVar,
    unit: &'static str,
    beta_only: bool,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Local,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        unit: Some(unit),
        description,
        beta_only,
        slot: Slot::Derivative(s),
        ..BASE
    }
}

const fn output(
    name: &'static str,
    vr: u32,
    o: OutputVar,
    unit: &'static str,
    display: Option<&'static str>,
    beta_only: bool,
    description: &'static str,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        unit: Some(unit),
        display_unit: display,
        description,
        beta_only,
        slot: Slot::Output(o),
        ..BASE
    }
}

// Value references. Stable: importers and scripts may store them. Those of the parameters are
// in the parameter table.
pub const VR_M_T: u32 = ParamId::MT.vr();
pub const VR_M_B: u32 = ParamId::MB.vr();
pub const VR_F_S: u32 = ParamId::FS.vr();
pub const VR_F_C: u32 = ParamId::FC.vr();
pub const VR_V_S: u32 = ParamId::VS.vr();
pub const VR_SIGMA_0: u32 = ParamId::Sigma0.vr();
pub const VR_SIGMA_1: u32 = ParamId::Sigma1.vr();
pub const VR_SIGMA_2: u32 = ParamId::Sigma2.vr();
pub const VR_K_FI: u32 = ParamId::KFi.vr();
pub const VR_C_FI: u32 = ParamId::CFi.vr();
pub const VR_K_P: u32 = ParamId::KP.vr();
pub const VR_K_I: u32 = ParamId::KI.vr();
pub const VR_K_D: u32 = ParamId::KD.vr();
pub const VR_V_R: u32 = ParamId::VR.vr();
pub const VR_REFERENCE_SOURCE: u32 = 15;
pub const VR_USE_INTERNAL_CONTROLLER: u32 = 16;
pub const VR_USE_FEEDFORWARD: u32 = 17;
pub const VR_SOLVER: u32 = 18;
pub const VR_REL_TOL: u32 = 19;
pub const VR_MAX_STEP: u32 = 20;
pub const VR_R: u32 = 21;
pub const VR_R_DOT: u32 = 22;
pub const VR_R_DDOT: u32 = 23;
pub const VR_F_EXT: u32 = 24;
pub const VR_REFERENCE_SOURCE_INT: u32 = 25;
pub const VR_SOLVER_INT: u32 = 26;
pub const VR_Q_T: u32 = 31;
pub const VR_V_T: u32 = 32;
pub const VR_Q_B: u32 = 33;
pub const VR_V_B: u32 = 34;
pub const VR_Z: u32 = 35;
pub const VR_E_INT: u32 = 36;
pub const VR_DER_Q_T: u32 = 41;
pub const VR_DER_V_T: u32 = 42;
pub const VR_DER_Q_B: u32 = 43;
pub const VR_DER_V_B: u32 = 44;
pub const VR_DER_Z: u32 = 45;
pub const VR_DER_E_INT: u32 = 46;
pub const VR_R_REF: u32 = 51;
pub const VR_E: u32 = 52;
pub const VR_E_DOT: u32 = 53;
pub const VR_E_B: u32 = 54;
pub const VR_F_FRICTION: u32 = 55;
pub const VR_F_FI: u32 = 56;
pub const VR_F_CONTROL: u32 = 57;
pub const VR_LAMBDA_MAX: u32 = 61;
pub const VR_LINEARLY_STABLE: u32 = 62;

/// Every variable of both systems, in the order of the XML's `ModelVariables`. The states and
/// their derivatives are listed in the order of the state vector of both systems (alpha's is
/// beta's without `q_b`, `v_b`), so that `ModelStructure/Derivatives` ascends: importers such as
/// FMI++ take the state vector to be the states in the order of the variables.
pub static VARIABLES: [Variable; ParamId::COUNT + OTHER_VARIABLES.len()] = {
    let mut t = [BASE; ParamId::COUNT + OTHER_VARIABLES.len()];
    let mut i = 0;
    while i < ParamId::COUNT {
        t[i] = param(ParamId::ALL[i]);
        i += 1;
    }
    let mut j = 0;
    while j < OTHER_VARIABLES.len() {
        t[i + j] = OTHER_VARIABLES[j];
        j += 1;
    }
    t
};

/// The variables that are not real parameters, in the order of `ModelVariables` after the
/// parameters.
const OTHER_VARIABLES: [Variable; 33] = [
    Variable {
        name: "reference_source",
        vr: VR_REFERENCE_SOURCE,
        kind: Kind::Enumeration(EnumType::ReferenceSource),
        description: "internal_ramp: r = v_r t; external: inputs r, r_dot, r_ddot",
        slot: Slot::ReferenceSource,
        ..BASE
    },
    Variable {
        name: "reference_source_int",
        vr: VR_REFERENCE_SOURCE_INT,
        kind: Kind::Integer,
        description: "reference_source as an Integer, for importers without enumerations \
                      (the same value; a non-default value set through either form wins over \
                      the default set through the other)",
        slot: Slot::ReferenceSource,
        ..BASE
    },
    Variable {
        name: "use_internal_controller",
        vr: VR_USE_INTERNAL_CONTROLLER,
        kind: Kind::Boolean,
        description: "false: plant only, F_ext is the whole actuator force",
        slot: Slot::UseInternalController,
        ..BASE
    },
    Variable {
        name: "use_feedforward",
        vr: VR_USE_FEEDFORWARD,
        kind: Kind::Boolean,
        description: "adds the feedforward force (m_t + m_b) r_ddot",
        slot: Slot::UseFeedforward,
        ..BASE
    },
    Variable {
        name: "solver",
        vr: VR_SOLVER,
        kind: Kind::Enumeration(EnumType::Solver),
        description: "internal integrator (Co-Simulation)",
        slot: Slot::Solver,
        ..BASE
    },
    Variable {
        name: "solver_int",
        vr: VR_SOLVER_INT,
        kind: Kind::Integer,
        description: "solver as an Integer, for importers without enumerations (the same \
                      value; a non-default value set through either form wins over the default \
                      set through the other)",
        slot: Slot::Solver,
        ..BASE
    },
    Variable {
        name: "rel_tol",
        vr: VR_REL_TOL,
        min_override: Some(1e-12),
        max: Some(0.1),
        description: "relative tolerance of the internal integrator (Co-Simulation); \
                      absolute tolerance = rel_tol * nominal",
        slot: Slot::RelTol,
        ..BASE
    },
    Variable {
        name: "max_step",
        vr: VR_MAX_STEP,
        unit: Some("s"),
        min_override: Some(0.0),
        description: "largest internal step of the integrator (Co-Simulation); 0: no limit",
        slot: Slot::MaxStep,
        ..BASE
    },
    input(
        InputVar::R,
        VR_R,
        "m",
        Some("mm"),
        "external reference position",
    ),
    input(
        InputVar::RDot,
        VR_R_DOT,
        "m/s",
        Some("mm/s"),
        "external reference velocity",
    ),
    input(
        InputVar::RDdot,
        VR_R_DDOT,
        "m/s2",
        None,
        "external reference acceleration",
    ),
    input(
        InputVar::FExt,
        VR_F_EXT,
        "N",
        None,
        "external force on the table",
    ),
    state(
        "q_t",
        VR_Q_T,
        StateVar::Qt,
        "m",
        Some("mm"),
        false,
        "table position",
    ),
    state(
        "q_b",
        VR_Q_B,
        StateVar::Qb,
        "m",
        Some("mm"),
        true,
        "bearing position",
    ),
    state(
        "v_t",
        VR_V_T,
        StateVar::Vt,
        "m/s",
        Some("mm/s"),
        false,
        "table velocity",
    ),
    state(
        "v_b",
        VR_V_B,
        StateVar::Vb,
        "m/s",
        Some("mm/s"),
        true,
        "bearing velocity",
    ),
    state(
        "z",
        VR_Z,
        StateVar::Z,
        "m",
        Some("um"),
        false,
        "LuGre bristle deflection",
    ),
    state(
        "e_int",
        VR_E_INT,
        StateVar::Eint,
        "m.s",
        None,
        false,
        "integral of the tracking error q_t - r",
    ),
    derivative(
        "der(q_t)",
        VR_DER_Q_T,
        StateVar::Qt,
        "m/s",
        false,
        "derivative of q_t",
    ),
    derivative(
        "der(q_b)",
        VR_DER_Q_B,
        StateVar::Qb,
        "m/s",
        true,
        "derivative of q_b",
    ),
    derivative(
        "der(v_t)",
        VR_DER_V_T,
        StateVar::Vt,
        "m/s2",
        false,
        "derivative of v_t",
    ),
    derivative(
        "der(v_b)",
        VR_DER_V_B,
        StateVar::Vb,
        "m/s2",
        true,
        "derivative of v_b",
    ),
    derivative(
        "der(z)",
        VR_DER_Z,
        StateVar::Z,
        "m/s",
        false,
        "derivative of z",
    ),
    derivative(
        "der(e_int)",
        VR_DER_E_INT,
        StateVar::Eint,
        "m",
        false,
        "derivative of e_int",
    ),
    output(
        "r_ref",
        VR_R_REF,
        OutputVar::RRef,
        "m",
        Some("mm"),
        false,
        "reference in use",
    ),
    output(
        "e",
        VR_E,
        OutputVar::E,
        "m",
        Some("um"),
        false,
        "tracking error q_t - r",
    ),
    output(
        "e_dot",
        VR_E_DOT,
        OutputVar::EDot,
        "m/s",
        Some("mm/s"),
        false,
        "velocity error v_t - r_dot",
    ),
    output(
        "e_b",
        VR_E_B,
        OutputVar::EB,
        "m",
        Some("um"),
        true,
        "bearing tracking error q_b - r",
    ),
    output(
        "F_friction",
        VR_F_FRICTION,
        OutputVar::FFriction,
        "N",
        None,
        false,
        "LuGre friction force on the sliding body",
    ),
    output(
        "F_FI",
        VR_F_FI,
        OutputVar::FFi,
        "N",
        None,
        true,
        "isolator force on the table",
    ),
    output(
        "F_control",
        VR_F_CONTROL,
        OutputVar::FControl,
        "N",
        None,
        false,
        "force of the internal controller (PID + feedforward)",
    ),
    Variable {
        name: "lambda_max",
        vr: VR_LAMBDA_MAX,
        causality: Causality::CalculatedParameter,
        variability: Variability::Tunable,
        initial: Some(Initial::Calculated),
        unit: Some("1/s"),
        description: "largest real part of the eigenvalues at the slipping equilibrium \
                      (v_r, current gains); NaN when v_r = 0 (no slipping equilibrium)",
        slot: Slot::LambdaMax,
        ..BASE
    },
    Variable {
        name: "linearly_stable",
        vr: VR_LINEARLY_STABLE,
        kind: Kind::Boolean,
        causality: Causality::CalculatedParameter,
        variability: Variability::Tunable,
        initial: Some(Initial::Calculated),
        description: "lambda_max < 0",
        slot: Slot::LinearlyStable,
        ..BASE
    },
];

pub const LOOKUP_LEN: usize = 64;

/// `vr -> position in VARIABLES` (255: none), built at compile time.
static LOOKUP: [u8; LOOKUP_LEN] = {
    let mut t = [u8::MAX; LOOKUP_LEN];
    let mut i = 0;
    while i < VARIABLES.len() {
        let vr = VARIABLES[i].vr as usize;
        assert!(
            vr < LOOKUP_LEN && t[vr] == u8::MAX,
            "value references must be unique"
        );
        t[vr] = i as u8;
        i += 1;
    }
    t
};

/// What a Real value reference is to a read, in one byte: a state (its index in the state
/// vector), an output computed from the state, or neither (the general lookup answers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadTarget(u8);

impl ReadTarget {
    pub const NONE: Self = Self(u8::MAX);
    /// The bit that marks an output; the rest is its [`OutputVar::index`].
    const OUTPUT: u8 = 0x80;

    const fn state(i: usize) -> Self {
        assert!(i < Self::OUTPUT as usize);
        Self(i as u8)
    }

    const fn output(o: OutputVar) -> Self {
        Self(Self::OUTPUT | o.index() as u8)
    }

    /// The index in the state vector, if a state.
    #[inline]
    pub fn state_index(self) -> Option<usize> {
        (self.0 < Self::OUTPUT).then_some(self.0 as usize)
    }

    /// A state's index, and for anything else a number past the end of every state vector:
    /// `x.get(slot())` is the state or `None` with a single comparison.
    #[inline]
    pub fn slot(self) -> usize {
        self.0 as usize
    }

    /// The output, if one.
    #[inline]
    pub fn output_var(self) -> Option<OutputVar> {
        match self.0 {
            u8::MAX => None,
            b if b & Self::OUTPUT != 0 => OutputVar::ALL.get((b & !Self::OUTPUT) as usize).copied(),
            _ => None,
        }
    }
}

/// `vr -> ReadTarget` for alpha (`[0]`) and beta (`[1]`), built at compile time: `fmi2GetReal`
/// of the states and outputs, which importers call after every step, reads them without the
/// general lookup.
static READ_TARGETS: [[ReadTarget; LOOKUP_LEN]; 2] = {
    let mut t = [[ReadTarget::NONE; LOOKUP_LEN]; 2];
    let mut i = 0;
    while i < VARIABLES.len() {
        let v = &VARIABLES[i];
        let mut k = 0;
        while k < 2 {
            let system = if k == 0 { System::Alpha } else { System::Beta };
            if v.in_system(system) && matches!(v.kind, Kind::Real) {
                t[k][v.vr as usize] = match v.slot {
                    Slot::State(s) => match s.index(system) {
                        Some(j) => ReadTarget::state(j),
                        None => ReadTarget::NONE,
                    },
                    Slot::Output(o) => ReadTarget::output(o),
                    _ => ReadTarget::NONE,
                };
            }
            k += 1;
        }
        i += 1;
    }
    t
};

/// How many Reals a set after initialization may write: the inputs, then the tunable
/// parameters ([`TUNABLES`]). Their current values, in this order, are the core's
/// `settable_values`.
pub const SETTABLE: usize = InputVar::ALL.len() + TUNABLE_COUNT;

/// `vr -> slot` in the order of [`SETTABLE`], built at compile time: `[0]` where only the inputs
/// may be set (ME continuous-time mode, for one), `[1]` where the tunable parameters may be
/// set too; in each, alpha (`[0]`) and beta (`[1]`). `u8::MAX` for every other Real (fixed
/// parameters, outputs, unknown references). The test for an unchanged set (a master that sets
/// every connected input before every step) reads one entry and one value per set value.
static SET_SLOTS: [[[u8; LOOKUP_LEN]; 2]; 2] = {
    let mut all = [[u8::MAX; LOOKUP_LEN]; 2];
    let mut i = 0;
    while i < VARIABLES.len() {
        let v = &VARIABLES[i];
        let slot = match (v.kind, v.causality, v.variability, v.slot) {
            (Kind::Real, Causality::Input, _, Slot::Input(u)) => u.index(),
            (Kind::Real, Causality::Parameter, Variability::Tunable, Slot::Param(id)) => {
                InputVar::ALL.len() + tunable_position(id)
            }
            _ => u8::MAX as usize,
        };
        if v.in_system(System::Alpha) {
            all[0][v.vr as usize] = slot as u8;
        }
        all[1][v.vr as usize] = slot as u8;
        i += 1;
    }
    // Inputs only: the same without the tunable parameters' slots.
    let mut inputs = all;
    let mut k = 0;
    while k < 2 * LOOKUP_LEN {
        let s = &mut inputs[k / LOOKUP_LEN][k % LOOKUP_LEN];
        if *s != u8::MAX && *s as usize >= InputVar::ALL.len() {
            *s = u8::MAX;
        }
        k += 1;
    }
    [inputs, all]
};

/// The position of `id` in [`TUNABLES`] (a compile-time error if it is not tunable).
const fn tunable_position(id: ParamId) -> usize {
    let mut k = 0;
    while TUNABLES[k] as usize != id as usize {
        k += 1;
    }
    k
}

/// `vr -> slot` of `system` ([`SET_SLOTS`]; index with the value reference), with the tunable
/// parameters' slots if `tunables`.
#[inline]
pub fn set_slots(system: System, tunables: bool) -> &'static [u8; LOOKUP_LEN] {
    let t = &SET_SLOTS[tunables as usize];
    match system {
        System::Alpha => &t[0],
        System::Beta => &t[1],
    }
}

/// The value references of the states of alpha (`[0]`, the first four) and beta (`[1]`), in
/// state order, from [`READ_TARGETS`] at compile time: a read of the whole state vector is one
/// comparison.
static STATE_VRS: [[u32; 6]; 2] = {
    let mut t = [[u32::MAX; 6]; 2];
    let mut k = 0;
    while k < 2 {
        let mut vr = 0;
        while vr < LOOKUP_LEN {
            let target = READ_TARGETS[k][vr].0;
            if target < ReadTarget::OUTPUT {
                t[k][target as usize] = vr as u32;
            }
            vr += 1;
        }
        k += 1;
    }
    t
};

/// The value references of the states of `system` in state order (`N` states; `None` when `N`
/// is not its number of states).
#[inline]
pub fn state_vector_vrs<const N: usize>(system: System) -> Option<&'static [u32; N]> {
    let k = match system {
        System::Alpha => 0,
        System::Beta => 1,
    };
    let row = STATE_VRS[k].get(..N)?;
    let vrs: &[u32; N] = row.try_into().ok()?;
    (N == system.n_states()).then_some(vrs)
}

/// Index in the state vector of `system` of the state with value reference `vr`, if it is one.
#[inline]
pub fn state_index(system: System, vr: u32) -> Option<usize> {
    let k = match system {
        System::Alpha => 0,
        System::Beta => 1,
    };
    READ_TARGETS[k].get(vr as usize)?.state_index()
}

/// `vr -> ReadTarget` of `system` (index with the value reference; missing entries are
/// [`ReadTarget::NONE`]).
#[inline]
pub fn read_targets(system: System) -> &'static [ReadTarget; LOOKUP_LEN] {
    match system {
        System::Alpha => &READ_TARGETS[0],
        System::Beta => &READ_TARGETS[1],
    }
}

/// The variable with value reference `vr` in `system`.
#[inline]
pub fn find(system: System, vr: u32) -> Option<&'static Variable> {
    let i = *LOOKUP.get(vr as usize)?;
    let v = VARIABLES.get(i as usize)?;
    v.in_system(system).then_some(v)
}

/// The variables of `system`, in XML order (the 1-based position is the ModelStructure index).
pub fn of_system(system: System) -> impl Iterator<Item = &'static Variable> {
    VARIABLES.iter().filter(move |v| v.in_system(system))
}

/// The log categories of the runtime and the XML.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogCategory {
    StatusError,
    StatusWarning,
    Calls,
    Events,
}

impl LogCategory {
    /// In the order of the XML's `LogCategories`.
    pub const ALL: [LogCategory; 4] = [
        LogCategory::StatusError,
        LogCategory::StatusWarning,
        LogCategory::Calls,
        LogCategory::Events,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::Calls => "logCalls",
            LogCategory::Events => "logEvents",
        }
    }

    pub const fn description(self) -> &'static str {
        match self {
            LogCategory::StatusError => "errors: invalid calls, values, failed steps",
            LogCategory::StatusWarning => {
                "warnings, e.g. no slipping equilibrium for the stability analysis"
            }
            LogCategory::Calls => "every FMI function call; only when named in fmi2SetDebugLogging",
            LogCategory::Events => "initialization, parameter retuning and state restoration",
        }
    }

    /// Logged with `loggingOn = true` and no category named: all but `logCalls`, which costs a
    /// message per FMI call (a 1000-step run 50 times slower).
    pub const fn default_on(self) -> bool {
        !matches!(self, LogCategory::Calls)
    }

    /// Position in [`LogCategory::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// `(name, description)` of every log category, in [`LogCategory::ALL`] order.
pub const LOG_CATEGORIES: [(&str, &str); LogCategory::ALL.len()] = {
    let mut t = [("", ""); LogCategory::ALL.len()];
    let mut i = 0;
    while i < t.len() {
        let c = LogCategory::ALL[i];
        assert!(
            c.index() == i,
            "LogCategory::ALL must be in declaration order"
        );
        t[i] = (c.name(), c.description());
        i += 1;
    }
    t
};

/// [`LogCategory::default_on`] per category, in [`LogCategory::ALL`] order.
pub const fn default_log_categories() -> [bool; LOG_CATEGORIES.len()] {
    let mut on = [false; LOG_CATEGORIES.len()];
    let mut i = 0;
    while i < on.len() {
        on[i] = LogCategory::ALL[i].default_on();
        i += 1;
    }
    on
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The compile-time read table agrees with the general lookup for every value reference.
    #[test]
    fn read_targets_agree_with_the_variable_table() {
        for system in [System::Alpha, System::Beta] {
            let mut states = 0;
            for vr in 0..(LOOKUP_LEN as u32 + 3) {
                let general = find(system, vr).and_then(|v| match v.slot {
                    Slot::State(s) => s.index(system),
                    _ => None,
                });
                assert_eq!(state_index(system, vr), general, "{system:?} vr {vr}");
                states += usize::from(general.is_some());
                let output = find(system, vr).and_then(|v| match v.slot {
                    Slot::Output(o) => Some(o),
                    _ => None,
                });
                let read = read_targets(system)
                    .get(vr as usize)
                    .copied()
                    .unwrap_or(ReadTarget::NONE);
                assert_eq!(read.state_index(), general, "{system:?} vr {vr}");
                assert_eq!(read.output_var(), output, "{system:?} vr {vr}");
            }
            let n = match system {
                System::Alpha => 4,
                System::Beta => 6,
            };
            assert_eq!(states, n, "{system:?}");
            let all: Vec<u32> = match system {
                System::Alpha => state_vector_vrs::<4>(system).unwrap().to_vec(),
                System::Beta => state_vector_vrs::<6>(system).unwrap().to_vec(),
            };
            for (i, &vr) in all.iter().enumerate() {
                assert_eq!(state_index(system, vr), Some(i), "{system:?} state {i}");
            }
            assert_eq!(all.len(), n);
        }
        assert!(state_vector_vrs::<6>(System::Alpha).is_none());
        assert!(state_vector_vrs::<4>(System::Beta).is_none());
    }
    use crate::model::{Alpha, Beta, StageModel};

    #[test]
    fn state_indices_match_state_names() {
        for v in VARIABLES.iter() {
            if let Slot::State(s) = v.slot {
                for (sys, names) in [
                    (System::Alpha, &Alpha::STATE_NAMES[..]),
                    (System::Beta, &Beta::STATE_NAMES[..]),
                ] {
                    match s.index(sys) {
                        Some(i) => assert_eq!(names[i], v.name),
                        None => assert!(v.beta_only && sys == System::Alpha),
                    }
                }
            }
        }
    }

    /// The compile-time slot table of unchanged sets agrees with the general lookup: inputs in
    /// their order, then the tunable parameters in the order of `TUNABLES`, nothing else.
    #[test]
    fn set_slots_agree_with_the_variable_table() {
        let tunables: Vec<ParamId> = crate::model::PARAMS
            .iter()
            .filter(|s| s.tunable)
            .map(|s| s.id)
            .collect();
        assert_eq!(TUNABLES.to_vec(), tunables);
        assert_eq!(SETTABLE, InputVar::ALL.len() + tunables.len());
        for system in [System::Alpha, System::Beta] {
            let mut seen = vec![false; SETTABLE];
            for vr in 0..(LOOKUP_LEN as u32 + 3) {
                let expected = find(system, vr).and_then(|v| match (v.kind, v.causality, v.slot) {
                    (Kind::Real, Causality::Input, Slot::Input(u)) => Some(u.index()),
                    (Kind::Real, Causality::Parameter, Slot::Param(id))
                        if v.variability == Variability::Tunable =>
                    {
                        tunables
                            .iter()
                            .position(|&t| t == id)
                            .map(|k| InputVar::ALL.len() + k)
                    }
                    _ => None,
                });
                let slot = set_slots(system, true)
                    .get(vr as usize)
                    .map(|&s| s as usize)
                    .filter(|&s| s != u8::MAX as usize);
                assert_eq!(slot, expected, "{system:?} vr {vr}");
                let input = set_slots(system, false)
                    .get(vr as usize)
                    .map(|&s| s as usize)
                    .filter(|&s| s != u8::MAX as usize);
                assert_eq!(
                    input,
                    expected.filter(|&s| s < InputVar::ALL.len()),
                    "{system:?} vr {vr}, inputs only"
                );
                if let Some(s) = slot {
                    assert!(!seen[s], "{system:?}: slot {s} twice");
                    seen[s] = true;
                }
            }
            assert!(seen.iter().all(|&b| b), "{system:?}: {seen:?}");
        }
    }

    #[test]
    fn lookup_finds_every_variable_and_only_in_its_systems() {
        for v in VARIABLES.iter() {
            assert_eq!(find(System::Beta, v.vr), Some(v));
            assert_eq!(find(System::Alpha, v.vr).is_some(), !v.beta_only);
        }
        assert!(find(System::Beta, 0).is_none());
        assert!(find(System::Beta, 63).is_none());
        assert!(find(System::Beta, u32::MAX).is_none());
    }
}
