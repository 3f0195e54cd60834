//! The FMI 3.0 model description: the same variable table, units, enumerations, start values
//! and dependencies as the FMI 2.0 one ([`super`]), in the FMI 3.0 schema ([`super::super::schema3`]):
//! typed variable elements, value references instead of indices in `ModelStructure`, and the
//! independent variable `time` (value reference [`VR_TIME`], which FMI 3.0 requires).

use serde::Serialize;
use std::collections::BTreeSet;

use super::super::schema3::{
    Boolean, Category, CoSimulation, Common, Entry, Enumeration, EnumerationType, Float64, Int32,
    Interface, Item, LogCategories, ModelDescription, ModelExchange, ModelStructure,
    ModelVariables, TypeDefinitions, UnknownAttributes, Variable as Variable3,
};
use super::*;
use crate::instance::v3::fmi3_text;

/// The value reference of the independent variable `time` (FMI 3.0 only; not in the variable
/// table, whose value references start at 1).
pub const VR_TIME: u32 = 0;

/// Value reference of the state at position `i` of `system`'s state vector.
fn state_vr(l: &Listing, i: usize) -> u32 {
    let s = StateVar::of_system(l.system).get(i).copied();
    l.vars
        .iter()
        .find(|v| s.is_some_and(|s| v.slot == Slot::State(s)))
        .map_or(0, |v| v.vr)
}

fn input_vr(l: &Listing, k: usize) -> u32 {
    l.vars
        .iter()
        .find(|v| v.slot == Slot::Input(InputVar::ALL[k]))
        .map_or(0, |v| v.vr)
}

/// `"a b c"`: the value references of the given states and inputs, ascending.
fn vr_list(l: &Listing, states: &[usize], inputs: &[usize]) -> Option<String> {
    let mut vrs: BTreeSet<u32> = states.iter().map(|&i| state_vr(l, i)).collect();
    vrs.extend(inputs.iter().map(|&k| input_vr(l, k)));
    Some(
        vrs.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(" "),
    )
}

fn variable(l: &Listing, v: &Variable, start: Option<String>, nominals: &[f64]) -> Variable3 {
    let common = Common {
        name: v.name,
        vr: v.vr,
        description: v.full_description(),
        causality: v.causality.name(),
        variability: v.variability.name(),
        initial: match v.causality {
            Causality::Input => None,
            _ => v.initial.map(Initial::name),
        },
    };
    match v.kind {
        Kind::Real => {
            let (nominal, derivative) = match v.slot {
                Slot::State(s) => (s.index(l.system).map(|i| num(nominals[i])), None),
                Slot::Derivative(s) => (None, s.index(l.system).map(|i| state_vr(l, i))),
                _ => (None, None),
            };
            Variable3::Float64(Float64 {
                common,
                unit: v.unit,
                display_unit: v.display_unit,
                min: v.min().map(num),
                max: v.max.map(num),
                nominal,
                start,
                derivative,
            })
        }
        Kind::Integer => Variable3::Int32(Int32 {
            common,
            min: v.option_type().map(|_| 1),
            max: v.option_type().map(|e| e.items().len() as i32),
            start,
        }),
        Kind::Boolean => Variable3::Boolean(Boolean { common, start }),
        Kind::Enumeration(e) => Variable3::Enumeration(Enumeration {
            common,
            declared_type: e.type_name(),
            start,
        }),
    }
}

fn model_variables(l: &Listing) -> ModelVariables {
    let mut core = AnyCore::new(l.system, FmuType::CoSimulation);
    let nominals = core.state_nominals();
    let mut variables = vec![Variable3::Float64(Float64 {
        common: Common {
            name: "time",
            vr: VR_TIME,
            description: "simulation time".into(),
            causality: "independent",
            variability: "continuous",
            initial: None,
        },
        unit: Some("s"),
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        start: None,
        derivative: None,
    })];
    for v in &l.vars {
        let start = start_value(&mut core, v);
        variables.push(variable(l, v, start, &nominals));
    }
    ModelVariables { variables }
}

fn model_structure(l: &Listing) -> ModelStructure {
    let deps = dependencies(l.system);
    let mut entries = Vec::new();
    for v in &l.vars {
        if v.causality != Causality::Output {
            continue;
        }
        let dependencies = match v.slot {
            Slot::State(_) => Some(v.vr.to_string()),
            Slot::Output(o) => {
                let (s, r) = &deps.outputs[o.index()];
                vr_list(l, s, r)
            }
            _ => None,
        };
        entries.push(Entry::Output(UnknownAttributes {
            vr: v.vr,
            dependencies,
        }));
    }
    for i in 0..l.system.n_states() {
        let vr = l
            .vars
            .iter()
            .find(|v| matches!(v.slot, Slot::Derivative(s) if s.index(l.system) == Some(i)))
            .map_or(0, |v| v.vr);
        let (s, u) = &deps.derivatives[i];
        entries.push(Entry::ContinuousStateDerivative(UnknownAttributes {
            vr,
            dependencies: vr_list(l, s, u),
        }));
    }
    // FMI 3.0 section 2.4.8.3: calculated outputs, calculated parameters and the calculated
    // state derivatives; they depend on all knowns (parameters, start values).
    for v in &l.vars {
        if v.initial == Some(Initial::Calculated)
            && matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter | Causality::Local
            )
        {
            entries.push(Entry::InitialUnknown(UnknownAttributes {
                vr: v.vr,
                dependencies: None,
            }));
        }
    }
    ModelStructure { entries }
}

fn type_definitions() -> TypeDefinitions {
    TypeDefinitions {
        types: EnumType::ALL
            .iter()
            .map(|e| EnumerationType {
                name: e.type_name(),
                description: e.description(),
                items: e
                    .items()
                    .into_iter()
                    .enumerate()
                    .map(|(i, (name, description))| Item {
                        name,
                        value: i as i64 + 1,
                        description,
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn interface(id: &'static str) -> Interface {
    Interface {
        model_identifier: id,
        needs_execution_tool: "false",
        once_per_process: "false",
        get_set_state: "true",
        serialize_state: "true",
        directional_derivatives: "true",
        adjoint_derivatives: "true",
        per_element_dependencies: "false",
    }
}

/// The FMI 3.0 model description of `system` with `token` as XML text.
pub fn render3(system: System, token: &str) -> String {
    let listing = Listing::new(system);
    let id = model_identifier(system);
    let md = ModelDescription {
        fmi_version: "3.0",
        model_name: id,
        instantiation_token: token.to_string(),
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
        model_exchange: ModelExchange {
            common: interface(id),
            needs_completed_integrator_step: "false",
            evaluate_discrete_states: "false",
        },
        co_simulation: CoSimulation {
            common: interface(id),
            variable_step: "true",
            max_output_derivative_order: 1,
            intermediate_update: "false",
            might_return_early: "false",
            return_early_after_update: "false",
            has_event_mode: "false",
            evaluate_discrete_states: "false",
        },
        units: unit_definitions(),
        types: type_definitions(),
        log_categories: LogCategories {
            categories: LogCategory::ALL
                .iter()
                .map(|c| Category {
                    name: c.name(),
                    description: fmi3_text(c.description()).into_owned(),
                })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start: num(0.0),
            stop: num(2.0),
            tolerance: num(DEFAULT_REL_TOL),
            step: num(1e-3),
        },
        variables: model_variables(&listing),
        structure: model_structure(&listing),
    };
    let mut text = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut text);
    ser.indent(' ', 2);
    // Serializing these plain structs cannot fail; an empty document would fail validation.
    let _ = md.serialize(ser);
    text.push('\n');
    text
}
