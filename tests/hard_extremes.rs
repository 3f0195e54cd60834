//! Parameter extremes through fmi2SetReal: every Real parameter of both models, in both
//! interfaces, set to values near the largest double, tiny positive ones, subnormals, zero,
//! negative ones and the declared bounds themselves; then initialization, steps (CS) or
//! derivatives (ME) and every getter. Every call must return (a watchdog thread fails the test
//! if one runs longer than `EXTREME_CALL_LIMIT_S`, default 20 s, instead of hanging), with OK,
//! Warning or a logged Error, and never OK with a non-finite value.
//!
//! `cargo test --test hard_extremes -- --nocapture`

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
#[path = "hard_common/watch.rs"]
mod watch;
use watch::Watch;

#[derive(Default, Debug)]
struct Tally {
    cases: u64,
    calls: u64,
    set_refused: u64,
    init_refused: u64,
    init_warning: u64,
    step_failed: u64,
    getter_refused: u64,
}

fn values_for(v: &Var) -> Vec<f64> {
    let mut vals = vec![
        f64::MAX,
        f64::MAX / 2.0,
        1e300,
        1e100,
        1e30,
        1e-30,
        1e-300,
        f64::MIN_POSITIVE,
        5e-324,
        0.0,
        -1.0,
        -f64::MAX,
    ];
    vals.extend(v.min);
    vals.extend(v.max);
    if let Some(s) = v.start {
        vals.extend([s * (1.0 + 1e-15), s * 1e6, s * 1e-6]);
    }
    vals
}

fn check_finite(
    watch: &Watch,
    f: &Fmu,
    md: &ModelDescription,
    case: &str,
    tally: &mut Tally,
) -> bool {
    let reals: Vec<u32> = md
        .vars
        .iter()
        .filter(|v| v.ty == Ty::Real)
        .map(|v| v.vr)
        .collect();
    let mut all_ok = true;
    for &vr in &reals {
        let (s, v) = watch.call(
            || format!("{case}: fmi2GetReal({vr})"),
            || f.get_real(&[vr]),
        );
        tally.calls += 1;
        match s {
            OK => assert!(
                v[0].is_finite(),
                "{case}: fmi2GetReal({vr}) OK with {}",
                v[0]
            ),
            ERROR => {
                tally.getter_refused += 1;
                all_ok = false;
            }
            other => panic!("{case}: fmi2GetReal({vr}) returned {other}"),
        }
    }
    let n = md.n_states;
    let mut x = vec![f64::NAN; n];
    type Getter = unsafe extern "C" fn(Component, *mut f64, usize) -> i32;
    if f.fmu_type == MODEL_EXCHANGE {
        let getters: [(&str, Getter); 3] = [
            ("fmi2GetContinuousStates", fmi2GetContinuousStates),
            ("fmi2GetDerivatives", fmi2GetDerivatives),
            (
                "fmi2GetNominalsOfContinuousStates",
                fmi2GetNominalsOfContinuousStates,
            ),
        ];
        for (name, g) in getters {
            x.fill(f64::NAN);
            let s = watch.call(
                || format!("{case}: {name}"),
                || unsafe { g(f.c, x.as_mut_ptr(), n) },
            );
            tally.calls += 1;
            match s {
                OK => assert!(
                    x.iter().all(|v| v.is_finite()),
                    "{case}: {name} OK with {x:?}"
                ),
                ERROR => tally.getter_refused += 1,
                other => panic!("{case}: {name} returned {other}"),
            }
        }
    } else {
        let mut t = f64::NAN;
        let s = watch.call(
            || format!("{case}: fmi2GetRealStatus"),
            || unsafe { fmi2GetRealStatus(f.c, 2, &mut t) },
        );
        tally.calls += 1;
        assert!(
            s != OK || t.is_finite(),
            "{case}: fmi2LastSuccessfulTime {t}"
        );
        let outs: Vec<u32> = md
            .vars
            .iter()
            .filter(|v| v.ty == Ty::Real && v.causality == "output")
            .map(|v| v.vr)
            .collect();
        let orders = vec![1; outs.len()];
        let mut d = vec![f64::NAN; outs.len()];
        let s = watch.call(
            || format!("{case}: fmi2GetRealOutputDerivatives"),
            || unsafe {
                fmi2GetRealOutputDerivatives(
                    f.c,
                    outs.as_ptr(),
                    outs.len(),
                    orders.as_ptr(),
                    d.as_mut_ptr(),
                )
            },
        );
        tally.calls += 1;
        match s {
            OK => assert!(
                d.iter().all(|v| v.is_finite()),
                "{case}: output derivatives {d:?}"
            ),
            ERROR => tally.getter_refused += 1,
            other => panic!("{case}: fmi2GetRealOutputDerivatives returned {other}"),
        }
    }
    // Directional derivative of every derivative and output with respect to the states.
    let unknowns: Vec<u32> = md
        .vars
        .iter()
        .filter(|v| v.ty == Ty::Real && (v.derivative.is_some() || v.causality == "output"))
        .map(|v| v.vr)
        .collect();
    let seed = vec![1.0; md.state_vrs.len()];
    let mut dv = vec![f64::NAN; unknowns.len()];
    let s = watch.call(
        || format!("{case}: fmi2GetDirectionalDerivative"),
        || unsafe {
            fmi2GetDirectionalDerivative(
                f.c,
                unknowns.as_ptr(),
                unknowns.len(),
                md.state_vrs.as_ptr(),
                md.state_vrs.len(),
                seed.as_ptr(),
                dv.as_mut_ptr(),
            )
        },
    );
    tally.calls += 1;
    match s {
        OK => assert!(
            dv.iter().all(|v| v.is_finite()),
            "{case}: directional {dv:?}"
        ),
        ERROR => tally.getter_refused += 1,
        other => panic!("{case}: fmi2GetDirectionalDerivative returned {other}"),
    }
    all_ok
}

