//! The FMI 3.0 C interface through its exported functions: Co-Simulation bit-identical with
//! FMI 2.0 at the same settings, Model Exchange and both derivative functions against the FMI
//! 2.0 layer's analytic Jacobian, the typed access, FMU states, and bad input (a logged error
//! naming what is wrong, and an instance that still works).

mod fmi3_support;
// Both support modules load their shared part, fmi_common, each as its own module.
#[allow(clippy::duplicate_mod)]
mod fmi_support;

use fmi3_support::*;
use std::ffi::CString;
use std::ptr;

const LIMIT_CYCLE: [(u32, f64); 3] = [(VR_K_P, 6.5e5), (VR_K_I, 1e6), (VR_K_D, 20.0)];

/// The states and outputs after each of `n` steps of `h` through FMI 3.0.
fn run3(s: System, params: &[(u32, f64)], solver: i64, n: usize, h: f64) -> Vec<Vec<f64>> {
    let f = Fmu3::cs(s);
    for &(vr, v) in params {
        assert_eq!(f.set_real(vr, v), OK);
    }
    assert_eq!(f.set_int64(VR_SOLVER, solver), OK);
    f.init();
    let vrs: Vec<u32> = state_vrs(s).into_iter().chain(output_vrs(s)).collect();
    let mut out = Vec::new();
    for k in 0..n {
        let t = k as f64 * h;
        let (st, last) = f.step(t, h);
        assert_eq!(st, OK, "{:?}", f.log.take());
        assert_eq!(last, t + h, "lastSuccessfulTime is the end of the step");
        out.push(f.reals(&vrs));
    }
    out
}

/// The same through FMI 2.0.
fn run2(s: System, params: &[(u32, f64)], solver: i32, n: usize, h: f64) -> Vec<Vec<f64>> {
    let f = fmi_support::Fmu::cs(s);
    for &(vr, v) in params {
        assert_eq!(f.set_real(vr, v), fmi_support::OK);
    }
    assert_eq!(f.set_integer(VR_SOLVER, solver), fmi_support::OK);
    f.init();
    let vrs: Vec<u32> = state_vrs(s).into_iter().chain(output_vrs(s)).collect();
    (0..n)
        .map(|k| {
            assert_eq!(f.step(k as f64 * h, h), fmi_support::OK);
            f.reals(&vrs)
        })
        .collect()
}

