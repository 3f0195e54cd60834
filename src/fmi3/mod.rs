//! The FMI 3.0 C interface: every function of `fmi3Functions.h` (3.0.2). Like [`crate::fmi2`],
//! each entry point checks its pointers, converts them to slices, catches panics, and calls one
//! method of [`crate::instance::Instance`] (the FMI 3.0 ones are in
//! [`crate::instance::v3`]). Opaque handles as in FMI 2.0, from the same registry code.

pub mod exports;
/// The registry of FMI 2.0, compiled again for this interface's own instances and states (so
/// that either interface builds without the other).
#[allow(clippy::duplicate_mod)]
#[path = "../fmi2/handles.rs"]
pub mod handles;
pub mod types;

pub use exports::*;
