//! Bad calls: each is a logged fmi2Error naming the variable or value, and the instance stays
//! usable (a rejected call changes nothing).

mod fmi_support;
use fmi_support::*;

use std::ptr;

fn usable_cs(f: &Fmu, t: f64) {
    assert_eq!(
        f.step(t, 1e-3),
        OK,
        "instance not usable: {:?}",
        f.log.records()
    );
}

#[test]
fn unknown_value_reference() {
    let f = Fmu::cs(System::Alpha);
    f.init();
    let mut v = [0.0];
    assert_eq!(fmi2GetReal(f.c, [999].as_ptr(), 1, v.as_mut_ptr()), ERR);
    f.expect_error(&["fmi2GetReal", "unknown valueReference 999"]);
    assert_eq!(f.set_real(VR_K_FI, 1.0), ERR, "k_FI is beta only");
    f.expect_error(&["unknown valueReference 9"]);
    // Wrong type.
    assert_eq!(
        fmi2GetReal(f.c, [VR_SOLVER].as_ptr(), 1, v.as_mut_ptr()),
        ERR
    );
    f.expect_error(&["solver", "Enumeration"]);
    let mut b = [0];
    assert_eq!(
        fmi2GetBoolean(f.c, [VR_Q_T].as_ptr(), 1, b.as_mut_ptr()),
        ERR
    );
    f.expect_error(&["q_t", "Real"]);
    assert_eq!(
        fmi2GetString(f.c, [1].as_ptr(), 1, [ptr::null()].as_mut_ptr()),
        ERR
    );
    f.expect_error(&["no String variables"]);
    usable_cs(&f, 0.0);
}

#[test]
fn null_arrays_with_nonzero_length() {
    let f = Fmu::cs(System::Beta);
    f.init();
    assert_eq!(fmi2GetReal(f.c, ptr::null(), 2, [0.0; 2].as_mut_ptr()), ERR);
    f.expect_error(&["fmi2GetReal", "vr is NULL", "2"]);
    assert_eq!(fmi2GetReal(f.c, [VR_Q_T].as_ptr(), 1, ptr::null_mut()), ERR);
    f.expect_error(&["value is NULL"]);
    assert_eq!(fmi2SetReal(f.c, ptr::null(), 1, [1.0].as_ptr()), ERR);
    f.expect_error(&["fmi2SetReal", "vr is NULL"]);
    // NULL with length 0 is fine.
    assert_eq!(fmi2GetReal(f.c, ptr::null(), 0, ptr::null_mut()), OK);
    assert_eq!(fmi2SetContinuousStates(f.c, ptr::null(), 6), ERR);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(f.c, ptr::null_mut()), ERR);
    assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
    assert_eq!(fmi2SerializedFMUstateSize(f.c, st, ptr::null_mut()), ERR);
    assert_eq!(fmi2SetFMUstate(f.c, ptr::null_mut()), ERR);
    assert_eq!(fmi2FreeFMUstate(f.c, &mut st), OK);
    usable_cs(&f, 0.0);
}

#[test]
fn null_component_and_free_null() {
    fmi2FreeInstance(ptr::null_mut());
    assert_eq!(fmi2DoStep(ptr::null_mut(), 0.0, 1e-3, 1), ERR);
    assert_eq!(
        fmi2GetReal(ptr::null_mut(), [1].as_ptr(), 1, [0.0].as_mut_ptr()),
        ERR
    );
    assert_eq!(fmi2Reset(ptr::null_mut()), ERR);
    assert_eq!(fmi2Terminate(ptr::null_mut()), ERR);
    assert_eq!(fmi2SetDebugLogging(ptr::null_mut(), 1, 0, ptr::null()), ERR);
}

#[test]
fn nan_and_inf_values_are_rejected() {
    let f = Fmu::cs(System::Beta);
    f.init();
    assert_eq!(f.set_real(VR_F_EXT, f64::NAN), ERR);
    f.expect_error(&["F_ext", "NaN", "finite"]);
    assert_eq!(f.set_real(VR_R, f64::INFINITY), ERR);
    f.expect_error(&["r (valueReference 21)", "inf"]);
    assert_eq!(f.real(VR_F_EXT), 0.0);
    assert_eq!(f.set_real(VR_K_P, f64::NAN), ERR);
    f.expect_error(&["k_p", "NaN"]);
    let st =
        fmi2SetRealInputDerivatives(f.c, [VR_R].as_ptr(), 1, [1].as_ptr(), [f64::NAN].as_ptr());
    assert_eq!(st, ERR);
    f.expect_error(&["derivative of", "r (valueReference 21)"]);
    usable_cs(&f, 0.0);
}