fn bits(v: &[Vec<f64>]) -> Vec<Vec<u64>> {
    v.iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

#[test]
fn co_simulation_is_bit_identical_to_fmi2_for_both_scenarios_and_solvers() {
    for s in SYSTEMS {
        for params in [&[][..], &LIMIT_CYCLE[..]] {
            for solver in 1..=3 {
                let a = run3(s, params, solver, 300, 1e-3);
                let b = run2(s, params, solver as i32, 300, 1e-3);
                assert_eq!(bits(&a), bits(&b), "{s:?} {params:?} solver {solver}");
                // The run moves: the check compares trajectories, not zeros.
                assert!(a.last().unwrap()[0] > 1e-3, "{s:?}: q_t after 0.3 s");
            }
        }
    }
}

#[test]
fn model_exchange_derivatives_and_partial_derivatives_match_fmi2() {
    for s in SYSTEMS {
        let n = s.n_states();
        let f = Fmu3::me(s);
        let g = fmi_support::Fmu::me(s);
        assert_eq!(
            f.set_real(VR_REFERENCE_SOURCE, 0.0),
            ERR,
            "an enumeration is no Float64"
        );
        f.expect_error(&["reference_source", "Enumeration", "fmi3GetInt64"]);
        f.init();
        g.init();
        let mut count = 0usize;
        assert_eq!(
            unsafe { fmi3GetNumberOfContinuousStates(f.c, &mut count) },
            OK
        );
        assert_eq!(count, n);
        assert_eq!(
            unsafe { fmi3GetNumberOfEventIndicators(f.c, &mut count) },
            OK
        );
        assert_eq!(count, 0);
        // Event Mode: no discrete states, no events.
        let mut flags = [9u8; 5];
        let mut next = f64::NAN;
        let [a, b, c, d, e] = &mut flags;
        assert_eq!(
            unsafe { fmi3UpdateDiscreteStates(f.c, a, b, c, d, e, &mut next) },
            OK
        );
        assert_eq!(flags, [0; 5]);
        assert_eq!(fmi3EnterContinuousTimeMode(f.c), OK);
        assert_eq!(
            fmi_support::fmi2EnterContinuousTimeMode(g.c),
            fmi_support::OK
        );
        let x: Vec<f64> = match s {
            System::Alpha => vec![1.1e-3, 0.012, 1.3e-6, 2e-4],
            System::Beta => vec![1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4],
        };
        for (vr, v) in [(VR_R, 1e-3), (VR_R_DOT, 0.01), (VR_F_EXT, 0.5)] {
            assert_eq!(f.set_real(vr, v), OK);
            assert_eq!(g.set_real(vr, v), fmi_support::OK);
        }
        assert_eq!(fmi3SetTime(f.c, 0.3), OK);
        assert_eq!(fmi_support::fmi2SetTime(g.c, 0.3), fmi_support::OK);
        assert_eq!(unsafe { fmi3SetContinuousStates(f.c, x.as_ptr(), n) }, OK);
        assert_eq!(
            fmi_support::fmi2SetContinuousStates(g.c, x.as_ptr(), n),
            fmi_support::OK
        );
        let mut d3 = vec![0.0; n];
        let mut d2 = vec![0.0; n];
        assert_eq!(
            unsafe { fmi3GetContinuousStateDerivatives(f.c, d3.as_mut_ptr(), n) },
            OK
        );
        assert_eq!(
            fmi_support::fmi2GetDerivatives(g.c, d2.as_mut_ptr(), n),
            fmi_support::OK
        );
        assert_eq!(d3, d2);
        assert!(d3.iter().any(|v| *v != 0.0));
        let mut xs = vec![0.0; n];
        assert_eq!(
            unsafe { fmi3GetContinuousStates(f.c, xs.as_mut_ptr(), n) },
            OK
        );
        assert_eq!(xs, x);
        let mut nom = vec![0.0; n];
        assert_eq!(
            unsafe { fmi3GetNominalsOfContinuousStates(f.c, nom.as_mut_ptr(), n) },
            OK
        );
        assert!(nom.iter().all(|v| *v > 0.0));
        assert_eq!(f.real(VR_TIME), 0.3, "the independent variable");

        // Directional derivatives: the FMI 2.0 layer's, for states and inputs as knowns.
        let unknowns: Vec<u32> = derivative_vrs(s).into_iter().chain(output_vrs(s)).collect();
        let knowns: Vec<u32> = state_vrs(s)
            .into_iter()
            .chain([VR_R, VR_R_DOT, VR_R_DDOT, VR_F_EXT])
            .collect();
        let seed: Vec<f64> = (0..knowns.len()).map(|k| 0.3 + k as f64).collect();
        let (nu, nk) = (unknowns.len(), knowns.len());
        let mut dir3 = vec![0.0; nu];
        let mut dir2 = vec![0.0; nu];
        let st = unsafe {
            fmi3GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                seed.as_ptr(),
                nk,
                dir3.as_mut_ptr(),
                nu,
            )
        };
        assert_eq!(st, OK, "{:?}", f.log.take());
        assert_eq!(
            fmi_support::fmi2GetDirectionalDerivative(
                g.c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                seed.as_ptr(),
                dir2.as_mut_ptr(),
            ),
            fmi_support::OK
        );
        assert_eq!(dir3, dir2);
        // Adjoint: w^T (J v) = (w^T J) v for any w, v.
        let w: Vec<f64> = (0..nu).map(|i| 1.0 - 0.1 * i as f64).collect();
        let mut adj = vec![0.0; nk];
        let st = unsafe {
            fmi3GetAdjointDerivative(
                f.c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                w.as_ptr(),
                nu,
                adj.as_mut_ptr(),
                nk,
            )
        };
        assert_eq!(st, OK, "{:?}", f.log.take());
        let lhs: f64 = w.iter().zip(&dir3).map(|(a, b)| a * b).sum();
        let rhs: f64 = adj.iter().zip(&seed).map(|(a, b)| a * b).sum();
        assert!(
            (lhs - rhs).abs() <= 1e-9 * lhs.abs().max(1.0),
            "{s:?}: {lhs} vs {rhs}"
        );
        // Each adjoint entry is a column of the FMI 2.0 Jacobian.
        for j in 0..nk {
            let mut e = vec![0.0; nk];
            e[j] = 1.0;
            let mut col = vec![0.0; nu];
            fmi_support::fmi2GetDirectionalDerivative(
                g.c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                e.as_ptr(),
                col.as_mut_ptr(),
            );
            let want: f64 = w.iter().zip(&col).map(|(a, b)| a * b).sum();
            assert_eq!(adj[j], want, "{s:?} known {}", knowns[j]);
        }
        // Wrong seed length: an error naming the expected lengths.
        let st = unsafe {
            fmi3GetAdjointDerivative(
                f.c,
                unknowns.as_ptr(),
                nu,
                knowns.as_ptr(),
                nk,
                w.as_ptr(),
                nu - 1,
                adj.as_mut_ptr(),
                nk,
            )
        };
        assert_eq!(st, ERR);
        f.expect_error(&["nSeed", &format!("expected nSeed = {nu}")]);
        let mut enter = 9u8;
        let mut term = 9u8;
        assert_eq!(
            unsafe { fmi3CompletedIntegratorStep(f.c, 1, &mut enter, &mut term) },
            OK
        );
        assert_eq!((enter, term), (0, 0));
        assert_eq!(fmi3EnterEventMode(f.c), OK);
        assert_eq!(fmi3Terminate(f.c), OK);
    }
}

