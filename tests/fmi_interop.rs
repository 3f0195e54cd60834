//! What importers other than FMPy rely on: states listed in state-vector order, Integer forms of
//! the enumerated options, sets of unchanged values that change nothing, quiet default logging,
//! and a complete, reproducible model description header.

mod fmi_support;
use fmi_support::*;

use std::ffi::CString;

use motion_stage::instance::model_description::{model_description_xml, AUTHOR};
use motion_stage::instance::{AnyCore, FmuType, Instance, LogSink, Status};
use motion_stage::model::{Alpha, Beta, StageModel};
use motion_stage::solver::Stats;

/// `(name, valueReference, derivative attribute)` of every ScalarVariable, in XML order.
fn scalar_variables(xml: &str) -> Vec<(String, u32, Option<usize>)> {
    let attr = |tag: &str, key: &str| -> Option<String> {
        let pat = format!(" {key}=\"");
        let i = tag.find(&pat)? + pat.len();
        let j = tag[i..].find('"')? + i;
        Some(tag[i..j].to_string())
    };
    xml.split("<ScalarVariable ")
        .skip(1)
        .map(|chunk| {
            let body = &chunk[..chunk.find("</ScalarVariable>").unwrap()];
            let open = format!(" {}", &body[..body.find('>').unwrap()]);
            (
                attr(&open, "name").unwrap(),
                attr(&open, "valueReference").unwrap().parse().unwrap(),
                attr(&format!(" {body}"), "derivative").map(|d| d.parse().unwrap()),
            )
        })
        .collect()
}

fn derivative_indices(xml: &str) -> Vec<usize> {
    let ders = &xml[xml.find("<Derivatives>").unwrap()..xml.find("</Derivatives>").unwrap()];
    ders.split("index=\"")
        .skip(1)
        .map(|t| t[..t.find('"').unwrap()].parse().unwrap())
        .collect()
}

fn state_names(s: System) -> &'static [&'static str] {
    match s {
        System::Alpha => &Alpha::STATE_NAMES,
        System::Beta => &Beta::STATE_NAMES,
    }
}

/// The map an importer such as FMI++ builds: the k-th entry of `Derivatives` is the derivative
/// of the k-th state, whose variable its `derivative` attribute names.
#[test]
fn states_and_derivatives_are_listed_in_state_vector_order() {
    for s in SYSTEMS {
        let xml = model_description_xml(s);
        let vars = scalar_variables(&xml);
        let ders = derivative_indices(&xml);
        assert!(ders.windows(2).all(|w| w[0] < w[1]), "{s:?}: {ders:?}");
        // Position of each state variable, taken through the derivative attributes.
        let states: Vec<usize> = ders.iter().map(|&d| vars[d - 1].2.unwrap()).collect();
        assert!(states.windows(2).all(|w| w[0] < w[1]), "{s:?}: {states:?}");
        let names: Vec<&str> = states.iter().map(|&i| vars[i - 1].0.as_str()).collect();
        assert_eq!(names, state_names(s), "{s:?}");
        let der_names: Vec<String> = ders.iter().map(|&d| vars[d - 1].0.clone()).collect();
        let expected: Vec<String> = names.iter().map(|n| format!("der({n})")).collect();
        assert_eq!(der_names, expected, "{s:?}");
        // The value references the map yields are the ones fmi2GetContinuousStates orders.
        let vrs: Vec<u32> = states.iter().map(|&i| vars[i - 1].1).collect();
        assert_eq!(vrs, state_vrs(s), "{s:?}");
        let dvrs: Vec<u32> = ders.iter().map(|&d| vars[d - 1].1).collect();
        assert_eq!(dvrs, derivative_vrs(s), "{s:?}");
    }
}

#[test]
fn model_description_names_author_copyright_and_a_fixed_generation_date() {
    for s in SYSTEMS {
        let xml = model_description_xml(s);
        let root = &xml[xml.find("<fmiModelDescription").unwrap()..];
        let root = &root[..root.find('>').unwrap()];
        assert!(root.contains(&format!("author=\"{AUTHOR}\"")), "{root}");
        assert!(root.contains(" license=\"MIT\""), "{root}");
        assert!(
            root.contains(&format!(
                "copyright=\"Copyright (c) 2026 {AUTHOR}; MIT license\""
            )),
            "{root}"
        );
        let date = root.split("generationDateAndTime=\"").nth(1).unwrap();
        let date = &date[..date.find('"').unwrap()];
        // xs:dateTime in UTC, and the same text in every build.
        assert_eq!(date.len(), 20, "{date}");
        assert!(date.ends_with('Z') && date.as_bytes()[10] == b'T', "{date}");
        assert_eq!(model_description_xml(s), xml);
    }
}

