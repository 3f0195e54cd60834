//! Stale handles: a freed FMU state or instance is refused even when the next state or instance
//! takes its place (the same slot, and with a plain allocator the same address). A second
//! fmi2FreeFMUstate of an old handle must not free the importer's live state.
//!
//! `cargo test --test hard_handles -- --nocapture`

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
use std::ptr;

use motion_stage as _;

const MODELS: [&str; 2] = ["MotionStageAlpha", "MotionStageBeta"];

/// One use of a handle, returning the status.
type Use<'a> = Box<dyn Fn() -> i32 + 'a>;

fn get_state(f: &Fmu) -> FmuState {
    let mut s: FmuState = ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(f.c, &mut s) }, OK);
    assert!(!s.is_null());
    s
}

fn q_t(f: &Fmu, md: &ModelDescription) -> f64 {
    let (s, v) = f.get_real(&[md.vr("q_t")]);
    assert_eq!(s, OK);
    v[0]
}

#[test]
fn stale_fmu_states_are_refused_after_reuse() {
    let mut refused = 0;
    for model in MODELS {
        let md = ModelDescription::load(model);
        for ty in [MODEL_EXCHANGE, CO_SIMULATION] {
            let f = Fmu::instantiate(&md, ty, "handles", false);
            f.init();
            if ty == CO_SIMULATION {
                assert_eq!(f.do_step(0.0, 1e-3), OK);
            }
            let q_before = q_t(&f, &md);
            // Free a state, then take a new one: it takes the freed slot (and memory).
            let old = get_state(&f);
            let mut s = old;
            assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
            assert!(s.is_null(), "fmi2FreeFMUstate sets the handle to NULL");
            let live = get_state(&f);
            // Every use of the old handle is refused and logged; the live state is untouched.
            let uses: [(&str, Use); 5] = [
                (
                    "free",
                    Box::new(|| {
                        let mut o = old;
                        unsafe { fmi2FreeFMUstate(f.c, &mut o) }
                    }),
                ),
                ("set", Box::new(|| unsafe { fmi2SetFMUstate(f.c, old) })),
                (
                    "size",
                    Box::new(|| {
                        let mut n = 0;
                        unsafe { fmi2SerializedFMUstateSize(f.c, old, &mut n) }
                    }),
                ),
                (
                    "serialize",
                    Box::new(|| {
                        let mut b = vec![0u8; 4096];
                        unsafe { fmi2SerializeFMUstate(f.c, old, b.as_mut_ptr(), b.len()) }
                    }),
                ),
                (
                    "get into",
                    Box::new(|| {
                        let mut o = old;
                        unsafe { fmi2GetFMUstate(f.c, &mut o) }
                    }),
                ),
            ];
            for (what, call) in uses.iter() {
                let errors = f.env.errors();
                assert_eq!(call(), ERROR, "{model}/{ty}: {what} of a freed state");
                assert_eq!(f.env.errors(), errors + 1, "{model}/{ty}: {what} is logged");
                refused += 1;
            }
            if old != live {
                eprintln!("{model}/{ty}: new handle {live:p} differs from the old {old:p}");
            }
            // The live state still works: it restores and frees with OK.
            if ty == CO_SIMULATION {
                assert_eq!(f.do_step(1e-3, 1e-3), OK);
                assert_ne!(q_t(&f, &md), q_before);
            }
            assert_eq!(unsafe { fmi2SetFMUstate(f.c, live) }, OK);
            assert_eq!(q_t(&f, &md), q_before);
            let mut l = live;
            assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut l) }, OK);
            let mut l = live;
            assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut l) }, ERROR);
        }
    }
    println!("stale FMU state uses refused: {refused}");
}