#[test]
fn enumerations_are_int64_their_integer_forms_int32_and_booleans_bytes() {
    let f = Fmu3::cs(System::Beta);
    // Start values in Instantiated (FMI 3.0 allows gets there).
    assert_eq!(f.int64(VR_SOLVER), 1);
    assert_eq!(f.int32(VR_SOLVER_INT), 1);
    assert!(f.boolean(VR_USE_INTERNAL_CONTROLLER));
    assert_eq!(f.real(VR_M_T), 1.0);
    assert_eq!(f.set_int64(VR_SOLVER, 3), OK);
    assert_eq!(f.int32(VR_SOLVER_INT), 3, "both forms hold one value");
    assert_eq!(f.set_int64(VR_REFERENCE_SOURCE, 2), OK);
    assert_eq!(f.int32(VR_REFERENCE_SOURCE_INT), 2);
    // Any non-zero byte is true.
    assert_eq!(f.set_boolean(VR_USE_FEEDFORWARD, 0), OK);
    assert!(!f.boolean(VR_USE_FEEDFORWARD));
    assert_eq!(f.set_boolean(VR_USE_FEEDFORWARD, 0x80), OK);
    assert!(f.boolean(VR_USE_FEEDFORWARD));
    // Wrong types name the variable and the right function.
    assert_eq!(f.set_int32(VR_SOLVER, 2), ERR);
    f.expect_error(&["solver (valueReference 18)", "Enumeration", "fmi3SetInt32"]);
    assert_eq!(f.set_int64(VR_SOLVER_INT, 2), ERR);
    f.expect_error(&["solver_int", "Int32", "not Enumeration"]);
    assert_eq!(f.set_int64(VR_SOLVER, 1 << 40), ERR);
    f.expect_error(&["solver", "1099511627776", "1 = auto"]);
    assert_eq!(f.set_int64(VR_SOLVER, 4), ERR);
    f.expect_error(&["solver", "= 4", "3 = rodas5p"]);
    let mut v = [0f32];
    let st = unsafe { fmi3GetFloat32(f.c, [VR_M_T].as_ptr(), 1, v.as_mut_ptr(), 1) };
    assert_eq!(st, ERR);
    f.expect_error(&["m_t", "Float64, not Float32"]);
    let st = unsafe { fmi3GetUInt16(f.c, [999].as_ptr(), 1, ptr::null_mut(), 1) };
    assert_eq!(st, ERR);
    f.expect_error(&["999", "no UInt16 variables"]);
    let st = unsafe { fmi3GetString(f.c, ptr::null(), 0, ptr::null_mut(), 0) };
    assert_eq!(st, OK, "no value references: nothing to do");
    // nValues must equal nValueReferences (no arrays).
    let mut two = [0.0; 2];
    let st = f.get_f64(&[VR_M_T], &mut two);
    assert_eq!(st, ERR);
    f.expect_error(&["nValues = 2", "nValueReferences = 1"]);
    assert_eq!(f.set_real(VR_TIME, 1.0), ERR);
    f.expect_error(&["time", "independent"]);
    // Still usable: the options set above are in force after initialization.
    f.init();
    assert_eq!(f.int64(VR_SOLVER), 3);
    assert_eq!(f.step(0.0, 1e-3).0, OK);
}

