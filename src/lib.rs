//! Precision motion stage with LuGre friction, with (System beta) and without (System alpha) a
//! friction isolator, after "Friction Induced Instability and Vibration in a Precision Motion Stage
//! with a Friction Isolator" (Wang, Dong, Barry, Okwudire).
//!
//! Layers, from the bottom: [`model`] (the paper's equations), [`ode`] (the contract between a
//! system and an integrator), [`solver`] (integrators), [`analysis`] (linear stability),
//! [`instance`] (the FMI 2.0 state machine and variable table, safe Rust) and [`fmi2`] (the
//! exported C functions).

#![deny(unsafe_code)]

pub mod analysis;
#[allow(unsafe_code)]
pub mod fmi2;
pub mod instance;
mod math;
pub mod model;
pub mod ode;
pub mod solver;
