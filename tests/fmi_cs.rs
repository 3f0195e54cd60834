//! Co-Simulation through the exported C functions: instantiation, a full run against the same
//! integration through the Rust API, input interpolation, output derivatives, retuning.

mod fmi_support;
use fmi_support::*;

use motion_stage::analysis::linear_stability;
use motion_stage::model::{
    InputSignal, Inputs, Options, Params, ReferenceSource, Stage, StageModel,
};
use motion_stage::solver::{Integrator, Method, Settings};
use nalgebra::SVector;
use std::ffi::CString;

#[test]
fn instantiate_both_models_in_both_interfaces() {
    for s in SYSTEMS {
        for kind in [fmi2CoSimulation, fmi2ModelExchange] {
            let f = Fmu::new(s, kind);
            assert!(f.errors().is_empty());
        }
    }
}

#[test]
fn wrong_guid_or_fmu_type_gives_null_and_a_logged_error() {
    let log = LogRecorder::new();
    let cb = log.callbacks();
    let name = CString::new("x").unwrap();
    let bad = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    let c = fmi2Instantiate(
        name.as_ptr(),
        fmi2CoSimulation,
        bad.as_ptr(),
        std::ptr::null(),
        &cb,
        0,
        0,
    );
    assert!(c.is_null());
    let rec = log.take();
    assert_eq!(rec.len(), 1);
    assert_eq!(rec[0].status, fmi2Error);
    assert_eq!(rec[0].env, log.env(), "componentEnvironment passed back");
    assert_eq!(rec[0].instance, "x");
    assert!(
        rec[0].message.contains("unknown GUID"),
        "{}",
        rec[0].message
    );

    let g = CString::new(guid(System::Beta)).unwrap();
    let c = fmi2Instantiate(name.as_ptr(), 2, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
    assert!(c.is_null());
    assert!(log.take()[0].message.contains("fmuType 2"));

    // NULL name, NULL GUID, NULL callbacks: NULL, no crash.
    assert!(
        fmi2Instantiate(std::ptr::null(), 1, g.as_ptr(), std::ptr::null(), &cb, 0, 0).is_null()
    );
    assert!(fmi2Instantiate(
        name.as_ptr(),
        1,
        std::ptr::null(),
        std::ptr::null(),
        &cb,
        0,
        0
    )
    .is_null());
    assert!(fmi2Instantiate(
        name.as_ptr(),
        1,
        g.as_ptr(),
        std::ptr::null(),
        std::ptr::null(),
        0,
        0
    )
    .is_null());
    // A GUID of the other model picks the other system.
    let ga = CString::new(guid(System::Alpha)).unwrap();
    let c = fmi2Instantiate(name.as_ptr(), 1, ga.as_ptr(), std::ptr::null(), &cb, 0, 0);
    assert!(!c.is_null());
    let mut v = [0.0];
    assert_eq!(
        fmi2GetReal(c, [VR_Q_B].as_ptr(), 1, v.as_mut_ptr()),
        fmi2Error,
        "alpha has no q_b"
    );
    fmi2FreeInstance(c);
}

fn reference_run<const N: usize>(steps: usize, h: f64, rtol: f64) -> Vec<SVector<f64, N>>
where
    Stage<N>: StageModel<N>,
{
    let stage = Stage::<N>::new(Params::default(), Options::default());
    let settings = Settings::with_nominals(Method::Auto, rtol, &stage.state_nominals());
    let mut integ = Integrator::new(settings, 0.0, SVector::zeros());
    // Each step ends on the importer's clock: currentCommunicationPoint + h, with the
    // communication points k h that `fmu_run` passes.
    (0..steps)
        .map(|k| {
            integ.integrate_to(&stage, k as f64 * h + h).unwrap();
            integ.state()
        })
        .collect()
}

fn fmu_run(system: System, steps: usize, h: f64) -> Vec<Vec<f64>> {
    let f = Fmu::cs(system);
    f.init();
    (0..steps)
        .map(|k| {
            assert_eq!(f.step(k as f64 * h, h), OK, "{:?}", f.log.records());
            f.reals(&state_vrs(system))
        })
        .collect()
}

#[test]
fn cs_run_equals_the_rust_api_bit_for_bit() {
    let (steps, h) = (300, 1e-3);
    let a = fmu_run(System::Alpha, steps, h);
    let ra = reference_run::<4>(steps, h, 1e-6);
    for (x, r) in a.iter().zip(&ra) {
        assert_eq!(x.as_slice(), r.as_slice());
    }
    let b = fmu_run(System::Beta, steps, h);
    let rb = reference_run::<6>(steps, h, 1e-6);
    for (x, r) in b.iter().zip(&rb) {
        assert_eq!(x.as_slice(), r.as_slice());
    }
}

/// A get computes only the outputs it is asked for: one at a time, all in one call and
/// mixed with states in reverse order, they are the same bits.
#[test]
fn outputs_read_alone_or_together_agree_bit_for_bit() {
    for system in [System::Alpha, System::Beta] {
        let f = Fmu::cs(system);
        f.init();
        let h = 1e-3;
        for k in 0..150 {
            assert_eq!(f.step(k as f64 * h, h), OK);
        }
        let outputs = output_vrs(system);
        let alone: Vec<u64> = outputs.iter().map(|&vr| f.real(vr).to_bits()).collect();
        let together: Vec<u64> = f.reals(&outputs).iter().map(|x| x.to_bits()).collect();
        assert_eq!(alone, together, "{system:?}");
        let mut mixed = state_vrs(system);
        mixed.extend(outputs.iter().rev());
        let read = f.reals(&mixed);
        let reversed: Vec<u64> = read[f.n_states()..]
            .iter()
            .rev()
            .map(|x| x.to_bits())
            .collect();
        assert_eq!(alone, reversed, "{system:?}");
        assert!(alone.iter().all(|&b| f64::from_bits(b).is_finite()));
        assert_ne!(alone[0], alone[1], "{system:?}: r_ref and e differ");
    }
}

/// `fmi2GetReal` answers a read of the whole state vector in state order with one comparison
/// and a copy: the same bits as the states read one at a time and in reverse order (the loop
/// over the references), and what that path must not take goes the general way: a NULL array
/// is refused with its message, a call log records the call, a freed instance is an error.
#[test]
fn a_read_of_the_state_vector_is_the_general_reads() {
    for system in SYSTEMS {
        let f = Fmu::cs(system);
        f.init();
        let states = state_vrs(system);
        let reversed: Vec<u32> = states.iter().rev().copied().collect();
        let bits = |x: Vec<f64>| -> Vec<u64> { x.iter().map(|v| v.to_bits()).collect() };
        for k in 0..120 {
            assert_eq!(f.step(k as f64 * 1e-3, 1e-3), OK);
            let together = bits(f.reals(&states));
            let alone = bits(states.iter().map(|&vr| f.real(vr)).collect());
            let mut backwards = bits(f.reals(&reversed));
            backwards.reverse();
            assert_eq!(together, alone, "{system:?} step {k}");
            assert_eq!(together, backwards, "{system:?} step {k}");
        }
        assert!(f.reals(&states).iter().any(|&x| x != 0.0), "{system:?}");
        let n = states.len();
        assert_eq!(
            fmi2GetReal(f.c, states.as_ptr(), n, std::ptr::null_mut()),
            ERR
        );
        f.expect_error(&["fmi2GetReal", "value is NULL"]);
        let calls = std::ffi::CString::new("logCalls").unwrap();
        assert_eq!(
            fmi2SetDebugLogging(f.c, 1, 1, [calls.as_ptr()].as_ptr()),
            OK
        );
        f.log.take();
        let logged = f.reals(&states);
        assert!(f
            .log
            .take()
            .iter()
            .any(|r| r.category == "logCalls" && r.message == "fmi2GetReal"));
        assert_eq!(
            bits(logged),
            bits(states.iter().map(|&vr| f.real(vr)).collect())
        );
    }
    let f = Fmu::cs(System::Beta);
    f.init();
    let c = f.c;
    drop(f);
    let states = state_vrs(System::Beta);
    let mut out = vec![0.0; states.len()];
    assert_eq!(
        fmi2GetReal(c, states.as_ptr(), states.len(), out.as_mut_ptr()),
        ERR
    );
}

#[test]
fn outputs_follow_their_definitions() {
    let f = Fmu::cs(System::Beta);
    f.init();
    let h = 1e-3;
    let p = Params::default();
    for k in 0..200 {
        assert_eq!(f.step(k as f64 * h, h), OK);
    }
    let t = 199.0 * h + h;
    let [q_t, q_b, v_t, v_b] = [
        f.real(VR_Q_T),
        f.real(VR_Q_B),
        f.real(VR_V_T),
        f.real(VR_V_B),
    ];
    let r = f.real(VR_R_REF);
    assert_eq!(r, p.v_r * t, "internal ramp r = v_r t");
    assert_eq!(f.real(VR_E), q_t - r);
    assert_eq!(f.real(VR_E_B), q_b - r);
    assert_eq!(f.real(VR_E_DOT), v_t - p.v_r);
    let f_fi = p.k_fi * (q_b - q_t) + p.c_fi * (v_b - v_t);
    assert!((f.real(VR_F_FI) - f_fi).abs() <= 1e-12 * f_fi.abs().max(1.0));
    let e_int = f.real(VR_E_INT);
    let u = -p.k_p * (q_t - r) - p.k_i * e_int - p.k_d * (v_t - p.v_r);
    assert!((f.real(VR_F_CONTROL) - u).abs() <= 1e-9 * u.abs().max(1.0));
    // LuGre, written out from the paper: g(v) = (f_C + (f_S - f_C) exp(-(v/v_s)^2)) / sigma_0,
    // z' = v - |v| z / g(v), f_f = sigma_0 z + sigma_1 z' + sigma_2 v, on the bearing.
    let z = f.real(VR_Z);
    let g = (p.f_c + (p.f_s - p.f_c) * (-(v_b / p.v_s).powi(2)).exp()) / p.sigma_0;
    let zd = v_b - v_b.abs() * z / g;
    let ff = p.sigma_0 * z + p.sigma_1 * zd + p.sigma_2 * v_b;
    assert!(
        (f.real(VR_F_FRICTION) - ff).abs() <= 1e-9 * ff.abs(),
        "{} vs {ff}",
        f.real(VR_F_FRICTION)
    );
}

#[test]
fn tolerance_of_setup_experiment_and_rel_tol_parameter() {
    // rel_tol explicitly set wins over setupExperiment's tolerance.
    let f = Fmu::cs(System::Alpha);
    assert_eq!(f.set_real(VR_REL_TOL, 1e-8), OK);
    assert_eq!(fmi2SetupExperiment(f.c, 1, 1e-3, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    let h = 1e-3;
    let mut xs = Vec::new();
    for k in 0..50 {
        assert_eq!(f.step(k as f64 * h, h), OK);
        xs.push(f.reals(&state_vrs(System::Alpha)));
    }
    let r = reference_run::<4>(50, h, 1e-8);
    assert_eq!(xs.last().unwrap().as_slice(), r.last().unwrap().as_slice());

    // Without rel_tol set, the experiment's tolerance is used.
    let g = Fmu::cs(System::Alpha);
    assert_eq!(fmi2SetupExperiment(g.c, 1, 1e-4, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(g.c), OK);
    assert_eq!(fmi2ExitInitializationMode(g.c), OK);
    for k in 0..50 {
        assert_eq!(g.step(k as f64 * h, h), OK);
    }
    let r = reference_run::<4>(50, h, 1e-4);
    assert_eq!(
        g.reals(&state_vrs(System::Alpha)).as_slice(),
        r.last().unwrap().as_slice()
    );
}

/// External reference r = a t^2 / 2 given as inputs with first derivatives: interpolated
/// inputs reproduce the exact reference inside each step, held ones lag behind it.
#[test]
fn input_interpolation_with_input_derivatives() {
    let a = 0.05; // m/s^2
    let h = 1e-3;
    let n = 100;
    let run = |interpolate: bool| -> (Vec<f64>, f64) {
        let f = Fmu::cs(System::Alpha);
        assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 2), OK);
        f.init();
        let mut errs = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            let vals = [a * t * t / 2.0, a * t, a];
            assert_eq!(
                fmi2SetReal(f.c, [VR_R, VR_R_DOT, VR_R_DDOT].as_ptr(), 3, vals.as_ptr()),
                OK
            );
            if interpolate {
                let der = [a * t, a, 0.0];
                let st = fmi2SetRealInputDerivatives(
                    f.c,
                    [VR_R, VR_R_DOT, VR_R_DDOT].as_ptr(),
                    3,
                    [1, 1, 1].as_ptr(),
                    der.as_ptr(),
                );
                assert_eq!(st, OK, "{:?}", f.log.records());
            }
            assert_eq!(f.step(t, h), OK);
            errs.push(f.real(VR_E));
        }
        (errs, f.real(VR_R))
    };
    let (held, r_held) = run(false);
    let (interp, r_interp) = run(true);
    let t_end = n as f64 * h;
    // After the last step the interpolated input continued linearly to the communication point.
    let t_last = t_end - h;
    let r_lin = a * t_last * t_last / 2.0 + a * t_last * h;
    assert!((r_interp - r_lin).abs() <= 1e-15, "{r_interp} vs {r_lin}");
    assert_eq!(r_held, a * (t_end - h) * (t_end - h) / 2.0);
    assert_eq!(held.len(), interp.len());

    // The same interpolated run through the Rust API, input signal per step.
    let stage0 = Stage::<4>::new(
        Params::default(),
        Options {
            reference_source: ReferenceSource::External,
            ..Options::default()
        },
    );
    let mut stage = stage0;
    let settings = Settings::with_nominals(Method::Auto, 1e-6, &stage.state_nominals());
    let mut integ = Integrator::new(settings, 0.0, SVector::zeros());
    let f = Fmu::cs(System::Alpha);
    assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 2), OK);
    f.init();
    let mut t = 0.0;
    for k in 0..n {
        let value = Inputs {
            r: a * t * t / 2.0,
            r_dot: a * t,
            r_ddot: a,
            f_ext: 0.0,
        };
        let slope = Inputs {
            r: a * t,
            r_dot: a,
            r_ddot: 0.0,
            f_ext: 0.0,
        };
        stage.input = InputSignal {
            t0: t,
            value,
            slope,
        };
        integ.invalidate();
        integ.integrate_to(&stage, t + h).unwrap();
        assert_eq!(
            fmi2SetReal(
                f.c,
                [VR_R, VR_R_DOT, VR_R_DDOT].as_ptr(),
                3,
                [value.r, value.r_dot, value.r_ddot].as_ptr()
            ),
            OK
        );
        assert_eq!(
            fmi2SetRealInputDerivatives(
                f.c,
                [VR_R, VR_R_DOT].as_ptr(),
                2,
                [1, 1].as_ptr(),
                [slope.r, slope.r_dot].as_ptr()
            ),
            OK
        );
        assert_eq!(f.step(t, h), OK);
        let x = f.reals(&state_vrs(System::Alpha));
        assert_eq!(x.as_slice(), integ.state().as_slice(), "step {k}");
        t += h;
    }
    // Held inputs are a staircase; interpolated ones follow the reference within each step.
    // The truth is the same run with 100 times finer held steps (staircase error / 100).
    let q_at = |interpolate: bool, sub: usize| -> Vec<f64> {
        let f = Fmu::cs(System::Alpha);
        assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 2), OK);
        f.init();
        let hs = h / sub as f64;
        let mut out = Vec::new();
        for k in 0..n * sub {
            let t = k as f64 * hs;
            let vals = [a * t * t / 2.0, a * t, a];
            assert_eq!(
                fmi2SetReal(f.c, [VR_R, VR_R_DOT, VR_R_DDOT].as_ptr(), 3, vals.as_ptr()),
                OK
            );
            if interpolate {
                let st = fmi2SetRealInputDerivatives(
                    f.c,
                    [VR_R, VR_R_DOT].as_ptr(),
                    2,
                    [1, 1].as_ptr(),
                    [a * t, a].as_ptr(),
                );
                assert_eq!(st, OK);
            }
            assert_eq!(f.step(t, hs), OK);
            if (k + 1) % sub == 0 {
                out.push(f.real(VR_Q_T));
            }
        }
        out
    };
    let truth = q_at(false, 100);
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (e_held, e_interp) = (dist(&q_at(false, 1)), dist(&q_at(true, 1)));
    assert!(
        e_interp < 0.2 * e_held,
        "interpolated {e_interp}, held {e_held}"
    );
}