#[test]
fn bad_input_is_logged_and_leaves_a_usable_instance() {
    for s in SYSTEMS {
        let f = Fmu3::cs(s);
        // Wrong call order: a step before initialization.
        assert_eq!(f.step(0.0, 1e-3).0, ERR);
        f.expect_error(&["fmi3DoStep", "Illegal call sequence", "Instantiated"]);
        assert_eq!(f.set_real(VR_K_P, f64::NAN), ERR);
        f.expect_error(&["k_p", "NaN", "finite"]);
        assert_eq!(f.set_real(VR_M_T, -1.0), ERR);
        f.expect_error(&["m_t", "-1"]);
        assert_eq!(f.set_real(777, 1.0), ERR);
        f.expect_error(&["unknown valueReference 777"]);
        let st = unsafe { fmi3SetFloat64(f.c, ptr::null(), 2, [1.0, 2.0].as_ptr(), 2) };
        assert_eq!(st, ERR);
        f.expect_error(&["valueReferences is NULL", "2"]);
        assert_eq!(fmi3ExitInitializationMode(f.c), ERR);
        f.expect_error(&["fmi3ExitInitializationMode", "Illegal call sequence"]);
        // Stop time before start time.
        assert_eq!(fmi3EnterInitializationMode(f.c, 0, 0.0, 1.0, 1, 0.5), ERR);
        f.expect_error(&["stopTime = 0.5", "startTime"]);
        f.init();
        // A fixed parameter after initialization; a step that does not start at the time.
        assert_eq!(f.set_real(VR_M_T, 2.0), ERR);
        f.expect_error(&["m_t", "fixed parameter", "fmi3ExitInitializationMode"]);
        assert_eq!(f.step(0.5, 1e-3).0, ERR);
        f.expect_error(&["currentCommunicationPoint = 0.5"]);
        let (mut a, mut b, mut c) = (0u8, 0u8, 0u8);
        let st = unsafe { fmi3DoStep(f.c, 0.0, 1e-3, 0, &mut a, &mut b, &mut c, ptr::null_mut()) };
        assert_eq!(st, ERR);
        f.expect_error(&["lastSuccessfulTime is NULL"]);
        // Out of range for a tunable gain (negative), then a valid retune.
        assert_eq!(f.set_real(VR_K_P, -5.0), ERR);
        f.expect_error(&["k_p", "-5"]);
        assert_eq!(f.set_real(VR_K_P, 3e4), OK);
        let (st, last) = f.step(0.0, 1e-3);
        assert_eq!((st, last), (OK, 1e-3), "{:?}", f.log.take());
        assert!(f.real(VR_Q_T).is_finite());
        // NULL and foreign handles never crash.
        assert_eq!(fmi3Terminate(ptr::null_mut()), ERR);
        assert_eq!(fmi3Terminate(0x1234 as fmi3Instance), ERR);
        assert_eq!(fmi3Terminate(f.c), OK);
    }
    // A handle of an FMI 2.0 instance is not an FMI 3.0 instance.
    let g = fmi_support::Fmu::cs(System::Alpha);
    assert_eq!(fmi3Reset(g.c), ERR);
}

