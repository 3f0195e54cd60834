//! Fills the [`super::schema`] structs from the variable table and a fresh instance, and
//! writes them as XML: the parts both versions share here, FMI 3.0's own in [`v3`].

use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeSet;

use super::schema::*;
use super::{dependencies, model_identifier, model_summary, num, AUTHOR, GENERATION_DATE};
use crate::instance::core::DEFAULT_REL_TOL;
use crate::instance::variables::{
    self, Causality, EnumType, Initial, Kind, LogCategory, Slot, Variable,
};
use crate::instance::{AnyCore, FmuType};
use crate::model::{InputVar, StageModel, StateVar, System};

/// The FMI 3.0 model description from the same tables.
pub(super) mod v3;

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

/// The names of the units the model description defines.
#[cfg(test)]
pub fn unit_names() -> impl Iterator<Item = &'static str> {
    UNITS.iter().map(|(name, _, _)| *name)
}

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

fn flag(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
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

/// The start value of every variable of `system` that has one, as the XML writes it, in
/// [`variables::of_system`] order.
pub fn start_values(system: System) -> Vec<Option<String>> {
    let mut core = AnyCore::new(system, FmuType::CoSimulation);
    variables::of_system(system)
        .map(|v| start_value(&mut core, v))
        .collect()
}

/// Reads values from a core of either system without the state-machine checks.
trait RawGet {
    fn get_real_any(&mut self, vr: &[u32], out: &mut [f64]);
    fn get_integer_any(&mut self, vr: &[u32], out: &mut [i32]);
    fn get_boolean_any(&mut self, vr: &[u32], out: &mut [i32]);
    fn state_nominals(&self) -> Vec<f64>;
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
    fn state_nominals(&self) -> Vec<f64> {
        match self {
            AnyCore::Alpha(c) => c.stage.state_nominals().iter().copied().collect(),
            AnyCore::Beta(c) => c.stage.state_nominals().iter().copied().collect(),
        }
    }
}

/// How `<ModelStructure>` and `derivative` name a variable.
#[derive(Clone, Copy)]
enum Reference {
    /// FMI 2.0: its 1-based position in `<ModelVariables>`.
    Index,
    /// FMI 3.0: its value reference.
    ValueReference,
}

/// The variables of one system in XML order, with the references of the ModelStructure.
struct Listing {
    system: System,
    vars: Vec<&'static Variable>,
    by: Reference,
}

impl Listing {
    fn new(system: System, by: Reference) -> Self {
        Self {
            system,
            vars: variables::of_system(system).collect(),
            by,
        }
    }

    /// The reference of the variable at position `k`.
    fn reference(&self, k: usize) -> u32 {
        match self.by {
            Reference::Index => k as u32 + 1,
            Reference::ValueReference => self.vars[k].vr,
        }
    }

    /// The reference of the first variable that fulfils `pred` (0 for none).
    fn reference_of(&self, pred: impl Fn(&Variable) -> bool) -> u32 {
        self.vars
            .iter()
            .position(|v| pred(v))
            .map_or(0, |k| self.reference(k))
    }

    /// The state at position `i` of the state vector.
    fn state_ref(&self, i: usize) -> u32 {
        let s: Option<StateVar> = StateVar::of_system(self.system).get(i).copied();
        self.reference_of(|v| s.is_some_and(|s| v.slot == Slot::State(s)))
    }

    fn input_ref(&self, i: usize) -> u32 {
        self.reference_of(|v| v.slot == Slot::Input(InputVar::ALL[i]))
    }

    /// `"a b c"`: the references of the given states and inputs, ascending.
    fn list(&self, states: &[usize], inputs: &[usize]) -> Option<String> {
        let mut refs: BTreeSet<u32> = states.iter().map(|&i| self.state_ref(i)).collect();
        refs.extend(inputs.iter().map(|&i| self.input_ref(i)));
        Some(
            refs.iter()
                .map(|r| r.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        )
    }
}

fn common(v: &Variable) -> Common {
    Common {
        name: v.name,
        vr: v.vr,
        description: v.full_description(),
        causality: v.causality.name(),
        variability: v.variability.name(),
        // Inputs have no `initial`; the others state it although some are defaults.
        initial: match v.causality {
            Causality::Input => None,
            _ => v.initial.map(Initial::name),
        },
    }
}

fn type_element(l: &Listing, v: &Variable, start: Option<String>, nominals: &[f64]) -> TypeElement {
    match v.kind {
        Kind::Real => {
            let (nominal, derivative) = match v.slot {
                Slot::State(s) => (s.index(l.system).map(|i| num(nominals[i])), None),
                Slot::Derivative(s) => (None, s.index(l.system).map(|i| l.state_ref(i))),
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
    }
}

/// Every variable of the listing with its type element, start values from a fresh instance.
fn typed_variables(l: &Listing) -> impl Iterator<Item = (Common, TypeElement)> + '_ {
    let mut core = AnyCore::new(l.system, FmuType::CoSimulation);
    let nominals = core.state_nominals();
    l.vars.iter().map(move |v| {
        let start = start_value(&mut core, v);
        (common(v), type_element(l, v, start, &nominals))
    })
}

fn model_variables(l: &Listing) -> ModelVariables {
    ModelVariables {
        variables: typed_variables(l)
            .map(|(common, ty)| ScalarVariable { common, ty })
            .collect(),
    }
}

/// An entry of `<ModelStructure>`: the variable's reference and its dependencies.
type UnknownRef = (u32, Option<String>);

/// The three lists of `<ModelStructure>`, as both versions order them.
struct Structure {
    outputs: Vec<UnknownRef>,
    derivatives: Vec<UnknownRef>,
    initial_unknowns: Vec<UnknownRef>,
}

fn structure(l: &Listing) -> Structure {
    let deps = dependencies(l.system);
    let mut outputs = Vec::new();
    for (k, v) in l.vars.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        let dependencies = match v.slot {
            Slot::State(_) => Some(l.reference(k).to_string()),
            Slot::Output(o) => {
                let (s, r) = &deps.outputs[o.index()];
                l.list(s, r)
            }
            _ => None,
        };
        outputs.push((l.reference(k), dependencies));
    }
    let derivatives = (0..l.system.n_states())
        .map(|i| {
            let r = l.reference_of(
                |v| matches!(v.slot, Slot::Derivative(s) if s.index(l.system) == Some(i)),
            );
            let (s, u) = &deps.derivatives[i];
            (r, l.list(s, u))
        })
        .collect();
    // FMI 2.0 section 2.2.8, FMI 3.0 section 2.4.8.3: calculated outputs, calculated
    // parameters and the calculated state derivatives, in index order; they depend on all
    // knowns (parameters, start values).
    let initial_unknowns = l
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.initial == Some(Initial::Calculated)
                && matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter | Causality::Local
                )
        })
        .map(|(k, _)| (l.reference(k), None))
        .collect();
    Structure {
        outputs,
        derivatives,
        initial_unknowns,
    }
}