// ----- the Integer forms of the enumerated options -----------------------------------------

/// An instance in Initialization Mode, where the options can be both set and read.
fn configuring() -> Fmu {
    let f = Fmu::cs(System::Beta);
    assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    f
}

fn integer(f: &Fmu, vr: u32) -> i32 {
    let mut v = [0];
    assert_eq!(fmi2GetInteger(f.c, [vr].as_ptr(), 1, v.as_mut_ptr()), OK);
    v[0]
}

#[test]
fn integer_forms_are_declared_with_the_enumeration_values() {
    for s in SYSTEMS {
        let xml = model_description_xml(s);
        for (name, mapping, max) in [
            ("reference_source_int", "1 = internal_ramp, 2 = external", 2),
            ("solver_int", "1 = auto, 2 = dopri5, 3 = rodas5p", 3),
        ] {
            let at = xml
                .find(&format!("<ScalarVariable name=\"{name}\""))
                .unwrap();
            let sv = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
            assert!(sv.contains(mapping), "{sv}");
            assert!(
                sv.contains(&format!("<Integer min=\"1\" max=\"{max}\" start=\"1\"/>")),
                "{sv}"
            );
            assert!(sv.contains("causality=\"parameter\" variability=\"fixed\""));
        }
        // The enumerations stay for the tools that show them.
        assert!(xml.contains("<Enumeration declaredType=\"ReferenceSource\" start=\"1\"/>"));
        assert!(xml.contains("<Enumeration declaredType=\"SolverMethod\" start=\"1\"/>"));
    }
}

#[test]
fn both_forms_hold_one_value() {
    for (e, i, n) in [
        (VR_REFERENCE_SOURCE, VR_REFERENCE_SOURCE_INT, 2),
        (VR_SOLVER, VR_SOLVER_INT, 3),
    ] {
        for (set, other) in [(e, i), (i, e)] {
            let f = configuring();
            for v in (1..=n).rev() {
                assert_eq!(f.set_integer(set, v), OK);
                assert_eq!(integer(&f, other), v, "set {set}, read {other}");
                assert_eq!(integer(&f, set), v);
            }
            assert_eq!(f.set_integer(set, n + 1), ERR);
            f.expect_error(&["allowed are 1 = ", ", 2 = ", &format!("= {}", n + 1)]);
        }
    }
}

/// Tools that write every parameter write the untouched form's default: it must not undo the
/// value set through the other form, in either order; two different non-default values are an
/// error that changes nothing.
#[test]
fn a_default_through_one_form_keeps_a_value_set_through_the_other() {
    for (first, second) in [(VR_SOLVER, VR_SOLVER_INT), (VR_SOLVER_INT, VR_SOLVER)] {
        let f = configuring();
        assert_eq!(f.set_integer(first, 3), OK);
        assert_eq!(f.set_integer(second, 1), OK);
        assert_eq!(integer(&f, VR_SOLVER), 3);
        assert_eq!(f.set_integer(second, 3), OK);
        assert_eq!(f.set_integer(second, 2), ERR);
        f.expect_error(&["solver", "conflicts", "= 3"]);
        assert_eq!(
            integer(&f, VR_SOLVER_INT),
            3,
            "a refused set changes nothing"
        );
        // The same form may change its own value, back to the default too.
        assert_eq!(f.set_integer(first, 2), ERR, "the other form holds 3");
        let f = configuring();
        assert_eq!(f.set_integer(second, 1), OK);
        assert_eq!(f.set_integer(first, 2), OK);
        assert_eq!(f.set_integer(first, 1), OK);
        assert_eq!(integer(&f, second), 1);
        assert_eq!(f.set_integer(second, 3), OK);
        assert_eq!(integer(&f, first), 3);
    }
}

