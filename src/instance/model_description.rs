//! `modelDescription.xml` generated from the variable table (quick-xml + serde), and the GUID:
//! a SHA-256 of the XML written with an empty `guid`, so it changes exactly when the interface
//! does. fmu-build and fmi2Instantiate both call [`guid`], so they always agree.

use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::sync::OnceLock;

use super::variables::{self, Causality, EnumType, Initial, Kind, Slot, Variability, Variable};
use super::{AnyCore, FmuType};
use crate::model::{Alpha, Beta, Options, Params, ReferenceSource, Stage, StageModel, System};
use crate::ode::OdeSystem;
use nalgebra::SVector;

/// `MotionStageAlpha` / `MotionStageBeta`: the model name and the library's file name.
pub fn model_identifier(system: System) -> &'static str {
    match system {
        System::Alpha => "MotionStageAlpha",
        System::Beta => "MotionStageBeta",
    }
}

fn model_summary(system: System) -> &'static str {
    match system {
        System::Alpha => {
            "Precision motion stage with LuGre friction, PID + feedforward (System alpha: \
             conventional stage, one body)"
        }
        System::Beta => {
            "Precision motion stage with LuGre friction, PID + feedforward and a friction \
             isolator between table and bearing (System beta)"
        }
    }
}

/// `author` of the model description and holder of its `copyright`.
pub const AUTHOR: &str = "The motion-stage authors";

/// `generationDateAndTime`: a fixed date, not the build time, so that the XML and with it the
/// GUID depend only on the interface. Moved forward when the interface changes.
pub const GENERATION_DATE: &str = "2026-12-15T00:00:00Z";

/// The model description of `system` as XML text.
pub fn model_description_xml(system: System) -> String {
    render(system, guid(system))
}

/// The GUID of `system`: `{8-4-4-4-12}` hex digits of SHA-256(XML with `guid=""`).
pub fn guid(system: System) -> &'static str {
    // The interface is fixed at compile time, so each GUID is computed once per process: hashing
    // the whole description on every fmi2Instantiate would dominate its cost.
    static ALPHA: OnceLock<String> = OnceLock::new();
    static BETA: OnceLock<String> = OnceLock::new();
    let cell = match system {
        System::Alpha => &ALPHA,
        System::Beta => &BETA,
    };
    cell.get_or_init(|| compute_guid(system))
}

fn compute_guid(system: System) -> String {
    let digest = Sha256::digest(render(system, "").as_bytes());
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    // Version 8 (custom) and the RFC 4122 variant, so the text is a well-formed UUID.
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// A number as an `xs:double` literal that reads back to the same value.
fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn flag(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

// ----- the XML schema as serde structs (attributes are the "@" fields) -----------------------

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@author")]
    author: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@copyright")]
    copyright: String,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@generationDateAndTime")]
    generation_date: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "ModelExchange")]
    model_exchange: ModelExchange,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    types: TypeDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    structure: ModelStructure,
}

#[derive(Serialize)]
struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: &'static str,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    completed_integrator_step_not_needed: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: &'static str,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_functions: &'static str,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: &'static str,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: &'static str,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: &'static str,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: &'static str,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: &'static str,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: &'static str,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: &'static str,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_functions: &'static str,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: &'static str,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: &'static str,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: &'static str,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnit,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Vec::is_empty")]
    display: Vec<DisplayUnit>,
}

#[derive(Serialize, Default)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
}

#[derive(Serialize)]
struct DisplayUnit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleType>,
}

#[derive(Serialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "Enumeration")]
    enumeration: EnumerationType,
}

#[derive(Serialize)]
struct EnumerationType {
    #[serde(rename = "Item")]
    items: Vec<Item>,
}

#[derive(Serialize)]
struct Item {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@value")]
    value: i32,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start: String,
    #[serde(rename = "@stopTime")]
    stop: String,
    #[serde(rename = "@tolerance")]
    tolerance: String,
    #[serde(rename = "@stepSize")]
    step: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@description")]
    description: std::borrow::Cow<'static, str>,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    ty: TypeElement,
}

#[derive(Serialize)]
enum TypeElement {
    Real(RealAttributes),
    Integer(IntegerAttributes),
    Boolean(Start),
    Enumeration(EnumerationAttributes),
}