/// Output derivatives against central differences of the outputs along the trajectory,
/// evaluated through a Model Exchange instance at `(t +- d, x +- d f(x))`, so the check does
/// not depend on the integrator.
#[test]
fn output_derivatives_match_finite_differences() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        f.init();
        let h = 1e-3;
        let mut t = 0.0;
        for _ in 0..300 {
            assert_eq!(f.step(t, h), OK);
            t += h;
        }
        let mut vrs = state_vrs(s);
        vrs.extend(output_vrs(s));
        let mut dy = vec![0.0; vrs.len()];
        let orders = vec![1; vrs.len()];
        let st = fmi2GetRealOutputDerivatives(
            f.c,
            vrs.as_ptr(),
            vrs.len(),
            orders.as_ptr(),
            dy.as_mut_ptr(),
        );
        assert_eq!(st, OK);

        let x = f.reals(&state_vrs(s));
        let me = Fmu::me(s);
        me.init();
        assert_eq!(fmi2EnterContinuousTimeMode(me.c), OK);
        assert_eq!(fmi2SetTime(me.c, t), OK);
        assert_eq!(fmi2SetContinuousStates(me.c, x.as_ptr(), x.len()), OK);
        let mut xd = vec![0.0; x.len()];
        assert_eq!(fmi2GetDerivatives(me.c, xd.as_mut_ptr(), xd.len()), OK);
        let at = |d: f64| -> Vec<f64> {
            let xs: Vec<f64> = x.iter().zip(&xd).map(|(a, b)| a + d * b).collect();
            assert_eq!(fmi2SetTime(me.c, t + d), OK);
            assert_eq!(fmi2SetContinuousStates(me.c, xs.as_ptr(), xs.len()), OK);
            me.reals(&vrs)
        };
        let d = 1e-7;
        let (yp, ym) = (at(d), at(-d));
        for i in 0..vrs.len() {
            let fd = (yp[i] - ym[i]) / (2.0 * d);
            let scale = dy[i].abs().max(fd.abs());
            assert!(
                (dy[i] - fd).abs() <= 1e-5 * scale + 1e-9,
                "{s:?} vr {}: analytic {} fd {fd}",
                vrs[i],
                dy[i]
            );
        }
        // Order 2 is beyond maxOutputDerivativeOrder.
        let st =
            fmi2GetRealOutputDerivatives(f.c, [VR_Q_T].as_ptr(), 1, [2].as_ptr(), dy.as_mut_ptr());
        assert_eq!(st, ERR);
        f.expect_error(&["order 2"]);
    }
}