#[test]
fn instantiation_checks_its_arguments() {
    let log = Box::<Recorder>::default();
    let name = CString::new("x").unwrap();
    let bad = CString::new(fmi_support::guid(System::Alpha)).unwrap();
    let token = CString::new(instantiation_token(System::Alpha)).unwrap();
    let me = |n: *const i8, t: *const i8| unsafe {
        fmi3InstantiateModelExchange(n, t, ptr::null(), 0, 0, log.env(), Some(record))
    };
    assert!(
        me(name.as_ptr(), bad.as_ptr()).is_null(),
        "the FMI 2.0 GUID is no token"
    );
    let r = log.take();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].status, fmi3Error);
    assert_eq!(r[0].env, log.env() as usize);
    assert!(r[0].message.contains("unknown instantiationToken"), "{r:?}");
    assert!(r[0].message.contains(instantiation_token(System::Beta)));
    assert!(me(ptr::null(), token.as_ptr()).is_null());
    assert!(log.take()[0].message.contains("instanceName"));
    let blank = CString::new("  ").unwrap();
    assert!(me(blank.as_ptr(), token.as_ptr()).is_null());
    assert!(me(name.as_ptr(), ptr::null()).is_null());
    assert!(log
        .take()
        .iter()
        .any(|r| r.message.contains("instantiationToken is NULL")));
    let cs = |event_mode: u8, vrs: &[u32]| unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            0,
            0,
            event_mode,
            1,
            vrs.as_ptr(),
            vrs.len(),
            log.env(),
            Some(record),
            None,
        )
    };
    assert!(cs(1, &[]).is_null());
    assert!(log.take()[0].message.contains("hasEventMode = false"));
    assert!(cs(0, &[VR_R]).is_null());
    assert!(log.take()[0].message.contains("valueReference 21"));
    let c = cs(0, &[]);
    assert!(!c.is_null(), "earlyReturnAllowed is accepted");
    fmi3FreeInstance(c);
    fmi3FreeInstance(c);
    let se = unsafe {
        fmi3InstantiateScheduledExecution(
            name.as_ptr(),
            token.as_ptr(),
            ptr::null(),
            0,
            0,
            log.env(),
            Some(record),
            None,
            None,
            None,
        )
    };
    assert!(se.is_null());
    assert!(log.take()[0].message.contains("Scheduled"));
    // No logger at all: still NULL, no crash.
    let none = unsafe {
        fmi3InstantiateModelExchange(
            name.as_ptr(),
            bad.as_ptr(),
            ptr::null(),
            0,
            0,
            ptr::null_mut(),
            None,
        )
    };
    assert!(none.is_null());
}

#[test]
fn unsupported_functions_answer_with_a_logged_error() {
    let f = Fmu3::cs(System::Alpha);
    assert_eq!(fmi3EnterConfigurationMode(f.c), ERR);
    f.expect_error(&["fmi3EnterConfigurationMode", "structural parameters"]);
    assert_eq!(fmi3ExitConfigurationMode(f.c), ERR);
    f.expect_error(&["fmi3ExitConfigurationMode", "Illegal call sequence"]);
    let mut clock = [0u8];
    let st = unsafe { fmi3GetClock(f.c, [VR_R].as_ptr(), 1, clock.as_mut_ptr()) };
    assert_eq!(st, ERR);
    f.expect_error(&["valueReference 21", "no clocks"]);
    let st = unsafe { fmi3SetIntervalDecimal(f.c, [1].as_ptr(), 1, [0.1].as_ptr()) };
    assert_eq!(st, ERR);
    f.expect_error(&["no clocks"]);
    assert_eq!(fmi3ActivateModelPartition(f.c, 1, 0.0), ERR);
    f.expect_error(&["fmi3ActivateModelPartition"]);
    let mut n = 0usize;
    assert_eq!(
        unsafe { fmi3GetNumberOfVariableDependencies(f.c, VR_E, &mut n) },
        ERR
    );
    f.expect_error(&["providesPerElementDependencies = false"]);
    assert_eq!(fmi3EvaluateDiscreteStates(f.c), ERR);
    f.expect_error(&["providesEvaluateDiscreteStates = false"]);
    f.init();
    assert_eq!(fmi3EnterEventMode(f.c), ERR);
    f.expect_error(&["hasEventMode = false"]);
    assert_eq!(fmi3EnterStepMode(f.c), ERR);
    f.expect_error(&["fmi3EnterStepMode"]);
    let st = unsafe { fmi3GetNumberOfContinuousStates(f.c, &mut n) };
    assert_eq!(st, ERR, "Model Exchange only");
    f.expect_error(&["not available in a CoSimulation instance"]);
    // Still in Step Mode, stepping.
    assert_eq!(f.step(0.0, 1e-3).0, OK);
    // Output derivatives: the time derivative of q_t is v_t.
    let mut d = [0.0];
    let st = unsafe {
        fmi3GetOutputDerivatives(f.c, [VR_Q_T].as_ptr(), 1, [1].as_ptr(), d.as_mut_ptr(), 1)
    };
    assert_eq!(st, OK);
    assert_eq!(d[0], f.real(VR_V_T));
}

