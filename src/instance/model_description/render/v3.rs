//! The FMI 3.0 model description: the same variable table, units, enumerations, start values
//! and dependencies as the FMI 2.0 one ([`super`]), in the FMI 3.0 forms of
//! [`super::super::schema3`]: typed variable elements, value references instead of indices in
//! `ModelStructure`, and the independent variable `time` (value reference [`VR_TIME`], which
//! FMI 3.0 requires).

use super::super::schema3::{
    CoSimulation, Entry, EnumerationType, Fmi3, Interface, ModelExchange, ModelStructure,
    ModelVariables, TypeDefinitions, UnknownAttributes, Variable as Variable3,
};
use super::*;
use crate::instance::v3::fmi3_text;

/// The value reference of the independent variable `time` (FMI 3.0 only; not in the variable
/// table, whose value references start at 1).
pub const VR_TIME: u32 = 0;

fn model_variables(l: &Listing) -> ModelVariables {
    let time = Common {
        name: "time",
        vr: VR_TIME,
        description: "simulation time".into(),
        causality: "independent",
        variability: "continuous",
        initial: None,
    };
    let seconds = TypeElement::Real(RealAttributes {
        unit: Some("s"),
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        start: None,
        derivative: None,
    });
    ModelVariables {
        variables: std::iter::once((time, seconds))
            .chain(typed_variables(l))
            .map(|(common, ty)| Variable3::new(common, ty))
            .collect(),
    }
}

fn model_structure(l: &Listing) -> ModelStructure {
    let s = structure(l);
    let entry = |(vr, dependencies)| UnknownAttributes { vr, dependencies };
    let entries = s
        .outputs
        .into_iter()
        .map(|u| Entry::Output(entry(u)))
        .chain(
            s.derivatives
                .into_iter()
                .map(|u| Entry::ContinuousStateDerivative(entry(u))),
        )
        .chain(
            s.initial_unknowns
                .into_iter()
                .map(|u| Entry::InitialUnknown(entry(u))),
        )
        .collect();
    ModelStructure { entries }
}

fn type_definitions() -> TypeDefinitions {
    TypeDefinitions {
        types: EnumType::ALL
            .iter()
            .map(|e| EnumerationType {
                name: e.type_name(),
                description: e.description(),
                items: enumeration_items(e),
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
    let listing = Listing::new(system, Reference::ValueReference);
    let id = model_identifier(system);
    let parts = Parts::<Fmi3> {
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
        types: type_definitions(),
        variables: model_variables(&listing),
        structure: model_structure(&listing),
    };
    xml(&ModelDescription {
        instantiation_token: Some(token.to_string()),
        ..model_description(system, "3.0", fmi3_text, parts)
    })
}