#[test]
fn states_are_refused_by_instances_after_their_free() {
    // A state handle keeps naming its state only; freeing and reusing many slots never lets an
    // old handle reach a newer state.
    let md = ModelDescription::load(MODELS[1]);
    let f = Fmu::instantiate(&md, CO_SIMULATION, "churn", false);
    f.init();
    let mut freed = Vec::new();
    let mut t = 0.0;
    for k in 0..200 {
        let mut s = get_state(&f);
        freed.push(s);
        if k % 3 == 0 {
            assert_eq!(f.do_step(t, 1e-4), OK);
            t += 1e-4;
        }
        assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
    }
    let live: Vec<FmuState> = (0..8).map(|_| get_state(&f)).collect();
    for &old in &freed {
        assert!(!live.contains(&old), "a handle was handed out twice");
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, old) }, ERROR);
    }
    for mut s in live {
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, OK);
        assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
    }
}

#[test]
fn stale_instances_are_refused_after_reuse() {
    for model in MODELS {
        let md = ModelDescription::load(model);
        for ty in [MODEL_EXCHANGE, CO_SIMULATION] {
            let a = Fmu::instantiate(&md, ty, "first", false);
            a.init();
            let old = a.c;
            drop(a); // fmi2FreeInstance
            let b = Fmu::instantiate(&md, ty, "second", false);
            b.init();
            if ty == CO_SIMULATION {
                assert_eq!(b.do_step(0.0, 1e-3), OK);
            }
            let q = q_t(&b, &md);
            let errors = b.env.errors();
            // Use after free: every call on the old handle is refused.
            let mut v = [0.0];
            let vr = [md.vr("q_t")];
            unsafe {
                assert_eq!(fmi2GetReal(old, vr.as_ptr(), 1, v.as_mut_ptr()), ERROR);
                assert_eq!(fmi2SetReal(old, vr.as_ptr(), 1, [1.0].as_ptr()), ERROR);
                assert_eq!(fmi2Reset(old), ERROR);
                assert_eq!(fmi2Terminate(old), ERROR);
                assert_eq!(fmi2DoStep(old, 1e-3, 1e-3, 1), ERROR);
                let mut s: FmuState = ptr::null_mut();
                assert_eq!(fmi2GetFMUstate(old, &mut s), ERROR);
                assert!(s.is_null());
                // Double free: must not free the new instance.
                fmi2FreeInstance(old);
            }
            // The new instance did not see any of it and still works.
            assert_eq!(b.env.errors(), errors, "{model}/{ty}");
            assert_eq!(q_t(&b, &md), q);
            if ty == CO_SIMULATION {
                assert_eq!(b.do_step(1e-3, 1e-3), OK);
            }
            assert_ne!(
                b.c, old,
                "{model}/{ty}: the new instance got the old handle"
            );
            let mut s = get_state(&b);
            assert_eq!(unsafe { fmi2FreeFMUstate(b.c, &mut s) }, OK);
        }
    }
}

#[test]
fn foreign_and_forged_handles_are_refused() {
    let md = ModelDescription::load(MODELS[0]);
    let f = Fmu::instantiate(&md, CO_SIMULATION, "forged", false);
    f.init();
    let s = get_state(&f);
    let base = s as usize;
    // A live handle with another kind or generation (other tests of this binary run at the same
    // time, so a neighbouring index may be live), the component handle as a state and back.
    let mut tried = 0;
    for delta in [1usize << 24, 1 << 28, 1 << 32, 1 << 40, 1 << 63] {
        let forged = base.wrapping_add(delta) as FmuState;
        assert_eq!(unsafe { fmi2SetFMUstate(f.c, forged) }, ERROR);
        let c = (f.c as usize).wrapping_add(delta) as Component;
        assert_eq!(unsafe { fmi2Terminate(c) }, ERROR);
        tried += 2;
    }
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, f.c as FmuState) }, ERROR);
    assert_eq!(unsafe { fmi2Terminate(s as Component) }, ERROR);
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, s) }, OK);
    let mut s = s;
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
    println!("forged handles refused: {}", tried + 2);
}
