//! Shared helpers of the tests that drive the exported FMI 3.0 functions directly: an instance
//! with a recording logger, typed getters and setters, and a Co-Simulation run.
#![allow(dead_code, unused_imports)]

use std::ffi::CString;
use std::ptr;

#[path = "../fmi_common/mod.rs"]
pub mod common;

pub use common::*;
pub use motion_stage::fmi3::types::*;
pub use motion_stage::fmi3::*;
pub use motion_stage::instance::model_description::{instantiation_token, VR_TIME};
pub use motion_stage::instance::variables::*;
pub use motion_stage::model::System;

/// One log call as the importer saw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub env: usize,
    pub status: fmi3Status,
    pub category: String,
    pub message: String,
}

/// Collects log calls; its address is the instanceEnvironment.
#[derive(Debug, Default)]
pub struct Recorder {
    records: Records<Record>,
}

pub unsafe extern "C" fn record(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the address of a live Recorder.
    let rec = unsafe { &*(env as *const Recorder) };
    let entry = Record {
        env: env as usize,
        status,
        category: text(category),
        message: text(message),
    };
    rec.records.push(entry);
}

impl Recorder {
    pub fn env(&self) -> fmi3InstanceEnvironment {
        self as *const Self as *mut std::ffi::c_void
    }
    pub fn take(&self) -> Vec<Record> {
        self.records.take()
    }
}

pub const OK: fmi3Status = fmi3OK;
pub const ERR: fmi3Status = fmi3Error;

/// An FMI 3.0 instance with its recorder (kept alive as long as the instance).
pub struct Fmu3 {
    pub c: fmi3Instance,
    pub log: Box<Recorder>,
    pub system: System,
}

impl Fmu3 {
    pub fn new(system: System, cs: bool) -> Self {
        let log = Box::<Recorder>::default();
        let name = CString::new("inst").unwrap();
        let token = CString::new(instantiation_token(system)).unwrap();
        let c = unsafe {
            if cs {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    ptr::null(),
                    0,
                    0,
                    0,
                    0,
                    ptr::null(),
                    0,
                    log.env(),
                    Some(record),
                    None,
                )
            } else {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    ptr::null(),
                    0,
                    0,
                    log.env(),
                    Some(record),
                )
            }
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", log.take());
        Self { c, log, system }
    }

    pub fn cs(system: System) -> Self {
        Self::new(system, true)
    }

    pub fn me(system: System) -> Self {
        Self::new(system, false)
    }

    /// Enter (start 0, no stop) and exit initialization.
    pub fn init(&self) {
        assert_eq!(fmi3EnterInitializationMode(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(
            fmi3ExitInitializationMode(self.c),
            OK,
            "{:?}",
            self.log.take()
        );
    }

    pub fn get_f64(&self, vrs: &[u32], out: &mut [f64]) -> fmi3Status {
        unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) }
    }

    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(self.get_f64(vrs, &mut v), OK, "{:?}", self.log.take());
        v
    }

    pub fn real(&self, vr: u32) -> f64 {
        self.reals(&[vr])[0]
    }

    pub fn set_real(&self, vr: u32, value: f64) -> fmi3Status {
        unsafe { fmi3SetFloat64(self.c, [vr].as_ptr(), 1, [value].as_ptr(), 1) }
    }

    pub fn set_int64(&self, vr: u32, value: i64) -> fmi3Status {
        unsafe { fmi3SetInt64(self.c, [vr].as_ptr(), 1, [value].as_ptr(), 1) }
    }

    pub fn int64(&self, vr: u32) -> i64 {
        let mut v = [0i64];
        assert_eq!(
            unsafe { fmi3GetInt64(self.c, [vr].as_ptr(), 1, v.as_mut_ptr(), 1) },
            OK,
            "{:?}",
            self.log.take()
        );
        v[0]
    }

    pub fn set_int32(&self, vr: u32, value: i32) -> fmi3Status {
        unsafe { fmi3SetInt32(self.c, [vr].as_ptr(), 1, [value].as_ptr(), 1) }
    }

    pub fn int32(&self, vr: u32) -> i32 {
        let mut v = [0i32];
        assert_eq!(
            unsafe { fmi3GetInt32(self.c, [vr].as_ptr(), 1, v.as_mut_ptr(), 1) },
            OK,
            "{:?}",
            self.log.take()
        );
        v[0]
    }

    pub fn boolean(&self, vr: u32) -> bool {
        let mut v = [7u8];
        assert_eq!(
            unsafe { fmi3GetBoolean(self.c, [vr].as_ptr(), 1, v.as_mut_ptr(), 1) },
            OK
        );
        assert!(v[0] <= 1, "fmi3Boolean is 0 or 1");
        v[0] == 1
    }

    pub fn set_boolean(&self, vr: u32, value: u8) -> fmi3Status {
        unsafe { fmi3SetBoolean(self.c, [vr].as_ptr(), 1, [value].as_ptr(), 1) }
    }

    /// One fmi3DoStep; its status and lastSuccessfulTime, with the other outputs checked.
    pub fn step(&self, t: f64, h: f64) -> (fmi3Status, f64) {
        let (mut ev, mut term, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
        let s = unsafe { fmi3DoStep(self.c, t, h, 1, &mut ev, &mut term, &mut early, &mut last) };
        assert_eq!((ev, term, early), (0, 0, 0), "no events, no early return");
        (s, last)
    }

    /// The error messages logged since the last call.
    pub fn errors(&self) -> Vec<String> {
        self.log
            .take()
            .into_iter()
            .filter(|r| r.status == fmi3Error)
            .map(|r| r.message)
            .collect()
    }

    /// Asserts that the last call logged an error containing every `needle`.
    pub fn expect_error(&self, needles: &[&str]) {
        expect_last_error(&self.errors(), needles);
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        fmi3FreeInstance(self.c);
    }
}