fn model_structure(l: &Listing) -> ModelStructure {
    let unknowns = |list: Vec<UnknownRef>| Unknowns {
        unknowns: list
            .into_iter()
            .map(|(index, dependencies)| Unknown {
                index,
                dependencies,
            })
            .collect(),
    };
    let s = structure(l);
    ModelStructure {
        outputs: unknowns(s.outputs),
        derivatives: unknowns(s.derivatives),
        initial_unknowns: unknowns(s.initial_unknowns),
    }
}

/// Every enumeration type's items, with their values from 1.
fn enumeration_items(e: &EnumType) -> Vec<Item> {
    e.items()
        .into_iter()
        .enumerate()
        .map(|(i, (name, description))| Item {
            name,
            value: i as i64 + 1,
            description,
        })
        .collect()
}

fn type_definitions() -> TypeDefinitions {
    TypeDefinitions {
        types: EnumType::ALL
            .iter()
            .map(|e| SimpleType {
                name: e.type_name(),
                description: e.description(),
                enumeration: EnumerationType {
                    items: enumeration_items(e),
                },
            })
            .collect(),
    }
}

fn model_exchange(id: &'static str) -> ModelExchange {
    ModelExchange {
        model_identifier: id,
        needs_execution_tool: "false",
        completed_integrator_step_not_needed: "true",
        once_per_process: "false",
        no_memory_functions: "true",
        get_set_state: "true",
        serialize_state: "true",
        directional_derivative: "true",
    }
}

fn co_simulation(id: &'static str) -> CoSimulation {
    CoSimulation {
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
    }
}

/// The elements of a model description whose form depends on the version.
struct Parts<V: Version> {
    model_exchange: V::ModelExchange,
    co_simulation: V::CoSimulation,
    types: V::TypeDefinitions,
    variables: V::ModelVariables,
    structure: V::ModelStructure,
}

/// The model description of `system` with what both versions write alike; no GUID, token or
/// event-indicator count. `category` words a log category's description.
fn model_description<V: Version>(
    system: System,
    fmi_version: &'static str,
    category: fn(&'static str) -> Cow<'static, str>,
    parts: Parts<V>,
) -> ModelDescription<V> {
    ModelDescription {
        fmi_version,
        model_name: model_identifier(system),
        guid: None,
        instantiation_token: None,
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
        event_indicators: None,
        model_exchange: parts.model_exchange,
        co_simulation: parts.co_simulation,
        units: unit_definitions(),
        types: parts.types,
        log_categories: LogCategories {
            categories: LogCategory::ALL
                .iter()
                .map(|c| Category {
                    name: c.name(),
                    description: category(c.description()),
                })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start: num(0.0),
            stop: num(2.0),
            tolerance: num(DEFAULT_REL_TOL),
            step: num(1e-3),
        },
        variables: parts.variables,
        structure: parts.structure,
    }
}

/// `md` as an XML document.
fn xml<V: Version>(md: &ModelDescription<V>) -> String {
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut text);
    ser.indent(' ', 2);
    // Serializing these plain structs cannot fail; an empty document would fail validation.
    let _ = md.serialize(ser);
    text.push('\n');
    text
}

/// The model description of `system` with `guid` as XML text.
pub fn render(system: System, guid: &str) -> String {
    let listing = Listing::new(system, Reference::Index);
    let id = model_identifier(system);
    let parts = Parts::<Fmi2> {
        model_exchange: model_exchange(id),
        co_simulation: co_simulation(id),
        types: type_definitions(),
        variables: model_variables(&listing),
        structure: model_structure(&listing),
    };
    xml(&ModelDescription {
        guid: Some(guid.to_string()),
        event_indicators: Some(0),
        ..model_description(system, "2.0", Cow::Borrowed, parts)
    })
}