#[test]
fn gains_retuned_between_steps_update_lambda_max() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        f.init();
        let p = Params::default();
        let st = linear_stability(s, &p).unwrap();
        assert_eq!(f.real(VR_LAMBDA_MAX), st.lambda_max);
        assert_eq!(f.boolean(VR_LINEARLY_STABLE), st.stable);
        assert_eq!(f.boolean(VR_LINEARLY_STABLE), f.real(VR_LAMBDA_MAX) < 0.0);
        assert_eq!(f.step(0.0, 1e-3), OK);
        // The limit-cycle gains of the paper.
        let vals = [6.5e5, 1e6, 20.0];
        assert_eq!(
            fmi2SetReal(f.c, [VR_K_P, VR_K_I, VR_K_D].as_ptr(), 3, vals.as_ptr()),
            OK
        );
        let q = Params {
            k_p: 6.5e5,
            k_i: 1e6,
            k_d: 20.0,
            ..p
        };
        let st2 = linear_stability(s, &q).unwrap();
        assert_eq!(f.real(VR_LAMBDA_MAX), st2.lambda_max);
        assert_eq!(f.boolean(VR_LINEARLY_STABLE), st2.lambda_max < 0.0);
        assert_ne!(st.lambda_max, st2.lambda_max);
        assert_eq!(f.reals(&[VR_K_P, VR_K_I, VR_K_D]), vals.to_vec());
        assert_eq!(f.step(1e-3, 1e-3), OK);
        // The new gains act: F_control uses k_p = 6.5e5.
        let (q_t, v_t, e_int) = (f.real(VR_Q_T), f.real(VR_V_T), f.real(VR_E_INT));
        let r = 0.002 * p.v_r;
        let u = -6.5e5 * (q_t - r) - 1e6 * e_int - 20.0 * (v_t - p.v_r);
        assert!((f.real(VR_F_CONTROL) - u).abs() <= 1e-9 * u.abs().max(1.0));
    }
}

