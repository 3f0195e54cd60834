//! What the tests of the FMI 2.0 and FMI 3.0 exports share: the systems and their value
//! references, the log records, the error assertion and the golden model descriptions.
#![allow(dead_code)]

use std::ffi::{c_char, CStr};
use std::path::Path;
use std::sync::Mutex;

use motion_stage::instance::model_description::model_identifier;
use motion_stage::instance::variables::*;
use motion_stage::model::System;

pub const SYSTEMS: [System; 2] = [System::Alpha, System::Beta];

/// The state value references of `system` in state order.
pub fn state_vrs(system: System) -> Vec<u32> {
    match system {
        System::Alpha => vec![VR_Q_T, VR_V_T, VR_Z, VR_E_INT],
        System::Beta => vec![VR_Q_T, VR_Q_B, VR_V_T, VR_V_B, VR_Z, VR_E_INT],
    }
}

pub fn derivative_vrs(system: System) -> Vec<u32> {
    match system {
        System::Alpha => vec![VR_DER_Q_T, VR_DER_V_T, VR_DER_Z, VR_DER_E_INT],
        System::Beta => vec![
            VR_DER_Q_T,
            VR_DER_Q_B,
            VR_DER_V_T,
            VR_DER_V_B,
            VR_DER_Z,
            VR_DER_E_INT,
        ],
    }
}

/// The non-state outputs of `system` in OutputVar order.
pub fn output_vrs(system: System) -> Vec<u32> {
    let all = [
        VR_R_REF,
        VR_E,
        VR_E_DOT,
        VR_E_B,
        VR_F_FRICTION,
        VR_F_FI,
        VR_F_CONTROL,
    ];
    all.into_iter()
        .filter(|&vr| system == System::Beta || (vr != VR_E_B && vr != VR_F_FI))
        .collect()
}

/// A C string from the FMU; NULL is empty.
pub fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The records a logger callback collects (it may be called from any thread).
#[derive(Debug)]
pub struct Records<R>(Mutex<Vec<R>>);

impl<R> Default for Records<R> {
    fn default() -> Self {
        Self(Mutex::new(Vec::new()))
    }
}

impl<R: Clone> Records<R> {
    pub fn push(&self, r: R) {
        if let Ok(mut v) = self.0.lock() {
            v.push(r);
        }
    }

    /// The records so far, emptying the list.
    pub fn take(&self) -> Vec<R> {
        self.0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    pub fn all(&self) -> Vec<R> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

/// Asserts that the last of `errors` (the messages a call logged) contains every `needle`.
pub fn expect_last_error(errors: &[String], needles: &[&str]) {
    assert!(!errors.is_empty(), "no error logged, expected {needles:?}");
    let last = errors.last().unwrap();
    for n in needles {
        assert!(last.contains(n), "error {last:?} does not mention {n:?}");
    }
}

/// Asserts that the checked-in `<dir>/<model identifier>.xml` of each system is exactly
/// `generated(system)`.
pub fn assert_checked_in(dir: &str, generated: fn(System) -> String) {
    for s in SYSTEMS {
        let id = model_identifier(s);
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(dir)
            .join(format!("{id}.xml"));
        let file = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            file == generated(s),
            "{dir}/{id}.xml is out of date: run `cargo run --release -p fmu-build`"
        );
    }
}

/// Asserts that `id` is a UUID in braces: `{8-4-4-4-12}` hexadecimal digits.
pub fn assert_braced_uuid(id: &str) {
    assert_eq!(id.len(), 38, "{id}");
    let parts: Vec<&str> = id
        .trim_matches(|c| c == '{' || c == '}')
        .split('-')
        .collect();
    assert_eq!(
        parts.iter().map(|p| p.len()).collect::<Vec<_>>(),
        vec![8, 4, 4, 4, 12],
        "{id}"
    );
    assert!(
        parts
            .iter()
            .all(|p| p.chars().all(|c| c.is_ascii_hexdigit())),
        "{id}"
    );
}
