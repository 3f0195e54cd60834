//! Call-sequence fuzzer over the exported FMI 3.0 functions of both models.
//!
//! A seeded generator picks random calls with random, often invalid arguments (value
//! references, counts, NULL arrays, NaN/Inf/huge values, communication points, step sizes, FMU
//! states, corrupted serialized buffers, stale handles) on up to three live instances of
//! MotionStageAlpha and MotionStageBeta, in both interfaces. The test keeps its own model of
//! the FMI 3.0 state machine (FMI 3.0.2 sections 2.3, 3.2 and 4.2, written from the standard,
//! not from the library's masks) as a set of possible states, since a failed step may or may
//! not leave the instance in its error state. After each call the status must be one the model
//! allows from at least one possible state; the set is then narrowed to the successors.
//!
//! Checked on every call: the status is fmi3OK, fmi3Warning or fmi3Error (never Discard or
//! Fatal); a call that no possible state allows is an fmi3Error; every fmi3Error is logged with
//! the instance's own environment; an OK never comes with a non-finite Float64 or a Boolean
//! other than 0/1; `lastSuccessfulTime` of an OK step is the step's end; corrupted serialized
//! states are refused; fmi3Reset always brings the instance back.
//!
//! `cargo test --test fmi3_fuzz` runs `FUZZ_CALLS` calls (default 200,000); `HARD_SEED` replays a
//! run.

mod fmi3_support;
mod hard_common;

use fmi3_support::*;
use hard_common::{env_u64, seed, Rng};
use std::collections::{BTreeMap, HashMap};
use std::ptr;

#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
enum St {
    Inst,
    Init,
    Event,
    Cont,
    Step,
    Term,
    Err,
}
use St::*;

/// A set of possible states.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
struct Set(u8);

