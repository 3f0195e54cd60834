//! The FMI 2.0 C interface: every function of `fmi2Functions.h` (common, Co-Simulation and Model
//! Exchange). All `unsafe` code of the crate is here, in [`crate::fmi3`] and in the helpers both
//! share ([`crate::ffi`]). Each entry point checks its pointers, converts them to slices, catches
//! panics, and calls one method of [`crate::instance::Instance`].

pub mod exports;
pub mod types;

pub use exports::*;
