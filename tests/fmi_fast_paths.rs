//! The fast paths of a master's communication point (a step with nothing set since the last,
//! served from the last integrator step's dense output or integrated; a read of the states):
//! the general path's results bit for bit, in both FMI versions, and its checks and messages
//! for every argument they refuse and every integration that fails.

mod fmi_support;
use fmi_support::*;

use motion_stage::instance::{AnyCore, FmuType, Instance, LogSink, Status};
use motion_stage::solver::Stats;

struct Quiet;

impl LogSink for Quiet {
    fn log(&self, _: Status, _: &str, _: &str) {}
}

/// Which interface a run goes through.
#[derive(Clone, Copy, Debug)]
enum Api {
    Fmi2,
    Fmi3,
}

/// `n` steps of `h`: the states after every step, the outputs after every 10th and a mixed
/// read after every 7th, as bits, and the stats. `log_calls` turns on the category that sends
/// every call down the general path.
fn grid(system: System, api: Api, log_calls: bool, h: f64, n: usize) -> (Vec<u64>, Stats) {
    let mut inst = match api {
        Api::Fmi2 => Instance::new(
            "i",
            FmuType::CoSimulation,
            guid(system),
            false,
            Box::new(Quiet),
        )
        .map_err(|e| e.0)
        .unwrap(),
        Api::Fmi3 => Instance::new3(
            "i",
            FmuType::CoSimulation,
            motion_stage::instance::model_description::instantiation_token(system),
            false,
            Box::new(Quiet),
        )
        .map_err(|e| e.0)
        .unwrap(),
    };
    if log_calls {
        assert_eq!(inst.set_debug_logging(true, &["logCalls"]), Status::Ok);
    }
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let states = state_vrs(system);
    let outputs = output_vrs(system);
    let mixed = [states[1], outputs[0], states[0]];
    let mut bits = Vec::new();
    let mut read = |inst: &mut Instance, vrs: &[u32]| {
        let mut out = vec![0.0; vrs.len()];
        let s = match api {
            Api::Fmi2 => inst.get_real(vrs, &mut out),
            Api::Fmi3 => inst.get_float64(vrs, &mut out),
        };
        assert_eq!(s, Status::Ok);
        bits.extend(out.iter().map(|x| x.to_bits()));
    };
    for k in 0..n {
        let t = k as f64 * h;
        let s = match api {
            Api::Fmi2 => inst.do_step(t, h),
            Api::Fmi3 => inst.do_step3(t, h).0,
        };
        assert_eq!(s, Status::Ok);
        read(&mut inst, &states);
        if k % 10 == 0 {
            read(&mut inst, &outputs);
        }
        if k % 7 == 0 {
            read(&mut inst, &mixed);
        }
    }
    let st = match &inst.core {
        AnyCore::Alpha(c) => c.integrator.stats(),
        AnyCore::Beta(c) => c.integrator.stats(),
    };
    (bits, st)
}

#[test]
fn fast_paths_give_the_general_paths_run() {
    for system in SYSTEMS {
        for api in [Api::Fmi2, Api::Fmi3] {
            // 0.5 s at 10 kHz, most points within a step; 2 s at 20 Hz, most points taking
            // several steps.
            for (h, n) in [(1e-4, 5000), (5e-2, 40)] {
                let (fast, st_fast) = grid(system, api, false, h, n);
                let (general, st_general) = grid(system, api, true, h, n);
                assert!(fast == general, "{system:?} {api:?} h {h}: the runs differ");
                assert_eq!(st_fast, st_general, "{system:?} {api:?} h {h}");
                let served = st_fast.served_from_dense_output as usize;
                if h < 1e-3 {
                    assert!(served > n * 4 / 5, "{system:?} {api:?}: {st_fast:?}");
                } else {
                    assert!(
                        served < n / 2 && st_fast.steps as usize > 4 * n,
                        "{system:?} {api:?}: {st_fast:?}"
                    );
                }
            }
        }
    }
}

/// An integration that fails within a step of the fast path (too many internal steps, with a
/// tiny `max_step`) fails as on the general path: the same status, the same message, the
/// instance in its error state.
#[test]
fn an_integration_that_fails_fails_as_on_the_general_path() {
    for system in SYSTEMS {
        let messages: Vec<Vec<String>> = [false, true]
            .into_iter()
            .map(|log_calls| {
                let f = Fmu::cs(system);
                if log_calls {
                    let cat = std::ffi::CString::new("logCalls").unwrap();
                    assert_eq!(fmi2SetDebugLogging(f.c, 1, 1, [cat.as_ptr()].as_ptr()), OK);
                }
                assert_eq!(f.set_real(VR_MAX_STEP, 1e-9), OK);
                f.init();
                assert_eq!(f.step(0.0, 1e-4), OK, "{:?}", f.errors());
                assert_eq!(f.step(1e-4, 1.0), ERR);
                let errors = f.errors();
                assert_eq!(
                    f.step(1e-4, 1e-4),
                    ERR,
                    "the instance is in its error state"
                );
                errors
            })
            .collect();
        expect_last_error(&messages[0], &["fmi2DoStep", "integration from t = 0.0001"]);
        assert_eq!(messages[0], messages[1], "{system:?}");
    }
}

/// On a fine grid, where a correct step would be served from dense output, every argument the
/// general path refuses is refused with its message, and the instance goes on.
#[test]
fn a_step_or_read_the_fast_paths_cannot_take_is_refused_as_before() {
    for system in SYSTEMS {
        let f = Fmu::cs(system);
        f.init();
        for k in 0..20 {
            assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
        }
        let t = 20.0 * 1e-4;
        for (tc, h, needle) in [
            (t + 1e-6, 1e-4, "currentCommunicationPoint"),
            (f64::NAN, 1e-4, "currentCommunicationPoint"),
            (t, f64::NAN, "communicationStepSize"),
            (t, 0.0, "communicationStepSize"),
            (t, -1e-4, "communicationStepSize"),
            (t, f64::INFINITY, "communicationStepSize"),
            (t, -0.0, "communicationStepSize"),
            (t, -f64::NAN, "communicationStepSize"),
            (t, f64::NEG_INFINITY, "communicationStepSize"),
            (t, 1e-300, "below the time resolution"),
            (t, 5e-324, "below the time resolution"),
        ] {
            assert_eq!(f.step(tc, h), ERR, "tc {tc}, h {h}");
            f.expect_error(&["fmi2DoStep", needle]);
        }
        assert_eq!(f.step(t, 1e-4), OK, "{:?}", f.errors());
        let states = state_vrs(system);
        let mut out = vec![0.0; 3];
        let bad = [states[0], 9999, states[1]];
        assert_eq!(fmi2GetReal(f.c, bad.as_ptr(), 3, out.as_mut_ptr()), ERR);
        f.expect_error(&["fmi2GetReal", "9999"]);
        let x = f.reals(&states);
        assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
        assert_eq!(f.step(t + 1e-4, 1e-4), OK);
    }
}

/// A stop time set in fmi2SetupExperiment bounds the steps served from dense output too.
#[test]
fn a_step_past_the_stop_time_is_refused_within_a_step() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.00205), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    assert_eq!(fmi2ExitInitializationMode(f.c), OK);
    for k in 0..20 {
        assert_eq!(f.step(k as f64 * 1e-4, 1e-4), OK);
    }
    assert_eq!(f.step(20.0 * 1e-4, 1e-4), ERR);
    f.expect_error(&["fmi2DoStep", "stopTime"]);
    assert_eq!(f.step(20.0 * 1e-4, 0.5e-4), OK, "{:?}", f.errors());
}
