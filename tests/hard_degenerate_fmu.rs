//! Degenerate physics through the FMU (Co-Simulation, both models): v_r = 0 (pure sticking: the
//! FMU refuses lambda_max as undefined and reports linearly_stable = false, with a logged warning), k_i = 0,
//! c_FI = 0, and extreme parameter values inside the allowed ranges. Every doStep either returns
//! OK with finite outputs or fmi2Error; never OK with a NaN.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;

use motion_stage as _;

const OUTS: [&str; 7] = ["q_t", "v_t", "z", "e_int", "e", "F_friction", "F_control"];

/// Runs 0.2 s at 1 ms; returns the number of OK steps, or the step that failed cleanly.
fn run(md: &ModelDescription, params: &[(&str, f64)]) -> (Fmu, Result<u32, u32>) {
    let fmu = Fmu::instantiate(md, CO_SIMULATION, "degenerate", true);
    assert_eq!(fmu.setup(None), OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, OK);
    for (n, v) in params {
        assert_eq!(fmu.set_real(&[md.vr(n)], &[*v]), OK, "{n} = {v}");
    }
    let s = unsafe { fmi2ExitInitializationMode(fmu.c) };
    assert!(s == OK || s == WARNING, "exitInitializationMode {s}");
    let vrs: Vec<u32> = OUTS.iter().map(|n| md.vr(n)).collect();
    for k in 0..200u32 {
        let st = fmu.do_step(k as f64 * 1e-3, 1e-3);
        if st == ERROR {
            return (fmu, Err(k));
        }
        assert_eq!(st, OK, "{params:?}: doStep {k} returned {st}");
        let (s, y) = fmu.get_real(&vrs);
        assert_eq!(s, OK);
        assert!(
            y.iter().all(|v| v.is_finite()),
            "{params:?}: step {k}: {y:?}"
        );
    }
    (fmu, Ok(200))
}

#[test]
fn sticking_stage_reports_no_equilibrium_and_stays_at_rest() {
    for id in ["MotionStageAlpha", "MotionStageBeta"] {
        let md = ModelDescription::load(id);
        let (fmu, r) = run(&md, &[("v_r", 0.0)]);
        assert_eq!(r, Ok(200));
        // lambda_max is undefined without an equilibrium: refused, never OK with NaN.
        let (s, _) = fmu.get_real(&[md.vr("lambda_max")]);
        assert_eq!(s, ERROR, "{id}: lambda_max without an equilibrium");
        let (s, y) = fmu.get_real(&[md.vr("q_t"), md.vr("F_control")]);
        assert_eq!(s, OK, "{id}: the instance stays usable after the refusal");
        assert_eq!(
            &y[..],
            &[0.0, 0.0],
            "{id}: the stage must stay exactly at rest"
        );
        let mut b = [7];
        let vr = [md.vr("linearly_stable")];
        assert_eq!(
            unsafe { fmi2GetBoolean(fmu.c, vr.as_ptr(), 1, b.as_mut_ptr()) },
            OK
        );
        assert_eq!(b[0], 0, "{id}: linearly_stable must be false");
        let kept = fmu.env.kept.lock().unwrap();
        assert!(
            kept.iter().any(|m| m.contains("equilibrium")),
            "{id}: no warning about the missing equilibrium: {kept:?}"
        );
    }
}

#[test]
fn degenerate_and_extreme_parameters_never_give_nan_with_ok() {
    let cases: Vec<Vec<(&str, f64)>> = vec![
        vec![("k_i", 0.0)],
        vec![("k_i", 0.0), ("k_p", 0.0)],
        vec![("k_p", 0.0), ("k_i", 0.0), ("k_d", 0.0)],
        vec![("sigma_0", 1e9)],
        vec![("m_t", 1e-3), ("m_b", 1e-3)],
        vec![("m_t", 1e3), ("m_b", 1e3)],
        vec![("v_s", 1e-6)],
        vec![("v_s", 1e-200)],
        vec![("f_S", 5.1)],
        vec![("sigma_1", 0.0), ("sigma_2", 0.0)],
        vec![("v_r", -0.01)],
        vec![("v_r", 1e-12)],
        vec![("k_p", 1e9), ("k_i", 1e12), ("k_d", 1e6)],
    ];
    let beta_only: Vec<Vec<(&str, f64)>> = vec![
        vec![("c_FI", 0.0)],
        vec![("c_FI", 0.0), ("k_i", 0.0)],
        vec![("k_FI", 1e-6)],
        vec![("k_FI", 1e9), ("c_FI", 1e5)],
    ];
    let mut failed = Vec::new();
    for id in ["MotionStageAlpha", "MotionStageBeta"] {
        let md = ModelDescription::load(id);
        let extra = if id.ends_with("Beta") {
            beta_only.clone()
        } else {
            vec![]
        };
        for c in cases.iter().chain(&extra) {
            let (fmu, r) = run(&md, c);
            if let Err(k) = r {
                // A clean failure: logged, last successful time kept, instance resettable.
                let mut last = f64::NAN;
                let s = unsafe { fmi2GetRealStatus(fmu.c, 2, &mut last) };
                assert!(s == OK || s == ERROR);
                if s == OK {
                    assert!(
                        (last - k as f64 * 1e-3).abs() <= 1e-12,
                        "{last} vs step {k}"
                    );
                }
                assert_eq!(unsafe { fmi2Reset(fmu.c) }, OK);
                failed.push(format!("{id} {c:?} at step {k}"));
            }
        }
    }
    println!(
        "degenerate FMU runs that stopped with fmi2Error: {}",
        failed.len()
    );
    for f in &failed {
        println!("  {f}");
    }
}