/// The Integer form selects the reference: the run equals one configured through the
/// enumeration, and differs from the internal ramp.
#[test]
fn the_integer_form_selects_the_external_reference() {
    let run = |vr: Option<u32>| {
        let f = Fmu::cs(System::Beta);
        if let Some(vr) = vr {
            assert_eq!(f.set_integer(vr, 2), OK);
        }
        f.init();
        let mut out = Vec::new();
        for k in 0..200 {
            let t = k as f64 * 1e-3;
            assert_eq!(f.set_real(VR_R, 2e-3 * t), OK);
            assert_eq!(f.set_real(VR_R_DOT, 2e-3), OK);
            assert_eq!(f.step(t, 1e-3), OK);
            out.push(f.real(VR_Q_T));
        }
        out
    };
    let by_int = run(Some(VR_REFERENCE_SOURCE_INT));
    assert_eq!(by_int, run(Some(VR_REFERENCE_SOURCE)));
    assert_ne!(by_int, run(None));
}

// ----- unchanged values ------------------------------------------------------------------

struct Quiet;
impl LogSink for Quiet {
    fn log(&self, _: Status, _: &str, _: &str) {}
}

fn instance(s: System, t: FmuType) -> Instance {
    Instance::new("i", t, guid(s), false, Box::new(Quiet))
        .map_err(|e| e.0)
        .unwrap()
}

fn stats(inst: &Instance) -> Stats {
    match &inst.core {
        AnyCore::Alpha(c) => c.integrator.stats(),
        AnyCore::Beta(c) => c.integrator.stats(),
    }
}

const INPUTS: [u32; 4] = [VR_R, VR_R_DOT, VR_R_DDOT, VR_F_EXT];
const TUNABLE: [u32; 3] = [VR_K_P, VR_K_I, VR_K_D];

fn all_reals(s: System) -> Vec<u32> {
    let mut v = state_vrs(s);
    v.extend(output_vrs(s));
    v
}

/// A run of 0.6 s at 10 kHz (finer than most internal steps, so that most points are served
/// from dense output); `touch` sets every input and tunable parameter to the value it has
/// before each step. Returns every state and output at every step, and the stats.
fn cs_run(s: System, plant_only: bool, touch: bool) -> (Vec<u64>, Stats) {
    let mut inst = instance(s, FmuType::CoSimulation);
    assert_eq!(
        inst.set_boolean(&[VR_USE_INTERNAL_CONTROLLER], &[i32::from(!plant_only)]),
        Status::Ok
    );
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let vrs = all_reals(s);
    let mut trace = Vec::new();
    let mut out = vec![0.0; vrs.len()];
    let mut force = 0.0;
    for k in 0..6000 {
        let t = k as f64 * 1e-4;
        if plant_only && k % 500 == 0 {
            // A force changing now and then, held in between.
            force = 8.0 + (k / 500) as f64;
            assert_eq!(inst.set_real(&[VR_F_EXT], &[force]), Status::Ok);
        }
        if touch {
            let mut now = [0.0; 7];
            let all: Vec<u32> = INPUTS.iter().chain(&TUNABLE).copied().collect();
            assert_eq!(inst.get_real(&all, &mut now), Status::Ok);
            assert_eq!(now[3], force);
            assert_eq!(inst.set_real(&all, &now), Status::Ok);
            assert_eq!(inst.set_boolean(&[VR_USE_FEEDFORWARD], &[1]), Status::Error);
        }
        assert_eq!(inst.do_step(t, 1e-4), Status::Ok);
        assert_eq!(inst.get_real(&vrs, &mut out), Status::Ok);
        trace.extend(out.iter().map(|x| x.to_bits()));
    }
    (trace, stats(&inst))
}

#[test]
fn unchanged_sets_before_every_step_change_nothing_in_co_simulation() {
    for s in SYSTEMS {
        for plant_only in [false, true] {
            let (plain, st_plain) = cs_run(s, plant_only, false);
            let (touched, st_touched) = cs_run(s, plant_only, true);
            assert!(
                plain == touched,
                "{s:?} plant_only {plant_only}: not bit-identical"
            );
            // Same steps, and the same communication points served from dense output.
            assert_eq!(st_plain, st_touched, "{s:?} plant_only {plant_only}");
            if !plant_only {
                assert!(
                    st_plain.served_from_dense_output > 3000,
                    "{s:?}: {st_plain:?}"
                );
            }
        }
    }
}

