//! The model description schemas as serde structs: XML attributes are the `@` fields, elements
//! the others. Only the subset this FMU writes; [`super::render`] fills it. The document and
//! every element that FMI 2.0 and FMI 3.0 write alike are here, with the FMI 2.0 forms of the
//! others; the FMI 3.0 forms are in [`super::schema3`].

use serde::Serialize;
use std::borrow::Cow;

/// The elements whose structure differs between the versions.
pub trait Version {
    type ModelExchange: Serialize;
    type CoSimulation: Serialize;
    type TypeDefinitions: Serialize;
    type ModelVariables: Serialize;
    type ModelStructure: Serialize;
}

/// `<fmiModelDescription>` of either version.
#[derive(Serialize)]
#[serde(rename = "fmiModelDescription", bound = "")]
pub struct ModelDescription<V: Version> {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    pub model_name: &'static str,
    /// FMI 2.0 only.
    #[serde(rename = "@guid", skip_serializing_if = "Option::is_none")]
    pub guid: Option<String>,
    /// FMI 3.0 only: its name for the GUID.
    #[serde(
        rename = "@instantiationToken",
        skip_serializing_if = "Option::is_none"
    )]
    pub instantiation_token: Option<String>,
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
    /// FMI 2.0 only (FMI 3.0 asks the instance).
    #[serde(
        rename = "@numberOfEventIndicators",
        skip_serializing_if = "Option::is_none"
    )]
    pub event_indicators: Option<u32>,
    #[serde(rename = "ModelExchange")]
    pub model_exchange: V::ModelExchange,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: V::CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    pub units: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    pub types: V::TypeDefinitions,
    #[serde(rename = "LogCategories")]
    pub log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    pub default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    pub variables: V::ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub structure: V::ModelStructure,
}

/// FMI 2.0's forms of the elements that differ.
pub struct Fmi2;

impl Version for Fmi2 {
    type ModelExchange = ModelExchange;
    type CoSimulation = CoSimulation;
    type TypeDefinitions = TypeDefinitions;
    type ModelVariables = ModelVariables;
    type ModelStructure = ModelStructure;
}

#[derive(Serialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    pub needs_execution_tool: &'static str,
    #[serde(rename = "@completedIntegratorStepNotNeeded")]
    pub completed_integrator_step_not_needed: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    pub once_per_process: &'static str,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    pub no_memory_functions: &'static str,
    #[serde(rename = "@canGetAndSetFMUstate")]
    pub get_set_state: &'static str,
    #[serde(rename = "@canSerializeFMUstate")]
    pub serialize_state: &'static str,
    #[serde(rename = "@providesDirectionalDerivative")]
    pub directional_derivative: &'static str,
}

#[derive(Serialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    pub needs_execution_tool: &'static str,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    pub variable_step: &'static str,
    #[serde(rename = "@canInterpolateInputs")]
    pub interpolate_inputs: &'static str,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    pub asynchronous: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    pub once_per_process: &'static str,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    pub no_memory_functions: &'static str,
    #[serde(rename = "@canGetAndSetFMUstate")]
    pub get_set_state: &'static str,
    #[serde(rename = "@canSerializeFMUstate")]
    pub serialize_state: &'static str,
    #[serde(rename = "@providesDirectionalDerivative")]
    pub directional_derivative: &'static str,
}

#[derive(Serialize)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit")]
    pub units: Vec<Unit>,
}

#[derive(Serialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "BaseUnit")]
    pub base: BaseUnit,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Vec::is_empty")]
    pub display: Vec<DisplayUnit>,
}

#[derive(Serialize, Default)]
pub struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
}

#[derive(Serialize)]
pub struct DisplayUnit {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@factor")]
    pub factor: String,
}

#[derive(Serialize)]
pub struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    pub types: Vec<SimpleType>,
}

#[derive(Serialize)]
pub struct SimpleType {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@description")]
    pub description: &'static str,
    #[serde(rename = "Enumeration")]
    pub enumeration: EnumerationType,
}

#[derive(Serialize)]
pub struct EnumerationType {
    #[serde(rename = "Item")]
    pub items: Vec<Item>,
}

/// An enumeration item (`xs:int` in FMI 2.0, `xs:long` in FMI 3.0).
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
pub struct LogCategories {
    #[serde(rename = "Category")]
    pub categories: Vec<Category>,
}

/// A log category; FMI 3.0 rewords the description.
#[derive(Serialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@description")]
    pub description: Cow<'static, str>,
}

#[derive(Serialize)]
pub struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    pub start: String,
    #[serde(rename = "@stopTime")]
    pub stop: String,
    #[serde(rename = "@tolerance")]
    pub tolerance: String,
    #[serde(rename = "@stepSize")]
    pub step: String,
}

#[derive(Serialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    pub variables: Vec<ScalarVariable>,
}

/// The attributes of every variable (FMI 2.0's ScalarVariable, FMI 3.0's AbstractVariable).
#[derive(Serialize)]
pub struct Common {
    #[serde(rename = "@name")]
    pub name: &'static str,
    #[serde(rename = "@valueReference")]
    pub vr: u32,
    #[serde(rename = "@description")]
    pub description: Cow<'static, str>,
    #[serde(rename = "@causality")]
    pub causality: &'static str,
    #[serde(rename = "@variability")]
    pub variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    pub initial: Option<&'static str>,
}

/// FMI 2.0: the type is a child element; FMI 3.0 names the variable element by its type.
#[derive(Serialize)]
pub struct ScalarVariable {
    #[serde(flatten)]
    pub common: Common,
    #[serde(rename = "$value")]
    pub ty: TypeElement,
}

#[derive(Serialize)]
pub enum TypeElement {
    Real(RealAttributes),
    Integer(IntegerAttributes),
    Boolean(Start),
    Enumeration(EnumerationAttributes),
}

#[derive(Serialize)]
pub struct RealAttributes {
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
    /// The state this is the derivative of: its index (FMI 2.0) or value reference (FMI 3.0).
    #[serde(rename = "@derivative", skip_serializing_if = "Option::is_none")]
    pub derivative: Option<u32>,
}

#[derive(Serialize)]
pub struct IntegerAttributes {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Serialize)]
pub struct Start {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Serialize)]
pub struct EnumerationAttributes {
    #[serde(rename = "@declaredType")]
    pub declared_type: &'static str,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Serialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs")]
    pub outputs: Unknowns,
    #[serde(rename = "Derivatives")]
    pub derivatives: Unknowns,
    #[serde(rename = "InitialUnknowns")]
    pub initial_unknowns: Unknowns,
}

#[derive(Serialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown")]
    pub unknowns: Vec<Unknown>,
}

/// An entry of `<ModelStructure>`, FMI 2.0: the variable by its index (1-based).
#[derive(Serialize)]
pub struct Unknown {
    #[serde(rename = "@index")]
    pub index: u32,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    pub dependencies: Option<String>,
}