fn run_case(watch: &Watch, md: &ModelDescription, ty: i32, v: &Var, value: f64, t: &mut Tally) {
    let case = format!("{} {} {} = {value:e}", md.model_identifier, ty, v.name);
    t.cases += 1;
    let f = Fmu::instantiate(md, ty, "extreme", false);
    let errors = f.env.errors();
    let s = watch.call(
        || format!("{case}: fmi2SetReal"),
        || f.set_real(&[v.vr], &[value]),
    );
    t.calls += 1;
    match s {
        OK => {}
        ERROR => {
            assert_eq!(f.env.errors(), errors + 1, "{case}: refusal not logged");
            t.set_refused += 1;
            return;
        }
        other => panic!("{case}: fmi2SetReal returned {other}"),
    }
    assert_eq!(f.setup(None), OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, OK);
    let errors = f.env.errors();
    let s = watch.call(
        || format!("{case}: fmi2ExitInitializationMode"),
        || unsafe { fmi2ExitInitializationMode(f.c) },
    );
    t.calls += 1;
    match s {
        OK => {}
        WARNING => t.init_warning += 1,
        ERROR => {
            assert!(f.env.errors() > errors, "{case}: refusal not logged");
            t.init_refused += 1;
            return;
        }
        other => panic!("{case}: fmi2ExitInitializationMode returned {other}"),
    }
    check_finite(watch, &f, md, &case, t);
    if ty == CO_SIMULATION {
        let h = 1e-3;
        for k in 0..5 {
            let errors = f.env.errors();
            let s = watch.call(
                || format!("{case}: fmi2DoStep #{k}"),
                || f.do_step(k as f64 * h, h),
            );
            t.calls += 1;
            match s {
                OK => {}
                ERROR => {
                    assert!(f.env.errors() > errors, "{case}: failed step not logged");
                    t.step_failed += 1;
                    break;
                }
                other => panic!("{case}: fmi2DoStep returned {other}"),
            }
            check_finite(watch, &f, md, &case, t);
        }
        // One long step: the internal step limit ends it in bounded time if nothing else does
        // (for the largest and smallest values only, to keep the test short).
        let mut now = f64::NAN;
        let long = value == f64::MAX || value == 5e-324;
        if long && unsafe { fmi2GetRealStatus(f.c, 2, &mut now) } == OK {
            let s = watch.call(
                || format!("{case}: fmi2DoStep(h = 1e6)"),
                || f.do_step(now, 1e6),
            );
            t.calls += 1;
            assert!(s == OK || s == ERROR, "{case}: long step returned {s}");
            check_finite(watch, &f, md, &case, t);
        }
    } else {
        // ME: move the time and the states a little, as an importer would.
        for k in 1..4 {
            let tt = k as f64 * 1e-3;
            let s = watch.call(
                || format!("{case}: fmi2SetTime"),
                || unsafe {
                    fmi2EnterContinuousTimeMode(f.c);
                    fmi2SetTime(f.c, tt)
                },
            );
            t.calls += 1;
            assert!(s == OK || s == ERROR, "{case}: fmi2SetTime returned {s}");
            check_finite(watch, &f, md, &case, t);
        }
    }
}

#[test]
fn every_parameter_at_its_extremes_returns_in_bounded_time() {
    let limit = hard_common::env_u64("EXTREME_CALL_LIMIT_S", 20) as f64;
    let watch = Watch::start(limit);
    let mut tally = Tally::default();
    for model in ["MotionStageAlpha", "MotionStageBeta"] {
        let md = ModelDescription::load(model);
        let params: Vec<Var> = md
            .vars
            .iter()
            .filter(|v| v.ty == Ty::Real && v.causality == "parameter")
            .cloned()
            .collect();
        for ty in [CO_SIMULATION, MODEL_EXCHANGE] {
            for v in &params {
                for value in values_for(v) {
                    run_case(&watch, &md, ty, v, value, &mut tally);
                }
            }
        }
    }
    let slowest = watch.slowest.lock().unwrap().clone();
    println!("{tally:?}");
    println!("slowest call: {:.3} s ({})", slowest.0, slowest.1);
    assert!(tally.cases > 400, "{tally:?}");
}