#[test]
fn no_slipping_equilibrium_gives_a_warning_and_an_undefined_lambda_max() {
    let f = Fmu::cs(System::Beta);
    assert_eq!(f.set_real(VR_V_R, 0.0), OK);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Warning);
    let rec = f.log.take();
    assert!(
        rec.iter()
            .any(|r| r.status == fmi2Warning && r.message.contains("lambda_max is undefined")),
        "{rec:?}"
    );
    let mut lm = [0.0];
    assert_eq!(
        fmi2GetReal(f.c, [VR_LAMBDA_MAX].as_ptr(), 1, lm.as_mut_ptr()),
        fmi2Error
    );
    assert!(f
        .log
        .take()
        .iter()
        .any(|r| r.status == fmi2Error && r.message.contains("v_r = 0")));
    assert!(!f.boolean(VR_LINEARLY_STABLE));
    assert_eq!(f.step(0.0, 1e-3), OK);
}

#[test]
fn status_functions() {
    let f = Fmu::cs(System::Alpha);
    f.init();
    for k in 0..5 {
        assert_eq!(f.step(k as f64 * 0.01, 0.01), OK);
    }
    let mut t = 0.0;
    assert_eq!(fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t), OK);
    assert!((t - 0.05).abs() < 1e-15);
    let mut b = 1;
    assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b), OK);
    assert_eq!(b, fmi2False);
    let mut s = -1;
    assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), OK);
    assert_eq!(s, fmi2OK);
    let mut i = 0;
    assert_eq!(
        fmi2GetIntegerStatus(f.c, fmi2DoStepStatus, &mut i),
        fmi2Discard
    );
    assert_eq!(fmi2CancelStep(f.c), ERR);
    assert_eq!(fmi2Terminate(f.c), OK);
    assert_eq!(f.step(0.05, 0.01), ERR);
    f.expect_error(&["fmi2DoStep", "Illegal call sequence"]);
}

#[test]
fn variable_step_sizes_land_on_each_point() {
    let f = Fmu::cs(System::Beta);
    f.init();
    let mut t = 0.0;
    for h in [1e-4, 3e-3, 1e-3, 7e-4, 0.02] {
        assert_eq!(f.step(t, h), OK);
        t += h;
        assert_eq!(f.real(VR_R_REF), Params::default().v_r * t);
    }
}