fn serialize(f: &Fmu3, st: fmi3FMUState) -> Vec<u8> {
    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi3SerializedFMUStateSize(f.c, st, &mut size) },
        OK
    );
    let mut buf = vec![0u8; size];
    assert_eq!(
        unsafe { fmi3SerializeFMUState(f.c, st, buf.as_mut_ptr(), size) },
        OK
    );
    buf
}

#[test]
fn fmu_states_restore_and_serialize_bit_identically() {
    for s in SYSTEMS {
        let vrs: Vec<u32> = state_vrs(s).into_iter().chain(output_vrs(s)).collect();
        let f = Fmu3::cs(s);
        for &(vr, v) in &LIMIT_CYCLE {
            assert_eq!(f.set_real(vr, v), OK);
        }
        f.init();
        for k in 0..50 {
            f.step(k as f64 * 1e-3, 1e-3);
        }
        let mut st: fmi3FMUState = ptr::null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(f.c, &mut st) }, OK);
        let bytes = serialize(&f, st);
        let go = |f: &Fmu3| -> Vec<Vec<u64>> {
            (50..120)
                .map(|k| {
                    assert_eq!(f.step(k as f64 * 1e-3, 1e-3).0, OK);
                    f.reals(&vrs).iter().map(|x| x.to_bits()).collect()
                })
                .collect()
        };
        let first = go(&f);
        assert_eq!(fmi3SetFMUState(f.c, st), OK);
        assert_eq!(go(&f), first, "{s:?}: restored");
        // A fresh instance continues from the serialized bytes.
        let g = Fmu3::cs(s);
        let mut restored: fmi3FMUState = ptr::null_mut();
        let r = unsafe { fmi3DeserializeFMUState(g.c, bytes.as_ptr(), bytes.len(), &mut restored) };
        assert_eq!(r, OK, "{:?}", g.log.take());
        assert_eq!(fmi3SetFMUState(g.c, restored), OK);
        assert_eq!(go(&g), first, "{s:?}: deserialized");
        // The serialized form is FMI 2.0's: an FMI 2.0 instance continues the same way.
        let h = fmi_support::Fmu::cs(s);
        let mut st2: fmi_support::fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            fmi_support::fmi2DeSerializeFMUstate(
                h.c,
                bytes.as_ptr() as *const i8,
                bytes.len(),
                &mut st2
            ),
            fmi_support::OK
        );
        assert_eq!(fmi_support::fmi2SetFMUstate(h.c, st2), fmi_support::OK);
        let via2: Vec<Vec<u64>> = (50..120)
            .map(|k| {
                assert_eq!(h.step(k as f64 * 1e-3, 1e-3), fmi_support::OK);
                h.reals(&vrs).iter().map(|x| x.to_bits()).collect()
            })
            .collect();
        assert_eq!(via2, first);

        // Corrupted, truncated and foreign states: an error each, the instance unchanged.
        let mut bad = bytes.clone();
        let mid = bad.len() / 2;
        bad[mid] ^= 0x40;
        let mut other: fmi3FMUState = ptr::null_mut();
        let r = unsafe { fmi3DeserializeFMUState(g.c, bad.as_ptr(), bad.len(), &mut other) };
        assert_eq!(r, ERR);
        g.expect_error(&["fmi3DeserializeFMUState", "corrupted"]);
        let r = unsafe { fmi3DeserializeFMUState(g.c, bytes.as_ptr(), 10, &mut other) };
        assert_eq!(r, ERR);
        g.expect_error(&["too short"]);
        let me = Fmu3::me(s);
        let r = unsafe { fmi3DeserializeFMUState(me.c, bytes.as_ptr(), bytes.len(), &mut other) };
        assert_eq!(r, ERR);
        me.expect_error(&["another model or interface"]);
        assert!(other.is_null());
        assert_eq!(fmi3SetFMUState(g.c, 0x55 as fmi3FMUState), ERR);
        g.expect_error(&["fmi3SetFMUState", "FMUState is NULL or not a state"]);
        let mut small = vec![0u8; 4];
        let r = unsafe { fmi3SerializeFMUState(f.c, st, small.as_mut_ptr(), small.len()) };
        assert_eq!(r, ERR);
        f.expect_error(&["too small", "fmi3SerializedFMUStateSize"]);
        assert_eq!(g.step(0.12, 1e-3).0, OK, "still usable");
        assert_eq!(unsafe { fmi3FreeFMUState(f.c, &mut st) }, OK);
        assert!(st.is_null());
        assert_eq!(unsafe { fmi3FreeFMUState(g.c, &mut restored) }, OK);
        let mut stale = 0x1234 as fmi3FMUState;
        assert_eq!(unsafe { fmi3FreeFMUState(g.c, &mut stale) }, ERR);
    }
}