impl Set {
    fn one(s: St) -> Set {
        Set(1 << s as u8)
    }
    fn has(self, s: St) -> bool {
        self.0 & (1 << s as u8) != 0
    }
    fn add(&mut self, s: St) {
        self.0 |= 1 << s as u8;
    }
    fn iter(self) -> impl Iterator<Item = St> {
        [Inst, Init, Event, Cont, Step, Term, Err]
            .into_iter()
            .filter(move |&s| self.has(s))
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
enum Call {
    EnterInit,
    ExitInit,
    EnterEvent,
    Terminate,
    Reset,
    GetF64,
    SetF64,
    GetI64,
    SetI64,
    GetBool,
    SetBool,
    DoStep,
    EnterCont,
    Completed,
    SetTime,
    SetStates,
    GetDerivs,
    Update,
    GetState,
    SetState,
    Deserialize,
    Directional,
    Clock,
    Config,
}

const CALLS: [Call; 24] = [
    Call::EnterInit,
    Call::ExitInit,
    Call::EnterEvent,
    Call::Terminate,
    Call::Reset,
    Call::GetF64,
    Call::SetF64,
    Call::GetI64,
    Call::SetI64,
    Call::GetBool,
    Call::SetBool,
    Call::DoStep,
    Call::EnterCont,
    Call::Completed,
    Call::SetTime,
    Call::SetStates,
    Call::GetDerivs,
    Call::Update,
    Call::GetState,
    Call::SetState,
    Call::Deserialize,
    Call::Directional,
    Call::Clock,
    Call::Config,
];

/// Whether the standard allows `call` in state `s` of an instance of the given interface
/// (FMI 3.0.2: the "Allowed Function Calls" of each state; Co-Simulation without Event Mode).
fn allowed(call: Call, s: St, cs: bool) -> bool {
    let me = !cs;
    match call {
        Call::EnterInit => s == Inst,
        Call::ExitInit => s == Init,
        Call::EnterEvent => me && s == Cont,
        Call::Terminate => matches!(s, Event | Cont | Step),
        Call::Reset | Call::GetState => true,
        Call::GetF64 | Call::GetI64 | Call::GetBool => true,
        Call::SetF64 => matches!(s, Inst | Init | Event | Cont | Step),
        Call::SetI64 | Call::SetBool => matches!(s, Inst | Init | Event | Step),
        Call::DoStep => cs && s == Step,
        Call::EnterCont => me && s == Event,
        Call::Completed => me && s == Cont,
        Call::SetTime => me && matches!(s, Event | Cont),
        Call::SetStates => me && s == Cont,
        Call::GetDerivs => me && matches!(s, Init | Event | Cont | Term | Err),
        Call::Update => me && s == Event,
        Call::SetState | Call::Deserialize => true,
        Call::Directional => matches!(s, Init | Event | Cont | Step | Term | Err),
        // No clocks and no structural parameters: never an OK with a value reference.
        Call::Clock | Call::Config => false,
    }
}

/// The state after an OK `call` in `s`.
fn after_ok(call: Call, s: St, cs: bool) -> St {
    match call {
        Call::EnterInit => Init,
        Call::ExitInit if cs => Step,
        Call::ExitInit => Event,
        Call::EnterEvent => Event,
        Call::EnterCont => Cont,
        Call::Terminate => Term,
        Call::Reset => Inst,
        _ => s,
    }
}

struct Live {
    fmu: Fmu3,
    cs: bool,
    states: Set,
    /// The model time after initialization (only tracked in Co-Simulation).
    t: f64,
}

fn vr(rng: &mut Rng, s: System) -> u32 {
    if rng.chance(0.1) {
        return *rng.pick(&[VR_TIME, 999, u32::MAX, 27, 63, 64]);
    }
    loop {
        let v = &VARIABLES[rng.below(VARIABLES.len() as u64) as usize];
        if v.in_system(s) || rng.chance(0.2) {
            return v.vr;
        }
    }
}

fn value(rng: &mut Rng, vr: u32) -> f64 {
    let typical = match vr {
        VR_K_P => 2e4,
        VR_K_I => 1e6,
        VR_K_D => 200.0,
        VR_REL_TOL => 1e-6,
        VR_R | VR_R_DOT | VR_R_DDOT | VR_Z => 1e-3,
        VR_F_EXT => 1.0,
        _ => 1.0,
    };
    if rng.chance(0.7) {
        typical * rng.uniform(0.5, 1.5)
    } else {
        rng.nasty_f64(typical)
    }
}

#[test]
fn random_call_sequences_follow_the_fmi3_state_machine() {
    let calls = env_u64("FUZZ_CALLS", 200_000);
    let seed = seed();
    let mut rng = Rng::new(seed);
    let mut live: Vec<Live> = Vec::new();
    // Saved FMU states: handle -> (model states then, time, interface, system).
    let mut saved: BTreeMap<usize, (Set, f64, bool, System)> = BTreeMap::new();
    let mut counts: HashMap<(Call, fmi3Status), u64> = HashMap::new();
    for n in 0..calls {
        if live.is_empty() || (live.len() < 3 && rng.chance(0.01)) {
            let s = *rng.pick(&SYSTEMS);
            let cs = rng.chance(0.5);
            live.push(Live {
                fmu: Fmu3::new(s, cs),
                cs,
                states: Set::one(Inst),
                t: 0.0,
            });
            continue;
        }
        if rng.chance(0.002) {
            let k = rng.below(live.len() as u64) as usize;
            drop(live.swap_remove(k));
            continue;
        }
        let k = rng.below(live.len() as u64) as usize;
        let l = &mut live[k];
        // Calls that move an instance forward are picked more often than the ones that end a
        // run (terminate, reset), so that the runs get far.
        let call = if rng.chance(0.4) {
            if l.cs {
                *rng.pick(&[
                    Call::EnterInit,
                    Call::ExitInit,
                    Call::DoStep,
                    Call::DoStep,
                    Call::DoStep,
                ])
            } else {
                *rng.pick(&[
                    Call::EnterInit,
                    Call::ExitInit,
                    Call::EnterCont,
                    Call::SetStates,
                    Call::Completed,
                ])
            }
        } else {
            let c = *rng.pick(&CALLS);
            if matches!(c, Call::Reset | Call::Terminate) && rng.chance(0.7) {
                Call::GetF64
            } else {
                c
            }
        };
        let (c, sys, cs) = (l.fmu.c, l.fmu.system, l.cs);
        let states0 = l.states;
        let ctx = || format!("seed {seed} call {n}: {call:?} on {sys:?} cs={cs} in {states0:?}");
        let mut step_end = None;
        let mut new_states: Option<Set> = None;
        let status = match call {
            Call::EnterInit => {
                let stop = rng.chance(0.3).then(|| rng.nasty_f64(2.0));
                let start = if rng.chance(0.9) {
                    0.0
                } else {
                    rng.nasty_f64(1.0)
                };
                let st = fmi3EnterInitializationMode(
                    c,
                    rng.chance(0.5) as u8,
                    rng.nasty_f64(1e-6),
                    start,
                    stop.is_some() as u8,
                    stop.unwrap_or(0.0),
                );
                if st == OK {
                    l.t = start;
                }
                st
            }
            Call::ExitInit => fmi3ExitInitializationMode(c),
            Call::EnterEvent => fmi3EnterEventMode(c),
            Call::Terminate => fmi3Terminate(c),
            Call::Reset => {
                let st = fmi3Reset(c);
                assert_eq!(st, OK, "{}", ctx());
                l.t = 0.0;
                st
            }
            Call::GetF64 => {
                let vrs: Vec<u32> = (0..rng.below(4)).map(|_| vr(&mut rng, sys)).collect();
                let n_values = if rng.chance(0.05) {
                    vrs.len() + 1
                } else {
                    vrs.len()
                };
                let mut out = vec![0.0; n_values];
                let st = l.fmu.get_f64(&vrs, &mut out);
                if st == OK {
                    assert!(out.iter().all(|v| v.is_finite()), "{} {out:?}", ctx());
                }
                st
            }
            Call::SetF64 => {
                let vrs: Vec<u32> = (0..rng.below(3)).map(|_| vr(&mut rng, sys)).collect();
                let vals: Vec<f64> = vrs.iter().map(|&v| value(&mut rng, v)).collect();
                let p = if rng.chance(0.03) && !vrs.is_empty() {
                    ptr::null()
                } else {
                    vrs.as_ptr()
                };
                unsafe { fmi3SetFloat64(c, p, vrs.len(), vals.as_ptr(), vals.len()) }
            }
            Call::GetI64 => {
                let v = if rng.chance(0.7) {
                    *rng.pick(&[VR_SOLVER, VR_REFERENCE_SOURCE])
                } else {
                    vr(&mut rng, sys)
                };
                let mut out = [0i64];
                unsafe { fmi3GetInt64(c, [v].as_ptr(), 1, out.as_mut_ptr(), 1) }
            }
            Call::SetI64 => {
                let v = if rng.chance(0.7) {
                    *rng.pick(&[VR_SOLVER, VR_REFERENCE_SOURCE])
                } else {
                    vr(&mut rng, sys)
                };
                let x = *rng.pick(&[1i64, 2, 3, 0, -1, 4, i64::MAX, 1 << 33]);
                l.fmu.set_int64(v, x)
            }
            Call::GetBool => {
                let v = if rng.chance(0.7) {
                    *rng.pick(&[VR_USE_FEEDFORWARD, VR_LINEARLY_STABLE])
                } else {
                    vr(&mut rng, sys)
                };
                let mut out = [7u8];
                let st = unsafe { fmi3GetBoolean(c, [v].as_ptr(), 1, out.as_mut_ptr(), 1) };
                if st == OK {
                    assert!(out[0] <= 1, "{}", ctx());
                }
                st
            }
            Call::SetBool => {
                let v = if rng.chance(0.7) {
                    *rng.pick(&[VR_USE_FEEDFORWARD, VR_USE_INTERNAL_CONTROLLER])
                } else {
                    vr(&mut rng, sys)
                };
                l.fmu.set_boolean(v, rng.below(256) as u8)
            }
            Call::DoStep => {
                let h = if rng.chance(0.9) {
                    1e-3
                } else {
                    rng.nasty_f64(1e-3)
                };
                let tc = if rng.chance(0.9) {
                    l.t
                } else {
                    rng.nasty_f64(l.t.max(1e-3))
                };
                let (st, last) = l.fmu.step(tc, h);
                if st == OK {
                    assert_eq!(last, tc + h, "{}", ctx());
                    step_end = Some(tc + h);
                }
                st
            }
            Call::EnterCont => fmi3EnterContinuousTimeMode(c),
            Call::Completed => {
                let (mut a, mut b) = (9u8, 9u8);
                let st = unsafe { fmi3CompletedIntegratorStep(c, 1, &mut a, &mut b) };
                if st == OK {
                    assert_eq!((a, b), (0, 0), "{}", ctx());
                }
                st
            }
            Call::SetTime => fmi3SetTime(c, rng.nasty_f64(0.5)),
            Call::SetStates => {
                let n = if rng.chance(0.9) {
                    sys.n_states()
                } else {
                    rng.below(8) as usize
                };
                let x: Vec<f64> = (0..n).map(|_| rng.nasty_f64(1e-3)).collect();
                unsafe { fmi3SetContinuousStates(c, x.as_ptr(), n) }
            }
            Call::GetDerivs => {
                let n = if rng.chance(0.9) {
                    sys.n_states()
                } else {
                    rng.below(8) as usize
                };
                let mut d = vec![0.0; n];
                let st = unsafe { fmi3GetContinuousStateDerivatives(c, d.as_mut_ptr(), n) };
                if st == OK {
                    assert!(d.iter().all(|v| v.is_finite()), "{}", ctx());
                }
                st
            }
            Call::Update => {
                let mut f = [9u8; 5];
                let mut t = 0.0;
                let [a, b, cc, d, e] = &mut f;
                let st = unsafe { fmi3UpdateDiscreteStates(c, a, b, cc, d, e, &mut t) };
                if st == OK {
                    assert_eq!(f, [0; 5], "{}", ctx());
                }
                st
            }
            Call::GetState => {
                let mut h: fmi3FMUState = ptr::null_mut();
                let st = unsafe { fmi3GetFMUState(c, &mut h) };
                if st == OK {
                    saved.insert(h as usize, (l.states, l.t, cs, sys));
                    if rng.chance(0.5) {
                        // Also through the serialized form, corrupted now and then.
                        let mut size = 0usize;
                        assert_eq!(unsafe { fmi3SerializedFMUStateSize(c, h, &mut size) }, OK);
                        let mut buf = vec![0u8; size];
                        assert_eq!(
                            unsafe { fmi3SerializeFMUState(c, h, buf.as_mut_ptr(), size) },
                            OK
                        );
                        let corrupt = rng.chance(0.5);
                        if corrupt {
                            let i = rng.below(size as u64) as usize;
                            buf[i] ^= 1 << rng.below(8);
                        }
                        let mut h2: fmi3FMUState = ptr::null_mut();
                        let st2 =
                            unsafe { fmi3DeserializeFMUState(c, buf.as_ptr(), size, &mut h2) };
                        if corrupt {
                            assert_eq!(st2, ERR, "{}: a corrupted state was accepted", ctx());
                            assert!(h2.is_null());
                            assert!(!l.fmu.errors().is_empty(), "{}", ctx());
                        } else {
                            assert_eq!(st2, OK, "{}", ctx());
                            saved.insert(h2 as usize, (l.states, l.t, cs, sys));
                        }
                    }
                }
                st
            }
            Call::SetState | Call::Deserialize => {
                let handles: Vec<usize> = saved.keys().copied().collect();
                let h = if handles.is_empty() || rng.chance(0.1) {
                    rng.next_u64() as usize
                } else {
                    *rng.pick(&handles)
                };
                let st = fmi3SetFMUState(c, h as fmi3FMUState);
                if st == OK {
                    let (states, t, scs, ssys) = saved[&h];
                    assert_eq!(
                        (scs, ssys),
                        (cs, sys),
                        "{}: a foreign state was accepted",
                        ctx()
                    );
                    new_states = Some(states);
                    l.t = t;
                } else if let Some(&(_, _, scs, ssys)) = saved.get(&h) {
                    assert!((scs, ssys) != (cs, sys), "{}: own state refused", ctx());
                }
                if st == OK && rng.chance(0.3) {
                    let mut hh = h as fmi3FMUState;
                    assert_eq!(unsafe { fmi3FreeFMUState(c, &mut hh) }, OK);
                    saved.remove(&h);
                }
                st
            }
            Call::Directional => {
                let unknowns = [*rng.pick(&[VR_DER_V_T, VR_E, VR_Q_T, VR_M_T])];
                let knowns = [*rng.pick(&[VR_Q_T, VR_V_T, VR_R, VR_K_P])];
                let seed_v = [rng.nasty_f64(1.0)];
                let mut out = [0.0];
                let st = unsafe {
                    fmi3GetDirectionalDerivative(
                        c,
                        unknowns.as_ptr(),
                        1,
                        knowns.as_ptr(),
                        1,
                        seed_v.as_ptr(),
                        1,
                        out.as_mut_ptr(),
                        1,
                    )
                };
                if st == OK {
                    assert!(out[0].is_finite(), "{}", ctx());
                }
                st
            }
            Call::Clock => {
                let mut v = [0u8];
                unsafe { fmi3GetClock(c, [vr(&mut rng, sys)].as_ptr(), 1, v.as_mut_ptr()) }
            }
            Call::Config => fmi3EnterConfigurationMode(c),
        };
        *counts.entry((call, status)).or_default() += 1;
        assert!(
            status == OK || status == fmi3Warning || status == ERR,
            "{}: status {status}",
            ctx()
        );
        let possible: Vec<St> = l.states.iter().filter(|&s| allowed(call, s, cs)).collect();
        if status == ERR {
            let records = l.fmu.log.take();
            let env = l.fmu.log.env() as usize;
            assert!(
                records
                    .iter()
                    .any(|r| r.status == ERR && r.env == env && !r.message.is_empty()),
                "{}: fmi3Error without a logged error",
                ctx()
            );
            // An error keeps the state, except a step that failed inside (its error state).
            let mut next = l.states;
            if call == Call::DoStep && l.states.has(Step) {
                next.add(Err);
            }
            l.states = next;
        } else {
            assert!(
                !possible.is_empty(),
                "{}: {status} for a call no possible state allows",
                ctx()
            );
            l.log_drain();
            l.states = match new_states {
                Some(s) => s,
                None => {
                    let mut next = Set::default();
                    for s in possible {
                        next.add(after_ok(call, s, cs));
                    }
                    next
                }
            };
            if let Some(t) = step_end {
                l.t = t;
            }
            if call == Call::Reset {
                l.states = Set::one(Inst);
            }
        }
    }
    let oks = counts
        .iter()
        .filter(|((_, s), _)| *s == OK)
        .map(|(_, n)| n)
        .sum::<u64>();
    let steps = counts.get(&(Call::DoStep, OK)).copied().unwrap_or(0);
    eprintln!("seed {seed}: {calls} calls, {oks} OK, {steps} OK steps");
    if calls >= 10_000 {
        assert!(
            oks > calls / 10,
            "too few OK calls: the fuzzer does not reach the states"
        );
        assert!(steps > 100, "too few steps");
    }
    // Unknown handles never crash.
    assert_eq!(fmi3Terminate(ptr::null_mut()), ERR);
}

impl Live {
    fn log_drain(&self) {
        self.fmu.log.take();
    }
}