/// A changed value restarts the integrator at the communication point, as before; -0.0 counts
/// as a change from 0.0 (bitwise comparison).
#[test]
fn a_changed_value_restarts_the_integrator() {
    for (value, restarts) in [(0.0, false), (-0.0, true), (1e-300, true)] {
        let mut inst = instance(System::Beta, FmuType::CoSimulation);
        assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        assert_eq!(inst.exit_initialization_mode(), Status::Ok);
        // Steady slipping: internal steps span several communication points.
        for k in 0..10000 {
            assert_eq!(inst.do_step(k as f64 * 1e-4, 1e-4), Status::Ok);
        }
        let mut served = stats(&inst).served_from_dense_output;
        let mut restarted = 0;
        for k in 10000..10100 {
            assert_eq!(inst.set_real(&[VR_F_EXT], &[value]), Status::Ok);
            assert_eq!(inst.do_step(k as f64 * 1e-4, 1e-4), Status::Ok);
            let now = stats(&inst).served_from_dense_output;
            restarted += usize::from(now == served);
            served = now;
        }
        if restarts {
            // Only the first set of the new value is a change.
            assert!(restarted >= 1, "{value}");
        } else {
            assert!(
                restarted < 50,
                "{value}: {restarted} of 100 steps not served"
            );
        }
    }
}

/// Model Exchange: the same derivatives and outputs with and without the sets (tunable
/// parameters in Event Mode, inputs in Continuous-Time Mode), on an explicit Euler run.
#[test]
fn unchanged_sets_change_nothing_in_model_exchange() {
    for s in SYSTEMS {
        let run = |touch: bool| {
            let mut inst = instance(s, FmuType::ModelExchange);
            assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
            assert_eq!(inst.enter_initialization_mode(), Status::Ok);
            assert_eq!(inst.exit_initialization_mode(), Status::Ok);
            let n = s.n_states();
            let vrs = all_reals(s);
            let mut x = vec![0.0; n];
            let mut dx = vec![0.0; n];
            let mut out = vec![0.0; vrs.len()];
            let mut trace = Vec::new();
            for k in 0..2000 {
                if k % 100 == 0 {
                    // An event iteration in both runs; the sets of the tunable parameters only
                    // in one.
                    if k > 0 {
                        assert_eq!(inst.enter_event_mode(), Status::Ok);
                    }
                    if touch {
                        let mut g = [0.0; 3];
                        assert_eq!(inst.get_real(&TUNABLE, &mut g), Status::Ok);
                        assert_eq!(inst.set_real(&TUNABLE, &g), Status::Ok);
                    }
                    let mut info = Default::default();
                    assert_eq!(inst.new_discrete_states(&mut info), Status::Ok);
                    assert_eq!(inst.enter_continuous_time_mode(), Status::Ok);
                }
                let t = k as f64 * 1e-5;
                assert_eq!(inst.set_time(t), Status::Ok);
                if touch {
                    let mut u = [0.0; 4];
                    assert_eq!(inst.get_real(&INPUTS, &mut u), Status::Ok);
                    assert_eq!(inst.set_real(&INPUTS, &u), Status::Ok);
                }
                assert_eq!(inst.get_continuous_states(&mut x), Status::Ok);
                assert_eq!(inst.get_derivatives(&mut dx), Status::Ok);
                assert_eq!(inst.get_real(&vrs, &mut out), Status::Ok);
                trace.extend(dx.iter().chain(&out).map(|v| v.to_bits()));
                for i in 0..n {
                    x[i] += 1e-5 * dx[i];
                }
                assert_eq!(inst.set_continuous_states(&x), Status::Ok);
            }
            trace
        };
        assert!(run(false) == run(true), "{s:?}");
    }
}

// ----- logging -------------------------------------------------------------------------

fn logged(categories: Option<&[&str]>) -> Vec<String> {
    let log = LogRecorder::new();
    let cb = log.callbacks();
    let name = CString::new("inst").unwrap();
    let g = CString::new(guid(System::Beta)).unwrap();
    let c = fmi2Instantiate(
        name.as_ptr(),
        fmi2CoSimulation,
        g.as_ptr(),
        std::ptr::null(),
        &cb,
        0,
        1,
    );
    assert!(!c.is_null());
    if let Some(cats) = categories {
        let owned: Vec<CString> = cats.iter().map(|s| CString::new(*s).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        assert_eq!(fmi2SetDebugLogging(c, 1, ptrs.len(), ptrs.as_ptr()), OK);
    }
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    for k in 0..10 {
        assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), OK);
    }
    assert_eq!(fmi2DoStep(c, 0.5, 1e-3, 1), ERR);
    fmi2FreeInstance(c);
    log.take().into_iter().map(|r| r.category).collect()
}