#[test]
fn logging_follows_fmi3_set_debug_logging() {
    let f = Fmu3::cs(System::Alpha);
    let cat = CString::new("logCalls").unwrap();
    let cats = [cat.as_ptr()];
    assert_eq!(unsafe { fmi3SetDebugLogging(f.c, 1, 1, cats.as_ptr()) }, OK);
    assert_eq!(f.real(VR_M_T), 1.0);
    let r = f.log.take();
    assert!(
        r.iter()
            .any(|r| r.category == "logCalls" && r.message == "fmi3GetFloat64"),
        "{r:?}"
    );
    assert_eq!(unsafe { fmi3SetDebugLogging(f.c, 0, 1, cats.as_ptr()) }, OK);
    f.log.take();
    assert_eq!(f.real(VR_M_T), 1.0);
    assert!(f.log.take().is_empty());
    let unknown = CString::new("logNothing").unwrap();
    let st = unsafe { fmi3SetDebugLogging(f.c, 1, 1, [unknown.as_ptr()].as_ptr()) };
    assert_eq!(st, ERR);
    f.expect_error(&["logNothing", "logStatusError"]);
    assert_eq!(unsafe { fmi3SetDebugLogging(f.c, 1, 2, ptr::null()) }, ERR);
    f.expect_error(&["categories is NULL"]);
}

#[test]
fn the_export_list_names_75_distinct_functions_and_the_version_is_3() {
    let mut v: Vec<&str> = FMI3_FUNCTIONS.to_vec();
    v.sort();
    v.dedup();
    assert_eq!(v.len(), 75);
    let version = unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) };
    assert_eq!(version.to_str().unwrap(), "3.0");
}

#[test]
fn instances_in_parallel_threads_give_the_serial_results() {
    let serial: Vec<_> = SYSTEMS
        .iter()
        .map(|&s| bits(&run3(s, &LIMIT_CYCLE, 1, 200, 1e-3)))
        .collect();
    let threads: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || bits(&run3(SYSTEMS[k % 2], &LIMIT_CYCLE, 1, 200, 1e-3)))
        })
        .collect();
    for (k, t) in threads.into_iter().enumerate() {
        assert_eq!(t.join().unwrap(), serial[k % 2], "thread {k}");
    }
}

/// `fmi3GetFloat64` answers a read of the whole state vector in state order with one
/// comparison and a copy: the same bits as one state at a time, and a count of values that does
/// not match, a NULL array or a call log go the general way.
#[test]
fn a_read_of_the_state_vector_is_the_general_reads() {
    for system in [System::Alpha, System::Beta] {
        let f = Fmu3::cs(system);
        f.init();
        let states = fmi_support::state_vrs(system);
        for k in 0..80 {
            assert_eq!(f.step(k as f64 * 1e-3, 1e-3).0, OK);
            let together: Vec<u64> = f.reals(&states).iter().map(|x| x.to_bits()).collect();
            let alone: Vec<u64> = states.iter().map(|&vr| f.real(vr).to_bits()).collect();
            assert_eq!(together, alone, "{system:?} step {k}");
        }
        let n = states.len();
        let mut short = vec![0.0; n - 1];
        assert_eq!(f.get_f64(&states, &mut short), ERR);
        assert!(
            !f.errors().is_empty(),
            "{system:?}: a short values array is refused"
        );
        let st = unsafe { fmi3GetFloat64(f.c, states.as_ptr(), n, ptr::null_mut(), n) };
        assert_eq!(st, ERR);
        f.expect_error(&["fmi3GetFloat64", "NULL"]);
        let cat = CString::new("logCalls").unwrap();
        assert_eq!(
            unsafe { fmi3SetDebugLogging(f.c, 1, 1, [cat.as_ptr()].as_ptr()) },
            OK
        );
        f.log.take();
        f.reals(&states);
        assert!(f
            .log
            .take()
            .iter()
            .any(|r| r.category == "logCalls" && r.message == "fmi3GetFloat64"));
    }
}
