//! The FMI 3.0 C interface: every function of `fmi3Functions.h` (3.0.2). Like [`crate::fmi2`],
//! each entry point checks its pointers, converts them to slices, catches panics, and calls one
//! method of [`crate::instance::Instance`] (the FMI 3.0 ones are in
//! [`crate::instance::v3`]). Opaque handles and argument checks as in FMI 2.0, from
//! [`crate::ffi`].

pub mod exports;
pub mod types;

pub use exports::*;
