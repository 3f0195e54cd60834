//! The paper's physics as pure functions: LuGre friction, the isolator coupling, the PID
//! controller with feedforward, the reference, and Systems alpha and beta. Knows nothing of FMI or
//! integrators.

pub mod lugre;
pub mod params;
pub mod signals;
pub mod stage;

pub use lugre::{FrictionEval, LuGre};
pub use params::{
    Bound, Options, ParamError, ParamId, ParamSpec, Params, ReferenceSource, UnknownParam, PARAMS,
};
pub use signals::{InputVar, OutputVar, StateVar, ALPHA_STATES, BETA_STATES};
pub use stage::{
    Alpha, Beta, InputSignal, Inputs, OutputJacobian, Outputs, Reference, Stage, StageModel, System,
};