#[derive(Serialize)]
struct RealAttributes {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@nominal", skip_serializing_if = "Option::is_none")]
    nominal: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    derivative: Option<usize>,
}

#[derive(Serialize)]
struct IntegerAttributes {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct Start {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct EnumerationAttributes {
    #[serde(rename = "@declaredType")]
    declared_type: &'static str,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
    #[serde(rename = "Derivatives")]
    derivatives: Unknowns,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

// ----- building it -----------------------------------------------------------------------

/// `(name, base-unit exponents kg/m/s, display units)`.
type UnitRow = (&'static str, [i32; 3], &'static [(&'static str, f64)]);

const UNITS: [UnitRow; 11] = [
    ("1/s", [0, 0, -1], &[]),
    ("N", [1, 1, -2], &[]),
    ("N.s/m", [1, 0, -1], &[]),
    ("N/(m.s)", [1, 0, -3], &[]),
    ("N/m", [1, 0, -2], &[]),
    ("kg", [1, 0, 0], &[]),
    ("m", [0, 1, 0], &[("mm", 1e3), ("um", 1e6)]),
    ("m.s", [0, 1, 1], &[]),
    ("m/s", [0, 1, -1], &[("mm/s", 1e3)]),
    ("m/s2", [0, 1, -2], &[]),
    ("s", [0, 0, 1], &[]),
];

fn unit_definitions() -> UnitDefinitions {
    let nz = |e: i32| (e != 0).then_some(e);
    UnitDefinitions {
        units: UNITS
            .iter()
            .map(|&(name, [kg, m, s], display)| Unit {
                name,
                base: BaseUnit {
                    kg: nz(kg),
                    m: nz(m),
                    s: nz(s),
                },
                display: display
                    .iter()
                    .map(|&(name, f)| DisplayUnit {
                        name,
                        factor: num(f),
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Continuous => "continuous",
    }
}

/// Start values as a freshly instantiated model reports them (the defaults live in one place).
fn start_value(core: &mut AnyCore, v: &Variable) -> Option<String> {
    if !v.has_start() {
        return None;
    }
    let vr = [v.vr];
    match v.kind {
        Kind::Real => {
            let mut out = [0.0];
            core.get_real_any(&vr, &mut out);
            Some(num(out[0]))
        }
        Kind::Integer | Kind::Enumeration(_) => {
            let mut out = [0];
            core.get_integer_any(&vr, &mut out);
            Some(out[0].to_string())
        }
        Kind::Boolean => {
            let mut out = [0];
            core.get_boolean_any(&vr, &mut out);
            Some(flag(out[0] != 0).to_string())
        }
    }
}

/// Reads values from a core of either system without the state-machine checks.
trait RawGet {
    fn get_real_any(&mut self, vr: &[u32], out: &mut [f64]);
    fn get_integer_any(&mut self, vr: &[u32], out: &mut [i32]);
    fn get_boolean_any(&mut self, vr: &[u32], out: &mut [i32]);
}

impl RawGet for AnyCore {
    fn get_real_any(&mut self, vr: &[u32], out: &mut [f64]) {
        let _ = match self {
            AnyCore::Alpha(c) => c.get_real(vr, out),
            AnyCore::Beta(c) => c.get_real(vr, out),
        };
    }
    fn get_integer_any(&mut self, vr: &[u32], out: &mut [i32]) {
        let _ = match self {
            AnyCore::Alpha(c) => c.get_integer(vr, out),
            AnyCore::Beta(c) => c.get_integer(vr, out),
        };
    }
    fn get_boolean_any(&mut self, vr: &[u32], out: &mut [i32]) {
        let _ = match self {
            AnyCore::Alpha(c) => c.get_boolean(vr, out),
            AnyCore::Beta(c) => c.get_boolean(vr, out),
        };
    }
}

/// Structural dependencies, from the analytic Jacobians at a generic point with every
/// structural option switched on (external reference, controller, feedforward).
pub struct Dependencies {
    /// Per state (state order): the states and inputs its derivative depends on.
    pub derivatives: Vec<(Vec<usize>, Vec<usize>)>,
    /// Per non-state output (OutputVar order): states and inputs.
    pub outputs: Vec<(Vec<usize>, Vec<usize>)>,
}

fn generic_stage<const N: usize>() -> Stage<N> {
    Stage::<N>::new(
        Params::default(),
        Options {
            reference_source: ReferenceSource::External,
            use_internal_controller: true,
            use_feedforward: true,
        },
    )
}

fn pattern<const N: usize>(stage: &Stage<N>, x: &SVector<f64, N>) -> Dependencies
where
    Stage<N>: StageModel<N>,
{
    let j = stage.jacobian(0.3, x);
    let ju = stage.input_jacobian();
    let s = stage.output_jacobian(x);
    let derivatives = (0..N)
        .map(|i| {
            (
                (0..N).filter(|&k| j[(i, k)] != 0.0).collect(),
                (0..4).filter(|&k| ju[(i, k)] != 0.0).collect(),
            )
        })
        .collect();
    let outputs = (0..crate::model::OutputVar::COUNT)
        .map(|i| {
            (
                (0..N).filter(|&k| s.dx[(i, k)] != 0.0).collect(),
                (0..3).filter(|&k| s.dref[(i, k)] != 0.0).collect(),
            )
        })
        .collect();
    Dependencies {
        derivatives,
        outputs,
    }
}

pub fn dependencies(system: System) -> Dependencies {
    match system {
        System::Alpha => pattern(
            &generic_stage::<4>(),
            &SVector::<f64, 4>::new(1.1e-3, 0.012, 1.3e-6, 2e-4),
        ),
        System::Beta => pattern(
            &generic_stage::<6>(),
            &SVector::<f64, 6>::from([1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4]),
        ),
    }
}

fn state_names(system: System) -> &'static [&'static str] {
    match system {
        System::Alpha => &Alpha::STATE_NAMES,
        System::Beta => &Beta::STATE_NAMES,
    }
}

fn render(system: System, guid: &str) -> String {
    let vars: Vec<&'static Variable> = variables::of_system(system).collect();
    let index_of = |pred: &dyn Fn(&Variable) -> bool| -> usize {
        vars.iter().position(|v| pred(v)).map_or(0, |i| i + 1)
    };
    let state_index =
        |i: usize| index_of(&|v: &Variable| v.is_state() && v.name == state_names(system)[i]);
    let input_index = |i: usize| index_of(&|v: &Variable| v.slot == Slot::Input(i));

    let mut core = AnyCore::new(system, FmuType::CoSimulation);
    let nominals: Vec<f64> = match &core {
        AnyCore::Alpha(c) => c.stage.state_nominals().iter().copied().collect(),
        AnyCore::Beta(c) => c.stage.state_nominals().iter().copied().collect(),
    };

    let mut scalar = Vec::new();
    for v in &vars {
        let start = start_value(&mut core, v);
        let ty = match v.kind {
            Kind::Real => {
                let (nominal, derivative) = match v.slot {
                    Slot::State(s) => (s.index(system).map(|i| num(nominals[i])), None),
                    Slot::Derivative(s) => (None, s.index(system).map(&state_index)),
                    _ => (None, None),
                };
                TypeElement::Real(RealAttributes {
                    unit: v.unit,
                    display_unit: v.display_unit,
                    min: v.min().map(num),
                    max: v.max.map(num),
                    nominal,
                    start,
                    derivative,
                })
            }
            Kind::Integer => TypeElement::Integer(IntegerAttributes {
                min: v.option_type().map(|_| 1),
                max: v.option_type().map(|e| e.items().len() as i32),
                start,
            }),
            Kind::Boolean => TypeElement::Boolean(Start { start }),
            Kind::Enumeration(e) => TypeElement::Enumeration(EnumerationAttributes {
                declared_type: e.type_name(),
                start,
            }),
        };
        scalar.push(ScalarVariable {
            name: v.name,
            vr: v.vr,
            description: v.full_description(),
            causality: causality_name(v.causality),
            variability: variability_name(v.variability),
            initial: match (v.causality, v.initial) {
                // Inputs have no `initial`; the others state it although some are defaults.
                (Causality::Input, _) => None,
                (_, Some(Initial::Exact)) => Some("exact"),
                (_, Some(Initial::Calculated)) => Some("calculated"),
                (_, None) => None,
            },
            ty,
        });
    }

    let deps = dependencies(system);
    let list = |states: &[usize], inputs: &[usize]| -> Option<String> {
        let mut idx: BTreeSet<usize> = states.iter().map(|&i| state_index(i)).collect();
        idx.extend(inputs.iter().map(|&i| input_index(i)));
        Some(
            idx.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        )
    };

    let mut outputs = Vec::new();
    for (k, v) in vars.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        let dependencies = match v.slot {
            Slot::State(_) => Some((k + 1).to_string()),
            Slot::Output(o) => {
                let (s, r) = &deps.outputs[o.index()];
                list(s, r)
            }
            _ => None,
        };
        outputs.push(Unknown {
            index: k + 1,
            dependencies,
        });
    }

    let derivatives = (0..system.n_states())
        .map(|i| {
            let index = index_of(
                &|v: &Variable| matches!(v.slot, Slot::Derivative(s) if s.index(system) == Some(i)),
            );
            let (s, u) = &deps.derivatives[i];
            Unknown {
                index,
                dependencies: list(s, u),
            }
        })
        .collect();

    // FMI 2.0 section 2.2.8: calculated outputs, calculated parameters and the calculated
    // state derivatives, in index order; they depend on all knowns (parameters, start values).
    let initial_unknowns = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.initial == Some(Initial::Calculated)
                && matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter | Causality::Local
                )
        })
        .map(|(k, _)| Unknown {
            index: k + 1,
            dependencies: None,
        })
        .collect();

    let id = model_identifier(system);
    let md = ModelDescription {
        fmi_version: "2.0",
        model_name: id,
        guid: guid.to_string(),
        description: model_summary(system),
        author: AUTHOR,
        version: env!("CARGO_PKG_VERSION"),
        copyright: format!(
            "Copyright (c) {} {AUTHOR}; {} license",
            &GENERATION_DATE[..4],
            env!("CARGO_PKG_LICENSE")
        ),
        license: env!("CARGO_PKG_LICENSE"),
        generation_tool: format!("motion-stage fmu-build {}", env!("CARGO_PKG_VERSION")),
        generation_date: GENERATION_DATE,
        naming: "flat",
        event_indicators: 0,
        model_exchange: ModelExchange {
            model_identifier: id,
            needs_execution_tool: "false",
            completed_integrator_step_not_needed: "true",
            once_per_process: "false",
            no_memory_functions: "true",
            get_set_state: "true",
            serialize_state: "true",
            directional_derivative: "true",
        },
        co_simulation: CoSimulation {
            model_identifier: id,
            needs_execution_tool: "false",
            variable_step: "true",
            interpolate_inputs: "true",
            max_output_derivative_order: 1,
            asynchronous: "false",
            once_per_process: "false",
            no_memory_functions: "true",
            get_set_state: "true",
            serialize_state: "true",
            directional_derivative: "true",
        },
        units: unit_definitions(),
        types: TypeDefinitions {
            types: EnumType::ALL
                .iter()
                .map(|e| SimpleType {
                    name: e.type_name(),
                    description: e.description(),
                    enumeration: EnumerationType {
                        items: e
                            .items()
                            .into_iter()
                            .enumerate()
                            .map(|(i, (name, description))| Item {
                                name,
                                value: i as i32 + 1,
                                description,
                            })
                            .collect(),
                    },
                })
                .collect(),
        },
        log_categories: LogCategories {
            categories: variables::LOG_CATEGORIES
                .iter()
                .map(|&(name, description)| Category { name, description })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start: num(0.0),
            stop: num(2.0),
            tolerance: num(super::core::DEFAULT_REL_TOL),
            step: num(1e-3),
        },
        variables: ModelVariables { variables: scalar },
        structure: ModelStructure {
            outputs: Unknowns { unknowns: outputs },
            derivatives: Unknowns {
                unknowns: derivatives,
            },
            initial_unknowns: Unknowns {
                unknowns: initial_unknowns,
            },
        },
    };
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut text);
    ser.indent(' ', 2);
    // Serializing these plain structs cannot fail; an empty document would fail validation.
    let _ = md.serialize(ser);
    text.push('\n');
    text
}