#[test]
fn parameters_out_of_range() {
    let f = Fmu::cs(System::Beta);
    assert_eq!(f.set_real(VR_M_T, -1.0), ERR);
    f.expect_error(&["m_t = -1", "> 0"]);
    assert_eq!(f.set_real(VR_M_T, 0.0), ERR, "strict: min=0 is exclusive");
    f.expect_error(&["m_t = 0", "> 0"]);
    assert_eq!(f.set_real(VR_SIGMA_1, -1e-3), ERR);
    f.expect_error(&["sigma_1", ">= 0"]);
    assert_eq!(f.set_real(VR_SIGMA_1, 0.0), OK);
    assert_eq!(f.set_real(VR_REL_TOL, 0.5), ERR);
    f.expect_error(&["rel_tol (valueReference 19) = 0.5", "<= 0.1"]);
    assert_eq!(f.set_real(VR_MAX_STEP, -1.0), ERR);
    assert_eq!(f.set_integer(VR_SOLVER, 0), ERR);
    f.expect_error(&["solver", "1 = auto"]);
    assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 3), ERR);
    f.expect_error(&["reference_source (valueReference 15) = 3", "2 = external"]);
    // A rejected array set changes nothing, also the valid values before the bad one.
    let st = fmi2SetReal(f.c, [VR_M_B, VR_M_T].as_ptr(), 2, [0.7, -2.0].as_ptr());
    assert_eq!(st, ERR);
    // f_S < f_C is found at exitInitializationMode, which can then be retried.
    assert_eq!(f.set_real(VR_F_S, 4.0), OK);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(f.real(VR_M_B), 0.5);
    assert_eq!(fmi2ExitInitializationMode(f.c), ERR);
    f.expect_error(&["f_S = 4", ">= f_C (5.1)"]);
    assert_eq!(f.set_real(VR_F_S, 6.5), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    usable_cs(&f, 0.0);
    // After initialization a retuned gain is validated too, and rejected atomically.
    let st = fmi2SetReal(f.c, [VR_K_I, VR_K_P].as_ptr(), 2, [5e5, -1.0].as_ptr());
    assert_eq!(st, ERR);
    f.expect_error(&["k_p = -1"]);
    assert_eq!(f.real(VR_K_I), 1e6);
}

#[test]
fn fixed_parameter_after_initialization() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        f.init();
        assert_eq!(f.set_real(VR_M_T, 2.0), ERR);
        f.expect_error(&[
            "m_t",
            "fixed parameter",
            "before fmi2ExitInitializationMode",
        ]);
        assert_eq!(f.real(VR_M_T), 1.0);
        assert_eq!(f.set_boolean(VR_USE_FEEDFORWARD, false), ERR);
        f.expect_error(&["use_feedforward"]);
        assert_eq!(f.set_integer(VR_SOLVER, 2), ERR);
        assert_eq!(f.set_real(VR_Q_T, 1.0), ERR);
        f.expect_error(&["q_t", "state"]);
        assert_eq!(f.set_real(VR_E, 1.0), ERR);
        f.expect_error(&["e (valueReference 52)", "cannot be set"]);
        assert_eq!(f.set_real(VR_LAMBDA_MAX, 1.0), ERR);
        f.expect_error(&["calculated parameter"]);
        assert_eq!(f.set_real(VR_K_P, 3e4), OK, "tunable between steps");
        usable_cs(&f, 0.0);
    }
}

#[test]
fn wrong_communication_point_bad_step_and_stop_time() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.0105), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    assert_eq!(f.step(0.5, 1e-3), ERR);
    f.expect_error(&["currentCommunicationPoint = 0.5", "time 0"]);
    assert_eq!(f.step(0.0, 0.0), ERR);
    f.expect_error(&["communicationStepSize = 0", "> 0"]);
    assert_eq!(f.step(0.0, -1e-3), ERR);
    assert_eq!(f.step(0.0, f64::NAN), ERR);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 1e-3), OK);
        t += 1e-3;
    }
    // A tiny mismatch of the communication point from accumulated rounding is accepted.
    assert_eq!(f.step(t * (1.0 + 1e-13), 5e-4), OK);
    t += 5e-4;
    // Now at the stop time: one more step is past it.
    assert_eq!(f.step(t, 1e-3), ERR);
    f.expect_error(&["stopTime = 0.0105"]);
    let mut ts = 0.0;
    assert_eq!(fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut ts), OK);
    assert!((ts - 0.0105).abs() < 1e-12);
}

