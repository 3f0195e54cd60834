//! Precision motion stage with LuGre friction, with (System beta) and without (System alpha) a
//! friction isolator, after "Friction Induced Instability and Vibration in a Precision Motion Stage
//! with a Friction Isolator" (Wang, Dong, Barry, Okwudire).
//!
//! Layers, from the bottom: [`model`] (the paper's equations), [`ode`] (the contract between a
//! system and an integrator), [`solver`] (integrators), [`analysis`] (linear stability),
//! [`instance`] (the FMI state machine and variable table, safe Rust) and the exported C
//! functions of FMI 2.0 (`fmi2`, feature `fmi2`) and FMI 3.0 (`fmi3`, feature `fmi3`). Both
//! features are on by default; each FMU's binary is built with only its own (fmu-build).

#![deny(unsafe_code)]

pub mod analysis;
#[cfg(any(feature = "fmi2", feature = "fmi3"))]
#[allow(unsafe_code)]
mod ffi;
#[cfg(feature = "fmi2")]
#[allow(unsafe_code)]
pub mod fmi2;
#[cfg(feature = "fmi3")]
#[allow(unsafe_code)]
pub mod fmi3;
pub mod instance;
mod math;
pub mod model;
pub mod ode;
pub mod solver;
