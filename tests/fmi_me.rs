//! Model Exchange through the exported C functions: an importer-side integration loop,
//! derivatives, nominals, events, and directional derivatives against finite differences.

mod fmi_support;
use fmi_support::*;

use motion_stage::model::Params;

/// Enters continuous-time mode after initialization, as an ME importer does.
fn to_continuous(f: &Fmu) {
    f.init();
    let mut info = fmi2EventInfo::default();
    assert_eq!(fmi2NewDiscreteStates(f.c, &mut info), OK);
    assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
    assert_eq!(info.terminateSimulation, fmi2False);
    assert_eq!(info.nextEventTimeDefined, fmi2False);
    assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
}

fn derivatives(f: &Fmu) -> Vec<f64> {
    let mut d = vec![0.0; f.n_states()];
    assert_eq!(fmi2GetDerivatives(f.c, d.as_mut_ptr(), d.len()), OK);
    d
}

fn set_states(f: &Fmu, x: &[f64]) {
    assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), x.len()), OK);
}

/// Classical RK4 over the ME interface.
fn me_rk4(f: &Fmu, t_end: f64, h: f64) -> Vec<f64> {
    let n = f.n_states();
    let mut x = vec![0.0; n];
    assert_eq!(fmi2GetContinuousStates(f.c, x.as_mut_ptr(), n), OK);
    let steps = (t_end / h).round() as usize;
    let eval = |t: f64, x: &[f64]| {
        assert_eq!(fmi2SetTime(f.c, t), OK);
        set_states(f, x);
        derivatives(f)
    };
    let axpy = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    for i in 0..steps {
        let t = i as f64 * h;
        let k1 = eval(t, &x);
        let k2 = eval(t + h / 2.0, &axpy(&x, &k1, h / 2.0));
        let k3 = eval(t + h / 2.0, &axpy(&x, &k2, h / 2.0));
        let k4 = eval(t + h, &axpy(&x, &k3, h));
        for j in 0..n {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        assert_eq!(fmi2SetTime(f.c, t + h), OK);
        set_states(f, &x);
        let (mut enter, mut term) = (1, 1);
        assert_eq!(
            fmi2CompletedIntegratorStep(f.c, 1, &mut enter, &mut term),
            OK
        );
        assert_eq!((enter, term), (fmi2False, fmi2False));
    }
    x
}

#[test]
fn me_loop_agrees_with_co_simulation() {
    for s in SYSTEMS {
        let me = Fmu::me(s);
        to_continuous(&me);
        let x_me = me_rk4(&me, 0.05, 2e-6);

        let cs = Fmu::cs(s);
        assert_eq!(cs.set_real(VR_REL_TOL, 1e-10), OK);
        cs.init();
        for k in 0..50 {
            assert_eq!(cs.step(k as f64 * 1e-3, 1e-3), OK);
        }
        let x_cs = cs.reals(&state_vrs(s));
        let nominal = nominals(&me);
        for i in 0..x_me.len() {
            assert!(
                (x_me[i] - x_cs[i]).abs() <= 1e-5 * nominal[i],
                "{s:?} state {i}: ME {} CS {}",
                x_me[i],
                x_cs[i]
            );
        }
        // The outputs in ME belong to the states and time that were set.
        let q_t = me.real(VR_Q_T);
        assert_eq!(q_t, x_me[0]);
        assert_eq!(me.real(VR_E), q_t - Params::default().v_r * 0.05);
    }
}

fn nominals(f: &Fmu) -> Vec<f64> {
    let mut v = vec![0.0; f.n_states()];
    assert_eq!(
        fmi2GetNominalsOfContinuousStates(f.c, v.as_mut_ptr(), v.len()),
        OK
    );
    v
}

#[test]
fn nominals_are_realistic() {
    let f = Fmu::me(System::Beta);
    let n = nominals(&f);
    assert_eq!(n, vec![1e-3, 1e-3, 1e-2, 1e-2, 5.1 / 2.2e6, 1e-3]);
    let a = Fmu::me(System::Alpha);
    assert_eq!(nominals(&a), vec![1e-3, 1e-2, 5.1 / 2.2e6, 1e-3]);
    // Wrong length: error.
    let mut v = [0.0; 3];
    assert_eq!(
        fmi2GetNominalsOfContinuousStates(a.c, v.as_mut_ptr(), 3),
        ERR
    );
    a.expect_error(&["nx = 3", "4 continuous states"]);
}

#[test]
fn derivative_variables_equal_get_derivatives() {
    for s in SYSTEMS {
        let f = Fmu::me(s);
        to_continuous(&f);
        let x: Vec<f64> = (0..f.n_states()).map(|i| 1e-4 * (i as f64 + 1.0)).collect();
        let mut x = x;
        x[state_vrs(s).iter().position(|&v| v == VR_Z).unwrap()] = 1.7e-6;
        assert_eq!(fmi2SetTime(f.c, 0.3), OK);
        set_states(&f, &x);
        assert_eq!(f.reals(&derivative_vrs(s)), derivatives(&f));
        // der(q_t) = v_t.
        assert_eq!(f.real(VR_DER_Q_T), f.real(VR_V_T));
    }
}

#[test]
fn events_and_indicators() {
    let f = Fmu::me(System::Alpha);
    to_continuous(&f);
    assert_eq!(fmi2GetEventIndicators(f.c, std::ptr::null_mut(), 0), OK);
    let mut z = [0.0];
    assert_eq!(fmi2GetEventIndicators(f.c, z.as_mut_ptr(), 1), ERR);
    assert_eq!(fmi2EnterEventMode(f.c), OK);
    // Tunable gain in event mode: allowed; in continuous-time mode: not.
    assert_eq!(f.set_real(VR_K_P, 3e4), OK);
    assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
    assert_eq!(f.set_real(VR_K_P, 4e4), ERR);
    f.expect_error(&["k_p", "Event Mode"]);
    assert_eq!(f.real(VR_K_P), 3e4);
    // Inputs are settable in continuous-time mode.
    assert_eq!(f.set_real(VR_F_EXT, 1.0), OK);
    // CS functions are not available in ME.
    assert_eq!(f.step(0.0, 1e-3), ERR);
    f.expect_error(&["fmi2DoStep", "not available"]);
    assert_eq!(fmi2Terminate(f.c), OK);
}

/// Directional derivatives against central finite differences of fmi2GetDerivatives and
/// fmi2GetReal, with states and inputs as knowns.
#[test]
fn directional_derivatives_match_finite_differences() {
    for s in SYSTEMS {
        let f = Fmu::me(s);
        assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 2), OK);
        to_continuous(&f);
        let svr = state_vrs(s);
        let x0: Vec<f64> = match s {
            System::Alpha => vec![1.1e-3, 0.012, 1.3e-6, 2e-6],
            System::Beta => vec![1.1e-3, 1.15e-3, 0.012, 0.011, 1.3e-6, 2e-6],
        };
        let u0 = [1e-3, 0.01, 0.02, 0.5];
        let uvr = [VR_R, VR_R_DOT, VR_R_DDOT, VR_F_EXT];
        assert_eq!(fmi2SetTime(f.c, 0.1), OK);
        set_states(&f, &x0);
        assert_eq!(fmi2SetReal(f.c, uvr.as_ptr(), 4, u0.as_ptr()), OK);

        let mut unknowns = derivative_vrs(s);
        unknowns.extend(output_vrs(s));
        let eval = |x: &[f64], u: &[f64]| -> Vec<f64> {
            set_states(&f, x);
            assert_eq!(fmi2SetReal(f.c, uvr.as_ptr(), 4, u.as_ptr()), OK);
            f.reals(&unknowns)
        };
        let nominal = nominals(&f);
        let mut knowns: Vec<(u32, usize, bool, f64)> = svr
            .iter()
            .enumerate()
            .map(|(i, &vr)| (vr, i, true, 1e-4 * nominal[i]))
            .collect();
        knowns.extend(uvr.iter().enumerate().map(|(i, &vr)| (vr, i, false, 1e-6)));
        for (vr, i, is_state, d) in knowns {
            let (mut xp, mut xm, mut up, mut um) =
                (x0.clone(), x0.clone(), u0.to_vec(), u0.to_vec());
            if is_state {
                xp[i] += d;
                xm[i] -= d;
            } else {
                up[i] += d;
                um[i] -= d;
            }
            let (yp, ym) = (eval(&xp, &up), eval(&xm, &um));
            set_states(&f, &x0);
            assert_eq!(fmi2SetReal(f.c, uvr.as_ptr(), 4, u0.as_ptr()), OK);
            let mut dv = vec![0.0; unknowns.len()];
            let st = fmi2GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                unknowns.len(),
                [vr].as_ptr(),
                1,
                [1.0].as_ptr(),
                dv.as_mut_ptr(),
            );
            assert_eq!(st, OK, "{:?}", f.log.records());
            for k in 0..unknowns.len() {
                let fd = (yp[k] - ym[k]) / (2.0 * d);
                let scale = fd.abs().max(dv[k].abs());
                assert!(
                    (fd - dv[k]).abs() <= 1e-5 * scale + 1e-9,
                    "{s:?} d(vr {})/d(vr {vr}): analytic {} fd {fd}",
                    unknowns[k],
                    dv[k]
                );
            }
        }
        // Parameters are not knowns.
        let mut dv = [0.0];
        let st = fmi2GetDirectionalDerivative(
            f.c,
            [VR_DER_V_T].as_ptr(),
            1,
            [VR_K_P].as_ptr(),
            1,
            [1.0].as_ptr(),
            dv.as_mut_ptr(),
        );
        assert_eq!(st, ERR);
        f.expect_error(&["k_p", "known"]);
    }
}