#[test]
fn last_step_may_end_a_hair_past_stop_time() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.3), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    let mut t = 0.0;
    for _ in 0..3 {
        assert_eq!(f.step(t, 0.1), OK);
        t += 0.1; // 0.30000000000000004 after three steps
    }
    assert!(t > 0.3);
}

#[test]
fn calls_in_the_wrong_state() {
    let f = Fmu::cs(System::Beta);
    let mut v = [0.0];
    assert_eq!(fmi2GetReal(f.c, [VR_Q_T].as_ptr(), 1, v.as_mut_ptr()), ERR);
    f.expect_error(&["fmi2GetReal", "Illegal call sequence"]);
    assert_eq!(f.step(0.0, 1e-3), ERR);
    f.expect_error(&["fmi2DoStep: Illegal call sequence"]);
    assert_eq!(fmi2ExitInitializationMode(f.c), ERR);
    assert_eq!(fmi2Terminate(f.c), ERR);
    assert_eq!(fmi2GetDerivatives(f.c, v.as_mut_ptr(), 1), ERR);
    f.expect_error(&["not available"]);
    f.init();
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), ERR);
    assert_eq!(fmi2EnterInitializationMode(f.c), ERR);
    usable_cs(&f, 0.0);
    assert_eq!(fmi2Terminate(f.c), OK);
    assert_eq!(f.real(VR_Q_T), f.real(VR_Q_T));
    assert_eq!(fmi2Reset(f.c), OK);
    f.init();
    usable_cs(&f, 0.0);
}

#[test]
fn non_finite_result_is_an_error_with_last_successful_time_kept() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(f.set_boolean(VR_USE_INTERNAL_CONTROLLER, false), OK);
    f.init();
    for k in 0..3 {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let q = f.real(VR_Q_T);
    // A finite but absurd force overflows the state.
    assert_eq!(f.set_real(VR_F_EXT, 1e308), OK);
    assert_eq!(f.step(3e-3, 1e-3), ERR);
    f.expect_error(&["fmi2DoStep", "last successful time 0.003"]);
    let mut t = 0.0;
    assert_eq!(fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t), OK);
    assert!((t - 3e-3).abs() < 1e-15);
    assert_eq!(f.real(VR_Q_T), q, "values stay at the last successful time");
    let mut s = 0;
    assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), OK);
    assert_eq!(s, fmi2Error);
    // Only getting, reset and free are meaningful now; terminate answers with an error.
    assert_eq!(f.step(4e-3, 1e-3), ERR);
    assert_eq!(fmi2Terminate(f.c), ERR);
    assert_eq!(fmi2Reset(f.c), OK);
    f.init();
    usable_cs(&f, 0.0);
}

#[test]
fn percent_signs_are_escaped_for_the_printf_logger() {
    let f = Fmu::cs(System::Alpha);
    let cat = std::ffi::CString::new("100%sure").unwrap();
    assert_eq!(fmi2SetDebugLogging(f.c, 1, 1, [cat.as_ptr()].as_ptr()), ERR);
    let rec = f.log.take();
    let last = rec.last().unwrap();
    assert!(last.raw.contains("100%%sure"), "{}", last.raw);
    assert!(last.message.contains("100%sure"));
    // Known categories work; logCalls then reports calls.
    let calls = std::ffi::CString::new("logCalls").unwrap();
    assert_eq!(
        fmi2SetDebugLogging(f.c, 1, 1, [calls.as_ptr()].as_ptr()),
        OK
    );
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
    let rec = f.log.take();
    assert!(rec
        .iter()
        .any(|r| r.category == "logCalls" && r.message == "fmi2SetupExperiment"));
    assert!(rec
        .iter()
        .all(|r| r.env == f.log.env() && r.instance == "inst"));
}

#[test]
fn errors_are_logged_with_logging_off() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(fmi2SetDebugLogging(f.c, 0, 0, ptr::null()), OK);
    assert_eq!(f.step(0.0, 1e-3), ERR);
    f.expect_error(&["Illegal call sequence"]);
}
