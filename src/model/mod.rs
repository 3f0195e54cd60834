//! The paper's physics as pure functions: LuGre friction, the isolator coupling, the PID
//! controller with feedforward, the reference, and Systems alpha and beta. Knows nothing of FMI or
//! integrators.

pub mod lugre;
pub mod params;
pub mod stage;

pub use lugre::{FrictionEval, LuGre};
pub use params::{Bound, Options, ParamError, Params, ReferenceSource, UnknownParam, PARAM_BOUNDS};
pub use stage::{Alpha, Beta, InputSignal, Inputs, Outputs, Reference, Stage, StageModel, System};
