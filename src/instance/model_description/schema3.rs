//! The FMI 3.0 model description schema (`fmi3ModelDescription.xsd`, 3.0.2) as serde structs:
//! XML attributes are the `@` fields, elements the others. Only the subset this FMU writes;
//! the parts that FMI 3.0 kept from FMI 2.0 (units, default experiment) are
//! the structs of [`super::schema`].

use serde::Serialize;

use super::schema::{DefaultExperiment, UnitDefinitions};

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    pub model_name: &'static str,
    #[serde(rename = "@instantiationToken")]
    pub instantiation_token: String,
    #[serde(rename = "@description")]
    pub description: &'static str,
    #[serde(rename = "@author")]
    pub author: &'static str,
    #[serde(rename = "@version")]
    pub version: &'static str,
    #[serde(rename = "@copyright")]
    pub copyright: String,
    #[serde(rename = "@license")]
    pub license: &'static str,
    #[serde(rename = "@generationTool")]
    pub generation_tool: String,
    #[serde(rename = "@generationDateAndTime")]
    pub generation_date: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    pub naming: &'static str,
    #[serde(rename = "ModelExchange")]
    pub model_exchange: ModelExchange,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    pub units: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    pub types: TypeDefinitions,
    #[serde(rename = "LogCategories")]
    pub log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    pub default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    pub variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub structure: ModelStructure,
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
pub struct LogCategories {
    #[serde(rename = "Category")]
    pub categories: Vec<Category>,
}

/// A log category; its description in the FMI 3.0 wording.
#[derive(Serialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@description")]
    pub description: String,
}

#[derive(Serialize)]
pub struct TypeDefinitions {
    #[serde(rename = "EnumerationType")]
    pub types: Vec<EnumerationType>,
}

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
pub struct Item {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@value")]
    pub value: i64,
    #[serde(rename = "@description")]
    pub description: &'static str,
}

#[derive(Serialize)]
pub struct ModelVariables {
    #[serde(rename = "$value")]
    pub variables: Vec<Variable>,
}

/// One variable: the element name is its type.
#[derive(Serialize)]
pub enum Variable {
    Float64(Float64),
    Int32(Int32),
    Boolean(Boolean),
    Enumeration(Enumeration),
}

/// The attributes of every variable (fmi3AbstractVariable).
#[derive(Serialize)]
pub struct Common {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    #[serde(rename = "@description")]
    pub description: std::borrow::Cow<'static, str>,
    #[serde(rename = "@causality")]
    pub causality: &'static str,
    #[serde(rename = "@variability")]
    pub variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    pub initial: Option<&'static str>,
}

#[derive(Serialize)]
pub struct Float64 {
    #[serde(flatten)]
    pub common: Common,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    pub unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    pub display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    pub min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    pub max: Option<String>,
    #[serde(rename = "@nominal", skip_serializing_if = "Option::is_none")]
    pub nominal: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// The value reference of the state this is the derivative of.
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    pub derivative: Option<u32>,
}

#[derive(Serialize)]
pub struct Int32 {
    #[serde(flatten)]
    pub common: Common,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Serialize)]
pub struct Boolean {
    #[serde(flatten)]
    pub common: Common,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Serialize)]
pub struct Enumeration {
    #[serde(flatten)]
    pub common: Common,
    #[serde(rename = "@declaredType")]
    pub declared_type: &'static str,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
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

#[derive(Serialize)]
pub struct UnknownAttributes {
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    /// Value references, space separated; absent: depends on all knowns.
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    pub dependencies: Option<String>,
}
