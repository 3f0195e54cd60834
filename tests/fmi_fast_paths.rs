//! The fast paths of a master's communication point (a step served from the last integrator
//! step's dense output, a read of the states): the general path's results bit for bit, in both
//! FMI versions, and its checks and messages for every argument they refuse.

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

/// 0.5 s at 10 kHz (most points served from dense output): the states after every step,
/// the outputs after every 10th and a mixed read after every 7th, as bits, and the stats.
/// `log_calls` turns on the category that sends every call down the general path.
fn fine_grid(system: System, api: Api, log_calls: bool) -> (Vec<u64>, Stats) {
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
    for k in 0..5000 {
        let t = k as f64 * 1e-4;
        let s = match api {
            Api::Fmi2 => inst.do_step(t, 1e-4),
            Api::Fmi3 => inst.do_step3(t, 1e-4).0,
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
            let (fast, st_fast) = fine_grid(system, api, false);
            let (general, st_general) = fine_grid(system, api, true);
            assert!(fast == general, "{system:?} {api:?}: the runs differ");
            assert_eq!(st_fast, st_general, "{system:?} {api:?}");
            // Most points lie within a step: the case the fast path of fmi2DoStep serves.
            assert!(
                st_fast.served_from_dense_output > 4000,
                "{system:?} {api:?}: {st_fast:?}"
            );
        }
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
            (t, 1e-300, "below the time resolution"),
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
