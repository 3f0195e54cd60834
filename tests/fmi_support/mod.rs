//! Shared helpers of the tests that drive the exported FMI functions directly.
#![allow(dead_code, unused_imports)]

use std::ffi::CString;

#[path = "../fmi_common/mod.rs"]
pub mod common;
pub mod ffi;
pub mod recorder;

pub use common::*;
pub use ffi::*;
pub use motion_stage::fmi2::types::*;
pub use motion_stage::instance::model_description::guid;
pub use motion_stage::instance::variables::*;
pub use motion_stage::model::System;
pub use recorder::LogRecorder;

pub const OK: fmi2Status = fmi2OK;
pub const ERR: fmi2Status = fmi2Error;

/// An instance with its recorder (kept alive as long as the instance).
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<LogRecorder>,
    pub system: System,
}

impl Fmu {
    pub fn new(system: System, kind: fmi2Type) -> Self {
        let log = LogRecorder::new();
        let cb = log.callbacks();
        let name = CString::new("inst").unwrap();
        let g = CString::new(guid(system)).unwrap();
        let c = fmi2Instantiate(name.as_ptr(), kind, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null(), "instantiate failed: {:?}", log.records());
        Self { c, log, system }
    }

    pub fn cs(system: System) -> Self {
        Self::new(system, fmi2CoSimulation)
    }

    pub fn me(system: System) -> Self {
        Self::new(system, fmi2ModelExchange)
    }

    /// setupExperiment(start 0, no stop), enter and exit initialization.
    pub fn init(&self) {
        assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(self.c), OK);
        assert_eq!(
            fmi2ExitInitializationMode(self.c),
            OK,
            "{:?}",
            self.log.records()
        );
    }

    pub fn real(&self, vr: u32) -> f64 {
        let mut v = [0.0];
        assert_eq!(
            fmi2GetReal(self.c, [vr].as_ptr(), 1, v.as_mut_ptr()),
            OK,
            "{:?}",
            self.log.records()
        );
        v[0]
    }

    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(
            fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()),
            OK,
            "{:?}",
            self.log.records()
        );
        v
    }

    pub fn set_real(&self, vr: u32, value: f64) -> fmi2Status {
        fmi2SetReal(self.c, [vr].as_ptr(), 1, [value].as_ptr())
    }

    pub fn boolean(&self, vr: u32) -> bool {
        let mut v = [0];
        assert_eq!(fmi2GetBoolean(self.c, [vr].as_ptr(), 1, v.as_mut_ptr()), OK);
        v[0] != 0
    }

    pub fn set_integer(&self, vr: u32, value: i32) -> fmi2Status {
        fmi2SetInteger(self.c, [vr].as_ptr(), 1, [value].as_ptr())
    }

    pub fn set_boolean(&self, vr: u32, value: bool) -> fmi2Status {
        fmi2SetBoolean(self.c, [vr].as_ptr(), 1, [value as fmi2Boolean].as_ptr())
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        fmi2DoStep(self.c, t, h, 1)
    }

    /// The error messages logged since the last call.
    pub fn errors(&self) -> Vec<String> {
        self.log
            .take()
            .into_iter()
            .filter(|r| r.status == fmi2Error)
            .map(|r| r.message)
            .collect()
    }

    /// Asserts that exactly the last call logged an error containing every `needle`.
    pub fn expect_error(&self, needles: &[&str]) {
        expect_last_error(&self.errors(), needles);
    }

    pub fn n_states(&self) -> usize {
        self.system.n_states()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        fmi2FreeInstance(self.c);
    }
}
