//! The FMI 3.0 forms (`fmi3ModelDescription.xsd`, 3.0.2) of the elements that differ from
//! FMI 2.0's; the document and the shared elements are in [`super::schema`].

use serde::Serialize;

use super::schema::{
    Common, EnumerationAttributes, IntegerAttributes, Item, RealAttributes, Start, TypeElement,
    Version,
};

/// FMI 3.0's forms of the elements that differ.
pub struct Fmi3;

impl Version for Fmi3 {
    type ModelExchange = ModelExchange;
    type CoSimulation = CoSimulation;
    type TypeDefinitions = TypeDefinitions;
    type ModelVariables = ModelVariables;
    type ModelStructure = ModelStructure;
}

/// The attributes common to `<ModelExchange>` and `<CoSimulation>` (fmi3InterfaceType.xsd).
#[derive(Serialize)]
pub struct Interface {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    pub needs_execution_tool: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    pub once_per_process: &'static str,
    #[serde(rename = "@canGetAndSetFMUState")]
    pub get_set_state: &'static str,
    #[serde(rename = "@canSerializeFMUState")]
    pub serialize_state: &'static str,
    #[serde(rename = "@providesDirectionalDerivatives")]
    pub directional_derivatives: &'static str,
    #[serde(rename = "@providesAdjointDerivatives")]
    pub adjoint_derivatives: &'static str,
    #[serde(rename = "@providesPerElementDependencies")]
    pub per_element_dependencies: &'static str,
}

#[derive(Serialize)]
pub struct ModelExchange {
    #[serde(flatten)]
    pub common: Interface,
    #[serde(rename = "@needsCompletedIntegratorStep")]
    pub needs_completed_integrator_step: &'static str,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    pub evaluate_discrete_states: &'static str,
}

#[derive(Serialize)]
pub struct CoSimulation {
    #[serde(flatten)]
    pub common: Interface,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    pub variable_step: &'static str,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    pub intermediate_update: &'static str,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    pub might_return_early: &'static str,
    #[serde(rename = "@canReturnEarlyAfterIntermediateUpdate")]
    pub return_early_after_update: &'static str,
    #[serde(rename = "@hasEventMode")]
    pub has_event_mode: &'static str,
    #[serde(rename = "@providesEvaluateDiscreteStates")]
    pub evaluate_discrete_states: &'static str,
}

#[derive(Serialize)]
pub struct TypeDefinitions {
    #[serde(rename = "EnumerationType")]
    pub types: Vec<EnumerationType>,
}

/// FMI 3.0: the items directly in the type, without FMI 2.0's `<Enumeration>` level.
#[derive(Serialize)]
pub struct EnumerationType {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@description")]
    pub description: &'static str,
    #[serde(rename = "Item")]
    pub items: Vec<Item>,
}

#[derive(Serialize)]
pub struct ModelVariables {
    #[serde(rename = "$value")]
    pub variables: Vec<Variable>,
}

/// One variable: the element name is its type.
#[derive(Serialize)]
pub enum Variable {
    Float64(Typed<RealAttributes>),
    Int32(Typed<IntegerAttributes>),
    Boolean(Typed<Start>),
    Enumeration(Typed<EnumerationAttributes>),
}

/// A variable element: the common attributes, then those of its type.
#[derive(Serialize)]
pub struct Typed<A> {
    #[serde(flatten)]
    pub common: Common,
    #[serde(flatten)]
    pub attributes: A,
}

impl Variable {
    /// The FMI 3.0 element of the FMI 2.0 type `ty` (Real is Float64, Integer Int32).
    pub fn new(common: Common, ty: TypeElement) -> Self {
        match ty {
            TypeElement::Real(attributes) => Self::Float64(Typed { common, attributes }),
            TypeElement::Integer(attributes) => Self::Int32(Typed { common, attributes }),
            TypeElement::Boolean(attributes) => Self::Boolean(Typed { common, attributes }),
            TypeElement::Enumeration(attributes) => Self::Enumeration(Typed { common, attributes }),
        }
    }
}

/// `<ModelStructure>`: the element name of each entry is its role, in the schema's order
/// (all Outputs, then ContinuousStateDerivatives, then InitialUnknowns).
#[derive(Serialize)]
pub struct ModelStructure {
    #[serde(rename = "$value")]
    pub entries: Vec<Entry>,
}

#[derive(Serialize)]
pub enum Entry {
    Output(UnknownAttributes),
    ContinuousStateDerivative(UnknownAttributes),
    InitialUnknown(UnknownAttributes),
}

/// FMI 3.0 names the variable by its value reference, not its index.
#[derive(Serialize)]
pub struct UnknownAttributes {
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    /// Value references, space separated; absent: depends on all knowns.
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    pub dependencies: Option<String>,
}