#[test]
fn logging_on_without_categories_logs_events_and_errors_but_not_calls() {
    for cats in [None, Some(&[][..])] {
        let got = logged(cats);
        assert!(!got.iter().any(|c| c == "logCalls"), "{got:?}");
        assert!(got.iter().any(|c| c == "logEvents"), "{got:?}");
        assert!(got.iter().any(|c| c == "logStatusError"), "{got:?}");
    }
    let calls = logged(Some(&["logCalls"]));
    assert!(
        calls.iter().filter(|c| *c == "logCalls").count() >= 13,
        "{calls:?}"
    );
    assert!(!calls.iter().any(|c| c == "logEvents"), "{calls:?}");
    // Errors explain a failed call whatever the filter.
    assert!(calls.iter().any(|c| c == "logStatusError"), "{calls:?}");
}

/// Plant only with the PID in the master at 1 kHz: `F_ext` changes at every communication
/// point, where the integrator restarts with its step size, method and controller memory.
/// Against the same coupled loop at `rel_tol = 1e-12`, the error stays within the global error
/// target of the integrator (10 `rel_tol` of the signal ranges).
/// A master's PID loop on beta in plant-only mode, 3 s at 1 kHz: the signals it reads before
/// each step and the integrator's stats. `log_calls`: with the `logCalls` category on, every
/// `set_real` takes the general path instead of the fast one for inputs.
fn pid_loop(rel_tol: f64, log_calls: bool) -> (Vec<[f64; 7]>, Stats) {
    let mut inst = instance(System::Beta, FmuType::CoSimulation);
    if log_calls {
        assert_eq!(inst.set_debug_logging(true, &["logCalls"]), Status::Ok);
    }
    assert_eq!(inst.set_real(&[VR_REL_TOL], &[rel_tol]), Status::Ok);
    assert_eq!(
        inst.set_boolean(&[VR_USE_INTERNAL_CONTROLLER], &[0]),
        Status::Ok
    );
    assert_eq!(inst.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    let mut k = [0.0; 3];
    assert_eq!(inst.get_real(&TUNABLE, &mut k), Status::Ok);
    let read = [VR_E, VR_E_B, VR_V_T, VR_V_B, VR_Z, VR_E_INT, VR_E_DOT];
    let mut row = [0.0; 7];
    let mut trace = Vec::new();
    for s in 0..3000 {
        assert_eq!(inst.get_real(&read, &mut row), Status::Ok);
        trace.push(row);
        let u = -(k[0] * row[0] + k[1] * row[5] + k[2] * row[6]);
        assert_eq!(inst.set_real(&[VR_F_EXT], &[u]), Status::Ok);
        assert_eq!(inst.do_step(s as f64 * 1e-3, 1e-3), Status::Ok);
    }
    (trace, stats(&inst))
}

/// The fast path of `set_real` for inputs sets them as the general path does: the same run
/// bit for bit, the same steps.
#[test]
fn inputs_set_on_the_fast_path_give_the_general_paths_run() {
    let (fast, st_fast) = pid_loop(1e-6, false);
    let (general, st_general) = pid_loop(1e-6, true);
    let bits = |t: &[[f64; 7]]| -> Vec<u64> { t.iter().flatten().map(|x| x.to_bits()).collect() };
    assert!(bits(&fast) == bits(&general), "the runs differ");
    assert_eq!(st_fast, st_general);
}

#[test]
fn a_master_pid_loop_is_as_accurate_as_the_tolerance() {
    let (x, st) = pid_loop(1e-6, false);
    let (reference, _) = pid_loop(1e-12, false);
    let mut worst = 0.0f64;
    for j in 0..6 {
        let col = |t: &[[f64; 7]]| t.iter().map(|r| r[j]).collect::<Vec<_>>();
        let (a, b) = (col(&x), col(&reference));
        let range = b.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - b.iter().copied().fold(f64::INFINITY, f64::min);
        let err = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        worst = worst.max(err / range);
    }
    assert!(worst < 1e-5, "{worst:e}");
    // The master's loop settles (the table follows the ramp), so the restarts did work.
    assert!(x[2999][0].abs() < 1e-5, "e = {}", x[2999][0]);
    // One restart per communication point, and not more than a few rejected steps per second.
    assert!(st.steps >= 3000 && st.rejected_steps < 200, "{st:?}");
}
