//! Call-sequence fuzzer over the exported FMI 2.0 functions of both models.
//!
//! A seeded generator picks random calls with random, often invalid arguments (value references,
//! counts, NULL arrays, NaN/Inf/huge values, states, communication points, step sizes, FMU states
//! and serialized buffers, both fmuTypes) on up to four live instances of MotionStageAlpha and
//! MotionStageBeta. The test keeps its own model of the FMI 2.0 state machine (section 3.2.3 and
//! 4.2.4 of the standard) as a set of possible states, because the standard leaves a few choices
//! open (whether an fmi2Error moves the instance to the Error state, whether fmi2SetFMUstate also
//! restores the call-sequence state). After each call the observed status must be one the model
//! allows from at least one possible state; the set is then narrowed to the successors that agree.
//!
//! Checked on every call: the status is a valid fmi2Status; no Fatal, no Pending; an fmi2Error is
//! logged through the importer's logger with the instance's own componentEnvironment; an OK never
//! comes with a non-finite Real or a Boolean other than 0/1; fmi2LastSuccessfulTime equals the
//! model's time; corrupted serialized states are rejected with fmi2Error and leave the state of
//! the instance unchanged; fmi2Reset always brings the instance back.
//!
//! `cargo test --test hard_fuzz` runs `FUZZ_CALLS` calls (default 100,000); the 10-million run is
//! `FUZZ_CALLS=10000000 cargo test --release --test hard_fuzz -- --nocapture`. `HARD_SEED`
//! replays a run.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
use hard_common::Rng;
use std::collections::{BTreeMap, HashMap};
use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr;

use motion_stage as _;

// ------------------------------------------------------------------------- the state model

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

#[derive(Clone, Copy, PartialEq, Debug)]
struct Br {
    st: St,
    /// Time of the FMU as the model knows it.
    t: f64,
    stop: Option<f64>,
    /// Values inside the allowed ranges but far from the defaults were accepted: steps and
    /// initialization may then fail (with an error, never a NaN with OK).
    wild: bool,
}

impl Br {
    fn fresh() -> Br {
        Br {
            st: St::Inst,
            t: 0.0,
            stop: None,
            wild: false,
        }
    }
    fn with(self, st: St) -> Br {
        Br { st, ..self }
    }
}

const S_OK: u8 = 1 << OK;
const S_WARN: u8 = 1 << WARNING;
const S_DISC: u8 = 1 << DISCARD;
const S_ERR: u8 = 1 << ERROR;
const OKW: u8 = S_OK | S_WARN;

type Outs = Vec<(u8, Br)>;
type Spec = Box<dyn Fn(&Br) -> Outs>;

fn in_st(b: &Br, sts: &[St]) -> bool {
    sts.contains(&b.st)
}

/// A refused call: fmi2Error, and the instance either stays where it is or enters Error.
fn refused(b: &Br) -> Outs {
    vec![(S_ERR, *b), (S_ERR, b.with(St::Err))]
}

/// Valid-argument outcome `ok`, or refused if the call is not allowed in this state.
fn gate(b: &Br, sts: &[St], ok: Outs) -> Outs {
    if in_st(b, sts) {
        ok
    } else {
        refused(b)
    }
}

fn ok_same(b: &Br) -> Outs {
    vec![(OKW, *b)]
}

fn either(b: &Br) -> Outs {
    let mut o = ok_same(b);
    o.extend(refused(b));
    o
}

use St::*;
const GETTABLE: &[St] = &[Init, Event, Cont, Step, Term, Err];

// ------------------------------------------------------------------------- model knowledge

struct Model {
    md: ModelDescription,
    reals: Vec<Var>,
    ints: Vec<Var>,
    bools: Vec<Var>,
    /// Items of each enumeration variable, by name.
    enum_items: HashMap<String, Vec<i32>>,
    categories: Vec<String>,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    ders: Vec<u32>,
}

fn enum_items(xml: &str) -> HashMap<String, Vec<i32>> {
    // TypeDefinitions: <SimpleType name="X"> <Enumeration> <Item ... value="1"/> ...
    let mut types: HashMap<String, Vec<i32>> = HashMap::new();
    for st in xml.split("<SimpleType").skip(1) {
        let name = st.split("name=\"").nth(1).and_then(|s| s.split('"').next());
        let body = &st[..st.find("</SimpleType>").unwrap_or(st.len())];
        let items: Vec<i32> = body
            .split("<Item")
            .skip(1)
            .filter_map(|it| it.split("value=\"").nth(1)?.split('"').next()?.parse().ok())
            .collect();
        if let Some(n) = name {
            types.insert(n.to_string(), items);
        }
    }
    // Map variables to their declaredType's items.
    let mut out = HashMap::new();
    for chunk in xml.split("<ScalarVariable").skip(1) {
        let Some(i) = chunk.find("<Enumeration") else {
            continue;
        };
        let name = chunk
            .split("name=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let e = &chunk[i..];
        if let Some(dt) = e
            .split("declaredType=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
        {
            if let Some(items) = types.get(dt) {
                out.insert(name.to_string(), items.clone());
            }
        }
    }
    out
}

impl Model {
    fn load(id: &str) -> Model {
        let md = ModelDescription::load(id);
        let of = |ty: Ty| {
            md.vars
                .iter()
                .filter(|v| v.ty == ty)
                .cloned()
                .collect::<Vec<_>>()
        };
        let mut ints = of(Ty::Integer);
        ints.extend(of(Ty::Enumeration));
        let categories = md
            .xml
            .split("<Category")
            .skip(1)
            .filter_map(|c| {
                c.split("name=\"")
                    .nth(1)?
                    .split('"')
                    .next()
                    .map(String::from)
            })
            .collect();
        let reals = of(Ty::Real);
        let pick = |f: &dyn Fn(&Var) -> bool| reals.iter().filter(|v| f(v)).map(|v| v.vr).collect();
        Model {
            inputs: pick(&|v| v.causality == "input"),
            outputs: pick(&|v| v.causality == "output"),
            ders: pick(&|v| v.derivative.is_some()),
            enum_items: enum_items(&md.xml),
            bools: of(Ty::Boolean),
            reals,
            ints,
            categories,
            md,
        }
    }

    fn real(&self, vr: u32) -> Option<&Var> {
        self.reals.iter().find(|v| v.vr == vr)
    }
    fn int(&self, vr: u32) -> Option<&Var> {
        self.ints.iter().find(|v| v.vr == vr)
    }
    fn boolean(&self, vr: u32) -> Option<&Var> {
        self.bools.iter().find(|v| v.vr == vr)
    }
}

/// How a set of one variable in state `st` must be answered, given the value's validity.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Verdict {
    Ok,
    Refused,
    /// The standard or the ranges leave it open.
    Either,
}

/// The states in which the standard allows setting `v` (FMI 2.0 section 3.2.3, table of
/// fmi2SetXXX per causality and variability).
fn settable(v: &Var, st: St, me: bool) -> Verdict {
    let ok = |yes: bool| if yes { Verdict::Ok } else { Verdict::Refused };
    match (v.causality.as_str(), v.variability.as_str()) {
        ("parameter", "fixed") => ok(matches!(st, Inst | Init)),
        ("parameter", "tunable") => {
            ok(matches!(st, Inst | Init) || (me && st == Event) || (!me && st == Step))
        }
        ("input", _) => ok(matches!(st, Inst | Init)
            || (me && matches!(st, Event | Cont))
            || (!me && st == Step)),
        (_, "constant") => Verdict::Refused,
        _ if v.initial == "exact" || v.initial == "approx" => match st {
            Inst => Verdict::Ok,
            Init => Verdict::Either,
            _ => Verdict::Refused,
        },
        _ => Verdict::Refused,
    }
}

fn combine(a: Verdict, b: Verdict) -> Verdict {
    use Verdict::*;
    match (a, b) {
        (Refused, _) | (_, Refused) => Refused,
        (Either, _) | (_, Either) => Either,
        _ => Ok,
    }
}

// ------------------------------------------------------------------------- the fuzzer

struct Inst {
    fmu: Fmu,
    model: usize,
    me: bool,
    brs: Vec<Br>,
    /// FMU states made by this instance, with the model's knowledge at the time.
    states: Vec<(FmuState, Vec<Br>)>,
}

struct Blob {
    bytes: Vec<u8>,
    model: usize,
    me: bool,
    snap: Vec<Br>,
}

#[derive(Default)]
struct Stats {
    calls: u64,
    per_fn: BTreeMap<&'static str, u64>,
    per_status: [u64; 6],
    instances: u64,
    corrupted_blobs: u64,
    doubtful: u64,
}

struct Fuzzer {
    seed: u64,
    rng: Rng,
    models: [Model; 2],
    live: Vec<Inst>,
    blobs: Vec<Blob>,
    stats: Stats,
    trace: Vec<String>,
}

const MAX_LIVE: usize = 4;

/// Known findings to step over while their fix is pending: `FUZZ_ALLOW=tag1,tag2`.
fn allowed(tag: &str) -> bool {
    static ALLOW: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ALLOW
        .get_or_init(|| std::env::var("FUZZ_ALLOW").unwrap_or_default())
        .split(',')
        .any(|t| t == tag)
}

fn vec_ptr<T>(v: &[T], null: bool) -> *const T {
    if null {
        ptr::null()
    } else {
        v.as_ptr()
    }
}

impl Fuzzer {
    fn new(seed: u64) -> Self {
        Fuzzer {
            seed,
            rng: Rng::new(seed),
            models: [
                Model::load("MotionStageAlpha"),
                Model::load("MotionStageBeta"),
            ],
            live: Vec::new(),
            blobs: Vec::new(),
            stats: Stats::default(),
            trace: Vec::new(),
        }
    }

    fn note(&mut self, f: &'static str, s: String) {
        self.stats.calls += 1;
        *self.stats.per_fn.entry(f).or_default() += 1;
        if self.trace.len() >= 40 {
            self.trace.remove(0);
        }
        self.trace.push(s);
    }

    fn fail(&self, msg: String) -> ! {
        panic!(
            "FUZZ FAILURE (seed {:#x}, call {}): {msg}\nlast calls:\n  {}",
            self.seed,
            self.stats.calls,
            self.trace.join("\n  ")
        );
    }

    /// Checks `status` against the outcomes the model allows, and narrows the branch set.
    fn judge(&mut self, i: usize, f: &'static str, status: c_int, outs: Outs, errors_before: u64) {
        if !(0..=5).contains(&status) {
            self.fail(format!("{f} returned {status}, not an fmi2Status"));
        }
        self.stats.per_status[status as usize] += 1;
        if status == FATAL || status == PENDING {
            self.fail(format!("{f} returned {status} (Fatal/Pending)"));
        }
        let bit = 1u8 << status;
        let mut next: Vec<Br> = Vec::new();
        for (mask, b) in outs {
            if mask & bit != 0 && !next.contains(&b) {
                next.push(b);
            }
        }
        let inst = &self.live[i];
        if next.is_empty() {
            let last = inst.fmu.env.log.lock().unwrap().last.clone();
            self.fail(format!(
                "{f} returned {status}, which no possible state allows; model states {:?}; \
                 last log message: {last}",
                inst.brs
            ));
        }
        if status == ERROR && inst.fmu.env.errors() <= errors_before {
            self.fail(format!("{f} returned fmi2Error without logging an error"));
        }
        let log = inst.fmu.env.log.lock().unwrap();
        if log.wrong_env != 0 || log.bad_strings != 0 {
            let (w, b) = (log.wrong_env, log.bad_strings);
            drop(log);
            self.fail(format!(
                "logger got {w} wrong environments, {b} bad strings"
            ));
        }
        drop(log);
        self.live[i].brs = next;
    }

    /// `FUZZ_ALLOW=wild_nonfinite`: tolerate non-finite values with OK after extreme (but
    /// accepted) times, states or parameters, while that finding is open.
    fn excused(&self, i: usize) -> bool {
        allowed("wild_nonfinite") && self.live[i].brs.iter().any(|b| b.wild)
    }

    fn errors(&self, i: usize) -> u64 {
        self.live[i].fmu.env.errors()
    }

    fn all_outs(&self, i: usize, spec: impl Fn(&Br) -> Outs) -> Outs {
        self.live[i].brs.iter().flat_map(&spec).collect()
    }

    fn t_of(&self, i: usize) -> f64 {
        self.live[i].brs[0].t
    }

    // ----------------------------------------------------------------- instances

    fn instantiate(&mut self) {
        let model = self.rng.below(2) as usize;
        let me = self.rng.chance(0.4);
        let ty = if me { MODEL_EXCHANGE } else { CO_SIMULATION };
        let fmu = Fmu::try_instantiate(&self.models[model].md, ty, "fuzz", false);
        self.note(
            "fmi2Instantiate",
            format!("fmi2Instantiate(model {model}, me {me})"),
        );
        let Some(fmu) = fmu else {
            self.fail("fmi2Instantiate returned NULL for a valid GUID and type".into());
        };
        self.stats.instances += 1;
        self.live.push(Inst {
            fmu,
            model,
            me,
            brs: vec![Br::fresh()],
            states: Vec::new(),
        });
    }

    fn free(&mut self, i: usize) {
        let inst = self.live.swap_remove(i);
        for (mut s, _) in inst.states {
            let st = unsafe { fmi2FreeFMUstate(inst.fmu.c, &mut s) };
            self.note("fmi2FreeFMUstate", "fmi2FreeFMUstate(before free)".into());
            if st != OK {
                self.fail(format!("fmi2FreeFMUstate of an own state returned {st}"));
            }
        }
        self.note("fmi2FreeInstance", "fmi2FreeInstance".into());
        drop(inst.fmu);
    }

    fn bad_instantiate(&mut self) {
        let md = &self.models[self.rng.below(2) as usize].md;
        let good = CString::new(md.guid.clone()).unwrap();
        let wrong = CString::new(format!("{} ", md.guid)).unwrap();
        let other = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let name = CString::new("bad").unwrap();
        let env = Env::new(false);
        let cb = callbacks(&env);
        let case = self.rng.below(6);
        let (n, ty, g, f): (
            *const c_char,
            c_int,
            *const c_char,
            *const CallbackFunctions,
        ) = match case {
            0 => (name.as_ptr(), CO_SIMULATION, wrong.as_ptr(), &*cb),
            1 => (name.as_ptr(), MODEL_EXCHANGE, other.as_ptr(), &*cb),
            2 => (name.as_ptr(), CO_SIMULATION, ptr::null(), &*cb),
            3 => (
                name.as_ptr(),
                *self.rng.pick(&[2, -1, 7, c_int::MAX]),
                good.as_ptr(),
                &*cb,
            ),
            4 => (ptr::null(), CO_SIMULATION, good.as_ptr(), &*cb),
            _ => (name.as_ptr(), CO_SIMULATION, good.as_ptr(), ptr::null()),
        };
        let res = CString::new("file:///nonexistent%20dir/").unwrap();
        let c = unsafe { fmi2Instantiate(n, ty, g, res.as_ptr(), f, 0, 0) };
        self.note(
            "fmi2Instantiate",
            format!("fmi2Instantiate(bad case {case})"),
        );
        if !c.is_null() {
            // NULL callbacks (case 5) may be tolerated; anything else must be refused.
            if case != 5 {
                self.fail(format!(
                    "fmi2Instantiate accepted bad arguments (case {case})"
                ));
            }
            unsafe { fmi2FreeInstance(c) };
        } else if case < 4 && env.errors() == 0 {
            self.fail(format!(
                "fmi2Instantiate refused case {case} without logging"
            ));
        }
    }

    fn null_component(&mut self) {
        let mut x = [0.0f64; 8];
        let vr = [0u32; 2];
        let mut s: FmuState = ptr::null_mut();
        let mut sz = 0usize;
        let mut info = EventInfo::default();
        let k = self.rng.below(16);
        let c = ptr::null_mut();
        let st = unsafe {
            match k {
                0 => fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                1 => fmi2EnterInitializationMode(c),
                2 => fmi2ExitInitializationMode(c),
                3 => fmi2Terminate(c),
                4 => fmi2Reset(c),
                5 => fmi2GetReal(c, vr.as_ptr(), 2, x.as_mut_ptr()),
                6 => fmi2SetReal(c, vr.as_ptr(), 2, x.as_ptr()),
                7 => fmi2DoStep(c, 0.0, 1e-3, 1),
                8 => fmi2GetFMUstate(c, &mut s),
                9 => fmi2SerializedFMUstateSize(c, s, &mut sz),
                10 => fmi2GetDerivatives(c, x.as_mut_ptr(), 4),
                11 => fmi2NewDiscreteStates(c, &mut info),
                12 => fmi2SetDebugLogging(c, 1, 0, ptr::null()),
                13 => fmi2FreeFMUstate(c, &mut s),
                14 => {
                    fmi2FreeInstance(c);
                    ERROR
                }
                _ => fmi2GetRealStatus(c, 2, x.as_mut_ptr()),
            }
        };
        self.note("null component", format!("null component call {k} -> {st}"));
        if st != ERROR && st != FATAL {
            self.fail(format!("call {k} with a NULL component returned {st}"));
        }
    }

    // ----------------------------------------------------------------- values

    /// A value for real variable `v`: (value, verdict of the value alone, tame).
    fn real_value(&mut self, v: &Var) -> (f64, Verdict, bool) {
        let in_range = |x: f64| v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
        if self.rng.chance(0.75) {
            let x = tame_real(&mut self.rng, v);
            if x.is_finite() && in_range(x) {
                return (x, Verdict::Ok, true);
            }
        }
        let typical = v
            .start
            .filter(|s| s.is_finite() && *s != 0.0)
            .unwrap_or(1.0);
        let x = match self.rng.below(4) {
            0 => v.min.unwrap_or(-typical) - typical.abs() * 0.5,
            1 => v.max.map(|m| m * 2.0 + 1.0).unwrap_or(1e300),
            _ => self.rng.nasty_f64(typical),
        };
        let verdict = if !x.is_finite() || !in_range(x) {
            Verdict::Refused
        } else {
            Verdict::Either
        };
        (x, verdict, false)
    }

    /// Value references of `n` variables out of `vars`, now and then an unknown or a wrong-type
    /// one.
    fn vrs(&mut self, vars: &[Var], n: usize) -> Vec<u32> {
        (0..n)
            .map(|_| match self.rng.below(20) {
                0 => self.rng.next_u64() as u32,
                1 => u32::MAX,
                _ => self.rng.pick(vars).vr,
            })
            .collect()
    }

    fn count(&mut self) -> usize {
        match self.rng.below(10) {
            0 => 0,
            1..=6 => 1,
            7 | 8 => 2 + self.rng.below(3) as usize,
            _ => 6 + self.rng.below(10) as usize,
        }
    }

    fn set_real(&mut self, i: usize) {
        let model = self.live[i].model;
        let me = self.live[i].me;
        let n = self.count();
        let reals = self.models[model].reals.clone();
        let vrs = self.vrs(&reals, n);
        let mut vals = Vec::with_capacity(n);
        let mut per: Vec<(Option<Var>, Verdict)> = Vec::new();
        let mut tame = true;
        for &vr in &vrs {
            let v = self.models[model].real(vr).cloned();
            let (x, verdict, t) = match &v {
                Some(v) => self.real_value(v),
                None => (self.rng.nasty_f64(1.0), Verdict::Refused, true),
            };
            tame &= t;
            vals.push(x);
            per.push((v, verdict));
        }
        let null = n > 0 && self.rng.chance(0.05);
        let e0 = self.errors(i);
        let st = unsafe {
            fmi2SetReal(
                self.live[i].fmu.c,
                vec_ptr(&vrs, null),
                n,
                vec_ptr(&vals, null),
            )
        };
        self.note(
            "fmi2SetReal",
            format!("fmi2SetReal({vrs:?}, {vals:?}, null {null}) -> {st}"),
        );
        let outs = self.all_outs(i, |b| {
            if !in_st(b, &[Inst, Init, Event, Cont, Step]) || null {
                return refused(b);
            }
            let mut v = Verdict::Ok;
            for (var, val) in &per {
                let s = match var {
                    Some(var) => settable(var, b.st, me),
                    None => Verdict::Refused,
                };
                v = combine(v, combine(s, *val));
            }
            let nb = Br {
                wild: b.wild || !tame,
                ..*b
            };
            match v {
                Verdict::Ok => vec![(OKW, nb)],
                Verdict::Refused => refused(&nb),
                Verdict::Either => {
                    let mut o = vec![(OKW, nb)];
                    o.extend(refused(&nb));
                    o
                }
            }
        });
        self.judge(i, "fmi2SetReal", st, outs, e0);
    }

    fn set_int_or_bool(&mut self, i: usize, boolean: bool) {
        let model = self.live[i].model;
        let me = self.live[i].me;
        let n = self.count().min(4);
        let vars = if boolean {
            self.models[model].bools.clone()
        } else {
            self.models[model].ints.clone()
        };
        if vars.is_empty() {
            return;
        }
        let vrs = self.vrs(&vars, n);
        let mut vals: Vec<c_int> = Vec::new();
        let mut per = Vec::new();
        for &vr in &vrs {
            let v = if boolean {
                self.models[model].boolean(vr).cloned()
            } else {
                self.models[model].int(vr).cloned()
            };
            let (x, vv) = match &v {
                None => (self.rng.next_u64() as c_int, Verdict::Refused),
                Some(v) if boolean => {
                    if self.rng.chance(0.9) {
                        (self.rng.below(2) as c_int, Verdict::Ok)
                    } else {
                        (*self.rng.pick(&[2, -1, c_int::MIN]), Verdict::Either)
                    }
                }
                Some(v) => {
                    let items = self.models[model].enum_items.get(&v.name).cloned();
                    let legal = |x: c_int| match &items {
                        Some(it) => it.contains(&x),
                        None => {
                            v.min.is_none_or(|m| x as f64 >= m)
                                && v.max.is_none_or(|m| x as f64 <= m)
                        }
                    };
                    let x = if self.rng.chance(0.85) {
                        match &items {
                            Some(it) if !it.is_empty() => *self.rng.pick(it),
                            _ => v.start.unwrap_or(0.0) as c_int,
                        }
                    } else {
                        *self.rng.pick(&[0, -1, 4, 99, c_int::MIN, c_int::MAX])
                    };
                    (
                        x,
                        if legal(x) {
                            Verdict::Ok
                        } else {
                            Verdict::Refused
                        },
                    )
                }
            };
            vals.push(x);
            per.push((v, vv));
        }
        let null = n > 0 && self.rng.chance(0.05);
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let st = unsafe {
            if boolean {
                fmi2SetBoolean(c, vec_ptr(&vrs, null), n, vec_ptr(&vals, null))
            } else {
                fmi2SetInteger(c, vec_ptr(&vrs, null), n, vec_ptr(&vals, null))
            }
        };
        let f = if boolean {
            "fmi2SetBoolean"
        } else {
            "fmi2SetInteger"
        };
        self.note(f, format!("{f}({vrs:?}, {vals:?}, null {null}) -> {st}"));
        let outs = self.all_outs(i, |b| {
            if !in_st(b, &[Inst, Init, Event, Step]) || null {
                return refused(b);
            }
            let mut v = Verdict::Ok;
            for (var, vv) in &per {
                let s = match var {
                    Some(var) => settable(var, b.st, me),
                    None => Verdict::Refused,
                };
                v = combine(v, combine(s, *vv));
            }
            match v {
                Verdict::Ok => ok_same(b),
                Verdict::Refused => refused(b),
                Verdict::Either => either(b),
            }
        });
        self.judge(i, f, st, outs, e0);
    }

    fn get_values(&mut self, i: usize) {
        let model = self.live[i].model;
        let kind = self.rng.below(4);
        let n = self.count();
        let (vars, f): (Vec<Var>, &'static str) = match kind {
            0 | 1 => (self.models[model].reals.clone(), "fmi2GetReal"),
            2 => (self.models[model].ints.clone(), "fmi2GetInteger"),
            _ => (self.models[model].bools.clone(), "fmi2GetBoolean"),
        };
        let vrs = self.vrs(&vars, n);
        let known = vrs.iter().all(|&vr| match kind {
            0 | 1 => self.models[model].real(vr).is_some(),
            2 => self.models[model].int(vr).is_some(),
            _ => self.models[model].boolean(vr).is_some(),
        });
        let null = n > 0 && self.rng.chance(0.05);
        let mut xr = vec![f64::NAN; n];
        let mut xi: Vec<c_int> = vec![-7; n];
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let st = unsafe {
            let v = vec_ptr(&vrs, null);
            match kind {
                0 | 1 => fmi2GetReal(
                    c,
                    v,
                    n,
                    if null {
                        ptr::null_mut()
                    } else {
                        xr.as_mut_ptr()
                    },
                ),
                2 => fmi2GetInteger(
                    c,
                    v,
                    n,
                    if null {
                        ptr::null_mut()
                    } else {
                        xi.as_mut_ptr()
                    },
                ),
                _ => fmi2GetBoolean(
                    c,
                    v,
                    n,
                    if null {
                        ptr::null_mut()
                    } else {
                        xi.as_mut_ptr()
                    },
                ),
            }
        };
        self.note(f, format!("{f}({vrs:?}, null {null}) -> {st}"));
        let outs = self.all_outs(i, |b| {
            if !in_st(b, GETTABLE) || null || !known {
                refused(b)
            } else if b.wild && kind <= 1 {
                // After an accepted extreme value a real may be non-finite: then the call is
                // refused, never OK with NaN.
                either(b)
            } else {
                ok_same(b)
            }
        });
        self.judge(i, f, st, outs, e0);
        if st == OK {
            for (k, &vr) in vrs.iter().enumerate() {
                match kind {
                    0 | 1 => {
                        let v = self.models[model].real(vr).unwrap();
                        let start_finite = v.start.is_none_or(|s| s.is_finite());
                        if !xr[k].is_finite() && start_finite && !self.excused(i) {
                            self.fail(format!("fmi2GetReal OK with {} = {}", v.name, xr[k]));
                        }
                    }
                    3 if xi[k] != 0 && xi[k] != 1 => {
                        self.fail(format!("fmi2GetBoolean OK with value {}", xi[k]));
                    }
                    _ => {}
                }
            }
        }
    }

    fn strings(&mut self, i: usize) {
        let n = self.rng.below(3) as usize;
        let vrs: Vec<u32> = (0..n).map(|_| self.rng.below(100) as u32).collect();
        let mut out: Vec<*const c_char> = vec![ptr::null(); n];
        let cs = CString::new("x").unwrap();
        let input: Vec<*const c_char> = vec![cs.as_ptr(); n];
        let set = self.rng.chance(0.5);
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let st = unsafe {
            if set {
                fmi2SetString(c, vrs.as_ptr(), n, input.as_ptr())
            } else {
                fmi2GetString(c, vrs.as_ptr(), n, out.as_mut_ptr())
            }
        };
        let f = if set {
            "fmi2SetString"
        } else {
            "fmi2GetString"
        };
        self.note(f, format!("{f}({vrs:?}) -> {st}"));
        let outs = self.all_outs(i, |b| {
            let sts: &[St] = if set {
                &[Inst, Init, Event, Step]
            } else {
                GETTABLE
            };
            if !in_st(b, sts) || n > 0 {
                refused(b)
            } else {
                ok_same(b)
            }
        });
        self.judge(i, f, st, outs, e0);
    }

    // ----------------------------------------------------------------- life cycle

    fn setup(&mut self, i: usize) {
        let tol_def = self.rng.chance(0.5);
        let tol = if self.rng.chance(0.8) {
            1e-6
        } else {
            self.rng.nasty_f64(1e-4)
        };
        let start = if self.rng.chance(0.85) {
            if self.rng.chance(0.5) {
                0.0
            } else {
                self.rng.uniform(0.0, 1.0)
            }
        } else {
            self.rng.nasty_f64(1.0)
        };
        let stop_def = self.rng.chance(0.3);
        let stop = if self.rng.chance(0.8) {
            start + self.rng.uniform(0.01, 0.5)
        } else {
            self.rng.nasty_f64(1.0)
        };
        let e0 = self.errors(i);
        let st = unsafe {
            fmi2SetupExperiment(
                self.live[i].fmu.c,
                tol_def as c_int,
                tol,
                start,
                stop_def as c_int,
                stop,
            )
        };
        self.note(
            "fmi2SetupExperiment",
            format!("fmi2SetupExperiment({tol_def}, {tol}, {start}, {stop_def}, {stop}) -> {st}"),
        );
        let start_ok = start.is_finite();
        let stop_ok = !stop_def || (stop.is_finite() && stop >= start);
        let tol_ok = !tol_def || (tol.is_finite() && tol > 0.0 && tol < 1.0);
        let tame = start_ok && start.abs() <= 1.0 && (!stop_def || stop - start >= 0.01);
        let outs = self.all_outs(i, |b| {
            if b.st != Inst {
                return refused(b);
            }
            let nb = Br {
                t: start,
                stop: if stop_def { Some(stop) } else { None },
                wild: b.wild || !tame,
                ..*b
            };
            if !start_ok || (stop_def && !(stop.is_finite() && stop >= start)) {
                refused(b)
            } else if stop_ok && tol_ok && tame && start >= 0.0 {
                vec![(OKW, nb)]
            } else {
                let mut o = vec![(OKW, nb)];
                o.extend(refused(b));
                o
            }
        });
        self.judge(i, "fmi2SetupExperiment", st, outs, e0);
    }

    fn simple(&mut self, i: usize, which: u64) {
        let me = self.live[i].me;
        let c = self.live[i].fmu.c;
        let e0 = self.errors(i);
        let (f, st, outs): (&'static str, c_int, Spec) = match which {
            0 => (
                "fmi2EnterInitializationMode",
                unsafe { fmi2EnterInitializationMode(c) },
                Box::new(|b: &Br| gate(b, &[Inst], vec![(OKW, b.with(Init))])),
            ),
            1 => (
                "fmi2ExitInitializationMode",
                unsafe { fmi2ExitInitializationMode(c) },
                Box::new(move |b: &Br| {
                    let next = b.with(if me { Event } else { Step });
                    if b.st != Init {
                        refused(b)
                    } else if b.wild {
                        let mut o = vec![(OKW, next)];
                        o.extend(refused(b));
                        o
                    } else {
                        vec![(OKW, next)]
                    }
                }),
            ),
            2 => (
                "fmi2Terminate",
                unsafe { fmi2Terminate(c) },
                Box::new(|b: &Br| gate(b, &[Event, Cont, Step], vec![(OKW, b.with(Term))])),
            ),
            3 => (
                "fmi2Reset",
                unsafe { fmi2Reset(c) },
                Box::new(|_: &Br| vec![(S_OK, Br::fresh())]),
            ),
            4 => (
                "fmi2EnterEventMode",
                unsafe { fmi2EnterEventMode(c) },
                Box::new(move |b: &Br| {
                    if !me {
                        refused(b)
                    } else {
                        gate(b, &[Event, Cont], vec![(OKW, b.with(Event))])
                    }
                }),
            ),
            5 => (
                "fmi2EnterContinuousTimeMode",
                unsafe { fmi2EnterContinuousTimeMode(c) },
                Box::new(move |b: &Br| {
                    if !me {
                        refused(b)
                    } else {
                        gate(b, &[Event], vec![(OKW, b.with(Cont))])
                    }
                }),
            ),
            _ => (
                "fmi2CancelStep",
                unsafe { fmi2CancelStep(c) },
                Box::new(|b: &Br| refused(b)),
            ),
        };
        self.note(f, format!("{f} -> {st}"));
        let outs = self.all_outs(i, |b| outs(b));
        self.judge(i, f, st, outs, e0);
    }

    fn debug_logging(&mut self, i: usize) {
        let model = self.live[i].model;
        let mut names: Vec<CString> = Vec::new();
        let mut valid = true;
        for _ in 0..self.rng.below(3) {
            if self.rng.chance(0.8) && !self.models[model].categories.is_empty() {
                let c = self.rng.pick(&self.models[model].categories).clone();
                names.push(CString::new(c).unwrap());
            } else {
                names.push(CString::new("noSuchCategory%s%n").unwrap());
                valid = false;
            }
        }
        let ptrs: Vec<*const c_char> = names.iter().map(|c| c.as_ptr()).collect();
        let null = !ptrs.is_empty() && self.rng.chance(0.1);
        // Logging on costs a message per call; keep it rare.
        let on = self.rng.chance(0.1) as c_int;
        let e0 = self.errors(i);
        let st = unsafe {
            fmi2SetDebugLogging(self.live[i].fmu.c, on, ptrs.len(), vec_ptr(&ptrs, null))
        };
        self.note(
            "fmi2SetDebugLogging",
            format!("fmi2SetDebugLogging({on}, {names:?}, null {null}) -> {st}"),
        );
        let outs = self.all_outs(i, |b| {
            if valid && !null {
                ok_same(b)
            } else {
                refused(b)
            }
        });
        self.judge(i, "fmi2SetDebugLogging", st, outs, e0);
        if on == 1 {
            unsafe { fmi2SetDebugLogging(self.live[i].fmu.c, 0, 0, ptr::null()) };
            self.note("fmi2SetDebugLogging", "fmi2SetDebugLogging(off)".into());
        }
    }

    // ----------------------------------------------------------------- Co-Simulation

    fn do_step(&mut self, i: usize) {
        let t = self.t_of(i);
        let me = self.live[i].me;
        let tc_valid = self.rng.chance(0.85);
        let tc = if tc_valid {
            t
        } else {
            match self.rng.below(5) {
                0 => t + 1e-3,
                1 => t - 1e-3,
                2 => t * (1.0 + 1e-3) + 1e-3,
                _ => self.rng.nasty_f64(1.0),
            }
        };
        let h_valid = self.rng.chance(0.85);
        let h = if h_valid {
            self.rng.log_uniform(1e-5, 2e-3)
        } else {
            *self.rng.pick(&[
                0.0,
                -0.0,
                -1e-3,
                f64::NAN,
                f64::INFINITY,
                -f64::INFINITY,
                -1e300,
            ])
        };
        let e0 = self.errors(i);
        let st = unsafe { fmi2DoStep(self.live[i].fmu.c, tc, h, self.rng.below(2) as c_int) };
        self.note(
            "fmi2DoStep",
            format!("fmi2DoStep({tc:e}, {h:e}) -> {st} (model t {t:e})"),
        );
        let outs = self.all_outs(i, |b| {
            if me || b.st != Step {
                return refused(b);
            }
            let tc_ok = (tc - b.t).abs() <= 1e-12 * b.t.abs().max(1.0);
            let tc_bad = !(tc.is_finite() && (tc - b.t).abs() <= 1e-7 * b.t.abs().max(1.0));
            let h_ok = h.is_finite() && h > 0.0 && h < 1.0;
            let h_bad = !(h.is_finite() && h > 0.0);
            let end = b.t + h;
            let past = b.stop.is_some_and(|s| end > s + 1e-6);
            let near = b.stop.is_some_and(|s| (end - s).abs() <= 1e-6);
            let next = Br { t: end, ..*b };
            if tc_bad || h_bad || past {
                return refused(b);
            }
            if !(tc_ok && h_ok) || near {
                let mut o = vec![(OKW, next)];
                o.extend(refused(b));
                return o;
            }
            if b.wild {
                let mut o = vec![(OKW, next), (S_DISC, *b)];
                o.extend(refused(b));
                o
            } else {
                vec![(OKW, next)]
            }
        });
        self.judge(i, "fmi2DoStep", st, outs, e0);
    }

    fn cs_status(&mut self, i: usize) {
        let me = self.live[i].me;
        let which = self.rng.below(5);
        let kind: c_int = if self.rng.chance(0.85) {
            self.rng.below(4) as c_int
        } else {
            99
        };
        let null = self.rng.chance(0.05);
        let c = self.live[i].fmu.c;
        let (mut vi, mut vr, mut vs) = (-7 as c_int, f64::NAN, ptr::null::<c_char>());
        let e0 = self.errors(i);
        let st = unsafe {
            match which {
                0 => fmi2GetStatus(c, kind, if null { ptr::null_mut() } else { &mut vi }),
                1 => fmi2GetRealStatus(c, kind, if null { ptr::null_mut() } else { &mut vr }),
                2 => fmi2GetIntegerStatus(c, kind, if null { ptr::null_mut() } else { &mut vi }),
                3 => fmi2GetBooleanStatus(c, kind, if null { ptr::null_mut() } else { &mut vi }),
                _ => fmi2GetStringStatus(c, kind, if null { ptr::null_mut() } else { &mut vs }),
            }
        };
        let f = [
            "fmi2GetStatus",
            "fmi2GetRealStatus",
            "fmi2GetIntegerStatus",
            "fmi2GetBooleanStatus",
            "fmi2GetStringStatus",
        ][which as usize];
        self.note(f, format!("{f}(kind {kind}, null {null}) -> {st}"));
        // The kinds FMI 2.0 defines for each function when doStep is synchronous.
        let provided = matches!((which, kind), (1, 2) | (3, 3));
        let outs = self.all_outs(i, |b| {
            if me || null || !in_st(b, &[Step, Term, Err]) {
                return refused(b);
            }
            let mut o = if provided && b.st != Err {
                ok_same(b)
            } else {
                either(b)
            };
            o.push((S_DISC, *b));
            o
        });
        self.judge(i, f, st, outs, e0);
        if st == OK && which == 1 && kind == 2 {
            let ok = self.live[i]
                .brs
                .iter()
                .any(|b| (vr - b.t).abs() <= 1e-12 * b.t.abs().max(1.0));
            if !ok {
                self.fail(format!(
                    "fmi2LastSuccessfulTime = {vr}, model times {:?}",
                    self.live[i].brs.iter().map(|b| b.t).collect::<Vec<_>>()
                ));
            }
        }
        if st == OK && which == 3 && kind == 3 && vi != 0 {
            self.fail(format!(
                "fmi2Terminated = {vi}: the model never asks to terminate"
            ));
        }
    }

    fn input_output_derivatives(&mut self, i: usize) {
        let model = self.live[i].model;
        let me = self.live[i].me;
        let set = self.rng.chance(0.5);
        let n = self.count().min(4);
        let pool: Vec<u32> = if set {
            self.models[model].inputs.clone()
        } else {
            self.models[model].outputs.clone()
        };
        let all: Vec<u32> = self.models[model].reals.iter().map(|v| v.vr).collect();
        let vrs: Vec<u32> = (0..n)
            .map(|_| match self.rng.below(10) {
                0 => *self.rng.pick(&all),
                1 => 0xdead_0000 | self.rng.below(100) as u32,
                _ => *self.rng.pick(&pool),
            })
            .collect();
        let orders: Vec<c_int> = (0..n)
            .map(|_| {
                if self.rng.chance(0.85) {
                    1
                } else {
                    *self.rng.pick(&[0, 2, 3, -1])
                }
            })
            .collect();
        let vals: Vec<f64> = (0..n)
            .map(|_| {
                if self.rng.chance(0.85) {
                    self.rng.uniform(-1e-2, 1e-2)
                } else {
                    self.rng.nasty_f64(1.0)
                }
            })
            .collect();
        let null = n > 0 && self.rng.chance(0.05);
        let mut out = vec![f64::NAN; n];
        let members = vrs.iter().all(|v| pool.contains(v));
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let st = unsafe {
            if set {
                fmi2SetRealInputDerivatives(
                    c,
                    vec_ptr(&vrs, null),
                    n,
                    vec_ptr(&orders, null),
                    vec_ptr(&vals, null),
                )
            } else {
                fmi2GetRealOutputDerivatives(
                    c,
                    vec_ptr(&vrs, null),
                    n,
                    vec_ptr(&orders, null),
                    if null {
                        ptr::null_mut()
                    } else {
                        out.as_mut_ptr()
                    },
                )
            }
        };
        let f = if set {
            "fmi2SetRealInputDerivatives"
        } else {
            "fmi2GetRealOutputDerivatives"
        };
        self.note(
            f,
            format!("{f}({vrs:?}, {orders:?}, {vals:?}, null {null}) -> {st}"),
        );
        let orders_ok = orders.iter().all(|&o| o == 1);
        let orders_bad = orders.iter().any(|o| !(0..=1).contains(o));
        let vals_tame = vals.iter().all(|v| v.abs() <= 1e-2);
        let vals_bad = set && vals.iter().any(|v| !v.is_finite());
        let outs = self.all_outs(i, |b| {
            let sts: &[St] = if set {
                &[Inst, Init, Step]
            } else {
                &[Step, Term, Err]
            };
            if me || null || !in_st(b, sts) || !members || orders_bad || vals_bad {
                return refused(b);
            }
            let nb = Br {
                wild: b.wild || (set && !vals_tame),
                ..*b
            };
            // A get after an accepted extreme value may be refused for a non-finite result.
            let may_be_non_finite = b.wild && !set;
            if orders_ok && (vals_tame || !set) && b.st != Err && !may_be_non_finite {
                vec![(OKW, nb)]
            } else {
                let mut o = vec![(OKW, nb)];
                o.extend(refused(&nb));
                o
            }
        });
        self.judge(i, f, st, outs, e0);
        if st == OK && !set && !self.excused(i) {
            if let Some(x) = out.iter().find(|x| !x.is_finite()) {
                self.fail(format!("fmi2GetRealOutputDerivatives OK with {x}"));
            }
        }
    }

    // ----------------------------------------------------------------- Model Exchange

    fn me_vectors(&mut self, i: usize) {
        let model = self.live[i].model;
        let me = self.live[i].me;
        let nx = self.models[model].md.n_states;
        let which = self.rng.below(5);
        let n = if self.rng.chance(0.85) {
            nx
        } else {
            *self.rng.pick(&[0, 1, nx - 1, nx + 1, 100])
        };
        let null = n > 0 && self.rng.chance(0.05);
        let mut buf = vec![f64::NAN; n];
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let p = if null {
            ptr::null_mut()
        } else {
            buf.as_mut_ptr()
        };
        let st = unsafe {
            match which {
                0 => fmi2GetContinuousStates(c, p, n),
                1 => fmi2GetDerivatives(c, p, n),
                2 => fmi2GetNominalsOfContinuousStates(c, p, n),
                _ => fmi2GetEventIndicators(c, p, n),
            }
        };
        let f = [
            "fmi2GetContinuousStates",
            "fmi2GetDerivatives",
            "fmi2GetNominalsOfContinuousStates",
            "fmi2GetEventIndicators",
            "fmi2GetEventIndicators",
        ][which as usize];
        self.note(f, format!("{f}(n {n}, null {null}) -> {st}"));
        let outs = self.all_outs(i, |b| {
            let (sts, ambiguous): (&[St], &[St]) = match which {
                0 => (&[Init, Event, Cont, Term, Err], &[]),
                1 => (&[Event, Cont, Term, Err], &[Init]),
                2 => (&[Inst, Event, Cont, Term, Err], &[Init]),
                _ => (&[Init, Event, Cont, Term, Err], &[]),
            };
            let size_ok = if which >= 3 { n == 0 } else { n == nx };
            if !me || (null && which < 3) || !size_ok {
                return refused(b);
            }
            if in_st(b, ambiguous) || (b.wild && which == 1) {
                either(b)
            } else if in_st(b, sts) {
                ok_same(b)
            } else {
                refused(b)
            }
        });
        self.judge(i, f, st, outs, e0);
        if st == OK && which < 3 && !self.excused(i) {
            if let Some(x) = buf.iter().find(|x| !x.is_finite()) {
                self.fail(format!("{f} OK with {x}"));
            }
            if which == 2 && buf.iter().any(|&x| x <= 0.0) {
                self.fail(format!("{f} OK with a nominal <= 0: {buf:?}"));
            }
        }
    }

    fn me_set(&mut self, i: usize) {
        let model = self.live[i].model;
        let me = self.live[i].me;
        let nx = self.models[model].md.n_states;
        let c = self.live[i].fmu.c;
        match self.rng.below(4) {
            0 => {
                let t = self.t_of(i);
                let tn = if self.rng.chance(0.85) {
                    t + self.rng.log_uniform(1e-6, 1e-2)
                } else {
                    self.rng.nasty_f64(t.max(1.0))
                };
                let e0 = self.errors(i);
                let st = unsafe { fmi2SetTime(c, tn) };
                self.note("fmi2SetTime", format!("fmi2SetTime({tn:e}) -> {st}"));
                let outs = self.all_outs(i, |b| {
                    if !me || !in_st(b, &[Event, Cont]) || !tn.is_finite() {
                        return refused(b);
                    }
                    let nb = Br {
                        t: tn,
                        wild: b.wild || tn.abs() > 1e3,
                        ..*b
                    };
                    if tn >= b.t && tn.abs() <= 1e3 {
                        vec![(OKW, nb)]
                    } else {
                        let mut o = vec![(OKW, nb)];
                        o.extend(refused(b));
                        o
                    }
                });
                self.judge(i, "fmi2SetTime", st, outs, e0);
            }
            1 => {
                let n = if self.rng.chance(0.9) {
                    nx
                } else {
                    *self.rng.pick(&[0, nx - 1, nx + 1])
                };
                let mut x: Vec<f64> = (0..n)
                    .map(|k| {
                        if k == 4 % nx {
                            self.rng.uniform(-2e-6, 2e-6)
                        } else {
                            self.rng.uniform(-1e-3, 1e-3)
                        }
                    })
                    .collect();
                let mut tame = true;
                if n > 0 && self.rng.chance(0.15) {
                    let k = self.rng.below(n as u64) as usize;
                    x[k] = self.rng.nasty_f64(1e-3);
                    tame = false;
                }
                let null = n > 0 && self.rng.chance(0.05);
                let bad = x.iter().any(|v| !v.is_finite());
                let e0 = self.errors(i);
                let st = unsafe { fmi2SetContinuousStates(c, vec_ptr(&x, null), n) };
                self.note(
                    "fmi2SetContinuousStates",
                    format!("fmi2SetContinuousStates({x:?}, null {null}) -> {st}"),
                );
                let outs = self.all_outs(i, |b| {
                    if !me || b.st != Cont || n != nx || null || bad {
                        return refused(b);
                    }
                    let nb = Br {
                        wild: b.wild || !tame,
                        ..*b
                    };
                    if tame {
                        vec![(OKW, nb)]
                    } else {
                        let mut o = vec![(OKW, nb)];
                        o.extend(refused(b));
                        o
                    }
                });
                self.judge(i, "fmi2SetContinuousStates", st, outs, e0);
            }
            2 => {
                let mut info = EventInfo {
                    new_discrete_states_needed: 9,
                    terminate_simulation: 9,
                    ..Default::default()
                };
                let null = self.rng.chance(0.05);
                let e0 = self.errors(i);
                let st = unsafe {
                    fmi2NewDiscreteStates(c, if null { ptr::null_mut() } else { &mut info })
                };
                self.note(
                    "fmi2NewDiscreteStates",
                    format!("fmi2NewDiscreteStates(null {null}) -> {st}"),
                );
                let outs = self.all_outs(i, |b| {
                    if !me || null {
                        refused(b)
                    } else {
                        gate(b, &[Event], ok_same(b))
                    }
                });
                self.judge(i, "fmi2NewDiscreteStates", st, outs, e0);
                if st == OK
                    && (info.new_discrete_states_needed != 0 || info.terminate_simulation != 0)
                {
                    self.fail(format!(
                        "fmi2NewDiscreteStates: {info:?} (the model has no events)"
                    ));
                }
            }
            _ => {
                let (mut ev, mut term) = (9 as c_int, 9 as c_int);
                let null = self.rng.chance(0.05);
                let e0 = self.errors(i);
                let st = unsafe {
                    if null {
                        fmi2CompletedIntegratorStep(c, 1, ptr::null_mut(), ptr::null_mut())
                    } else {
                        fmi2CompletedIntegratorStep(c, 1, &mut ev, &mut term)
                    }
                };
                self.note(
                    "fmi2CompletedIntegratorStep",
                    format!("fmi2CompletedIntegratorStep(null {null}) -> {st}"),
                );
                let outs = self.all_outs(i, |b| {
                    if !me {
                        refused(b)
                    } else if null && b.st == Cont {
                        either(b)
                    } else {
                        gate(b, &[Cont], ok_same(b))
                    }
                });
                self.judge(i, "fmi2CompletedIntegratorStep", st, outs, e0);
                if st == OK && !null && (ev != 0 || term != 0) {
                    self.fail(format!(
                        "fmi2CompletedIntegratorStep asked for event {ev} / terminate {term}"
                    ));
                }
            }
        }
    }

    fn directional(&mut self, i: usize) {
        let model = self.live[i].model;
        let m = &self.models[model];
        let unknown_pool: Vec<u32> = m.ders.iter().chain(&m.outputs).copied().collect();
        let known_pool: Vec<u32> = m.md.state_vrs.iter().chain(&m.inputs).copied().collect();
        let all: Vec<u32> = m.reals.iter().map(|v| v.vr).collect();
        let nu = 1 + self.rng.below(4) as usize;
        let nk = 1 + self.rng.below(4) as usize;
        let mut canonical = true;
        let mut known = true;
        let mut pick = |rng: &mut Rng, pool: &[u32]| match rng.below(12) {
            0 => {
                canonical = false;
                *rng.pick(&all)
            }
            1 => {
                known = false;
                0xbad0_0000 | rng.below(100) as u32
            }
            _ => *rng.pick(pool),
        };
        let unk: Vec<u32> = (0..nu)
            .map(|_| pick(&mut self.rng, &unknown_pool))
            .collect();
        let kn: Vec<u32> = (0..nk).map(|_| pick(&mut self.rng, &known_pool)).collect();
        let canonical = canonical
            && unk.iter().all(|v| unknown_pool.contains(v))
            && kn.iter().all(|v| known_pool.contains(v));
        let dv: Vec<f64> = (0..nk)
            .map(|_| {
                if self.rng.chance(0.9) {
                    self.rng.uniform(-1.0, 1.0)
                } else {
                    self.rng.nasty_f64(1.0)
                }
            })
            .collect();
        // A non-finite seed must be refused (never OK with NaN); FUZZ_ALLOW=dd_nan tolerates it.
        let dv_bad = dv.iter().any(|x| !x.is_finite()) && !allowed("dd_nan");
        let dv_tame = dv.iter().all(|x| x.abs() <= 1e100);
        let null = self.rng.chance(0.05);
        let mut out = vec![f64::NAN; nu];
        let e0 = self.errors(i);
        let st = unsafe {
            fmi2GetDirectionalDerivative(
                self.live[i].fmu.c,
                vec_ptr(&unk, null),
                nu,
                kn.as_ptr(),
                nk,
                dv.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.note(
            "fmi2GetDirectionalDerivative",
            format!("fmi2GetDirectionalDerivative({unk:?}, {kn:?}, {dv:?}, null {null}) -> {st}"),
        );
        let outs = self.all_outs(i, |b| {
            if !in_st(b, GETTABLE) || null || !known || dv_bad {
                return refused(b);
            }
            // A huge finite seed can overflow the product: then refused, never OK with inf.
            if canonical && matches!(b.st, Event | Cont | Step | Term) && !b.wild && dv_tame {
                ok_same(b)
            } else {
                either(b)
            }
        });
        self.judge(i, "fmi2GetDirectionalDerivative", st, outs, e0);
        if st == OK && !allowed("dd_nan") {
            if let Some(x) = out.iter().find(|x| !x.is_finite()) {
                self.fail(format!("fmi2GetDirectionalDerivative OK with {x}"));
            }
        }
    }

    // ----------------------------------------------------------------- FMU states

    fn fmu_state(&mut self, i: usize) {
        let c = self.live[i].fmu.c;
        let which = self.rng.below(8);
        let e0 = self.errors(i);
        match which {
            0 | 1 => {
                // Get a new state, or overwrite an own one.
                let overwrite = which == 1 && !self.live[i].states.is_empty();
                let k = if overwrite {
                    self.rng.below(self.live[i].states.len() as u64) as usize
                } else {
                    0
                };
                let mut s: FmuState = if overwrite {
                    self.live[i].states[k].0
                } else {
                    ptr::null_mut()
                };
                let null = self.rng.chance(0.03);
                let st = unsafe { fmi2GetFMUstate(c, if null { ptr::null_mut() } else { &mut s }) };
                self.note(
                    "fmi2GetFMUstate",
                    format!("fmi2GetFMUstate(overwrite {overwrite}, null {null}) -> {st}"),
                );
                let outs = self.all_outs(i, |b| if null { refused(b) } else { ok_same(b) });
                self.judge(i, "fmi2GetFMUstate", st, outs, e0);
                if st == OK {
                    if s.is_null() {
                        self.fail("fmi2GetFMUstate OK with a NULL state".into());
                    }
                    let snap = self.live[i].brs.clone();
                    if overwrite {
                        if s != self.live[i].states[k].0 {
                            // A new allocation replaced the old one: the FMU must have freed it.
                            self.live[i].states[k].0 = s;
                        }
                        self.live[i].states[k].1 = snap;
                    } else {
                        self.live[i].states.push((s, snap));
                    }
                }
                // Keep the number of live states bounded.
                if self.live[i].states.len() > 6 {
                    let (mut s, _) = self.live[i].states.remove(0);
                    let st = unsafe { fmi2FreeFMUstate(c, &mut s) };
                    self.note(
                        "fmi2FreeFMUstate",
                        format!("fmi2FreeFMUstate(oldest) -> {st}"),
                    );
                    if st != OK || !s.is_null() {
                        self.fail(format!("fmi2FreeFMUstate -> {st}, pointer {s:?}"));
                    }
                }
            }
            2 | 3 => {
                // Restore: an own state, another instance's, or NULL.
                let model = self.live[i].model;
                let me = self.live[i].me;
                let from = self.rng.below(self.live.len() as u64) as usize;
                let (s, snap, fits) = if self.rng.chance(0.05) || self.live[from].states.is_empty()
                {
                    (ptr::null_mut(), Vec::new(), false)
                } else {
                    let k = self.rng.below(self.live[from].states.len() as u64) as usize;
                    let (s, snap) = self.live[from].states[k].clone();
                    let fits = self.live[from].model == model && self.live[from].me == me;
                    (s, snap, fits)
                };
                let st = unsafe { fmi2SetFMUstate(c, s) };
                self.note(
                    "fmi2SetFMUstate",
                    format!("fmi2SetFMUstate(from {from}, fits {fits}) -> {st}"),
                );
                let outs = self.all_outs(i, |b| {
                    if !fits {
                        return refused(b);
                    }
                    let mut o: Outs = Vec::new();
                    for sb in &snap {
                        // The restored state, with or without its call-sequence state.
                        o.push((OKW, *sb));
                        o.push((OKW, Br { st: b.st, ..*sb }));
                    }
                    o
                });
                self.judge(i, "fmi2SetFMUstate", st, outs, e0);
            }
            4 => {
                // Free an own state, or a NULL state.
                let n = self.live[i].states.len();
                if n == 0 || self.rng.chance(0.1) {
                    let mut s: FmuState = ptr::null_mut();
                    let st = unsafe { fmi2FreeFMUstate(c, &mut s) };
                    self.note(
                        "fmi2FreeFMUstate",
                        format!("fmi2FreeFMUstate(&NULL) -> {st}"),
                    );
                    let outs = self.all_outs(i, either);
                    self.judge(i, "fmi2FreeFMUstate", st, outs, e0);
                } else {
                    let k = self.rng.below(n as u64) as usize;
                    let (mut s, _) = self.live[i].states.remove(k);
                    let st = unsafe { fmi2FreeFMUstate(c, &mut s) };
                    self.note("fmi2FreeFMUstate", format!("fmi2FreeFMUstate -> {st}"));
                    let outs = self.all_outs(i, ok_same);
                    self.judge(i, "fmi2FreeFMUstate", st, outs, e0);
                    if !s.is_null() {
                        self.fail("fmi2FreeFMUstate left the pointer non-NULL".into());
                    }
                }
            }
            5 | 6 => self.serialize(i),
            _ => self.deserialize(i),
        }
    }

    fn serialize(&mut self, i: usize) {
        let c = self.live[i].fmu.c;
        let n = self.live[i].states.len();
        if n == 0 {
            return;
        }
        let k = self.rng.below(n as u64) as usize;
        let (s, snap) = self.live[i].states[k].clone();
        let mut size = 0usize;
        let e0 = self.errors(i);
        let st = unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) };
        self.note(
            "fmi2SerializedFMUstateSize",
            format!("fmi2SerializedFMUstateSize -> {st}, {size}"),
        );
        let outs = self.all_outs(i, ok_same);
        self.judge(i, "fmi2SerializedFMUstateSize", st, outs, e0);
        if size == 0 || size > 1 << 20 {
            self.fail(format!("serialized size {size}"));
        }
        let short = self.rng.chance(0.1);
        let len = if short {
            self.rng.below(size as u64) as usize
        } else {
            size
        };
        let mut buf = vec![0u8; len];
        let e0 = self.errors(i);
        let st = unsafe { fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), len) };
        self.note(
            "fmi2SerializeFMUstate",
            format!("fmi2SerializeFMUstate(len {len} of {size}) -> {st}"),
        );
        let outs = self.all_outs(i, |b| if short { refused(b) } else { ok_same(b) });
        self.judge(i, "fmi2SerializeFMUstate", st, outs, e0);
        if st == OK {
            let (model, me) = (self.live[i].model, self.live[i].me);
            if self.blobs.len() >= 16 {
                let k = self.rng.below(16) as usize;
                self.blobs.swap_remove(k);
            }
            self.blobs.push(Blob {
                bytes: buf,
                model,
                me,
                snap,
            });
        }
    }

    /// Deserializes a stored buffer: intact (must succeed when it fits this instance) or mutated
    /// (must be rejected with fmi2Error and leave the instance as it was).
    fn deserialize(&mut self, i: usize) {
        if self.blobs.is_empty() {
            return;
        }
        let k = self.rng.below(self.blobs.len() as u64) as usize;
        let (mut bytes, bm, bme, snap) = {
            let b = &self.blobs[k];
            (b.bytes.clone(), b.model, b.me, b.snap.clone())
        };
        let fits = bm == self.live[i].model && bme == self.live[i].me;
        let mutation = if self.rng.chance(0.5) {
            0
        } else {
            1 + self.rng.below(7)
        };
        let changed = mutate(&mut self.rng, &mut bytes, mutation);
        if changed {
            self.stats.corrupted_blobs += 1;
        }
        let null = self.rng.chance(0.03);
        let mut s: FmuState = ptr::null_mut();
        let e0 = self.errors(i);
        let c = self.live[i].fmu.c;
        let st = unsafe { fmi2DeSerializeFMUstate(c, vec_ptr(&bytes, null), bytes.len(), &mut s) };
        self.note("fmi2DeSerializeFMUstate", format!("fmi2DeSerializeFMUstate(mutation {mutation}, changed {changed}, fits {fits}, null {null}) -> {st}"));
        let outs = self.all_outs(i, |b| {
            if changed || !fits || null {
                // Rejected, and the instance keeps working: no move to the Error state.
                vec![(S_ERR, *b)]
            } else {
                ok_same(b)
            }
        });
        self.judge(i, "fmi2DeSerializeFMUstate", st, outs, e0);
        if st == OK {
            if s.is_null() {
                self.fail("fmi2DeSerializeFMUstate OK with NULL".into());
            }
            self.live[i].states.push((s, snap));
        } else if !s.is_null() {
            self.fail("fmi2DeSerializeFMUstate failed but returned a state".into());
        }
    }

    // ----------------------------------------------------------------- driver

    /// Calls that move the instance along its normal life cycle, so deep states are reached.
    fn progress(&mut self, i: usize) {
        let b = self.live[i].brs[0];
        match b.st {
            Inst => {
                if self.rng.chance(0.5) {
                    self.setup(i)
                } else {
                    self.simple(i, 0)
                }
            }
            Init => self.simple(i, 1),
            Event => {
                if self.rng.chance(0.7) {
                    self.simple(i, 5)
                } else {
                    self.me_set(i)
                }
            }
            Cont => self.me_set(i),
            Step => self.do_step(i),
            Term | Err => self.simple(i, 3),
        }
    }

    fn one(&mut self) {
        if self.live.is_empty() {
            self.instantiate();
            return;
        }
        let i = self.rng.below(self.live.len() as u64) as usize;
        // Collapse the model when the standard's open choices have multiplied the possibilities.
        if self.live[i].brs.len() > 8 {
            self.stats.doubtful += 1;
            self.simple(i, 3);
            return;
        }
        match self.rng.below(100) {
            0..=27 => self.progress(i),
            28..=39 => self.set_real(i),
            40..=49 => self.get_values(i),
            50..=53 => {
                let boolean = self.rng.chance(0.5);
                self.set_int_or_bool(i, boolean)
            }
            54..=63 => self.fmu_state(i),
            64..=69 => self.me_vectors(i),
            70..=74 => self.me_set(i),
            75..=77 => self.directional(i),
            78..=80 => self.cs_status(i),
            81..=82 => self.input_output_derivatives(i),
            83..=87 => {
                let which = self.rng.below(7);
                self.simple(i, which)
            }
            88 => self.debug_logging(i),
            89 => self.strings(i),
            90 => self.null_component(),
            91 => self.bad_instantiate(),
            92 => self.version_strings(),
            93 | 94 => {
                if self.live.len() < MAX_LIVE {
                    self.instantiate()
                }
            }
            95 => self.free(i),
            _ => self.do_step(i),
        }
    }

    fn version_strings(&mut self) {
        let (p, v) = unsafe {
            (
                CStr::from_ptr(fmi2GetTypesPlatform()),
                CStr::from_ptr(fmi2GetVersion()),
            )
        };
        self.note(
            "fmi2GetVersion",
            "fmi2GetTypesPlatform/fmi2GetVersion".into(),
        );
        if p.to_bytes() != b"default" || v.to_bytes() != b"2.0" {
            self.fail(format!("platform {p:?}, version {v:?}"));
        }
    }

    fn finish(&mut self) {
        while !self.live.is_empty() {
            self.free(0);
        }
    }
}

/// Mutations of a serialized state: 1 bit flip, 2 byte set, 3 truncation, 4 extension, 5 random
/// bytes, 6 header version changed, 7 empty. Returns whether the bytes differ from the original.
fn mutate(rng: &mut Rng, b: &mut Vec<u8>, kind: u64) -> bool {
    let orig = b.clone();
    match kind {
        0 => {}
        1 => {
            let k = rng.below(b.len() as u64 * 8);
            b[(k / 8) as usize] ^= 1 << (k % 8);
        }
        2 => {
            let k = rng.below(b.len() as u64) as usize;
            b[k] = rng.next_u64() as u8;
        }
        3 => {
            let n = rng.below(b.len() as u64) as usize;
            b.truncate(n);
        }
        4 => {
            for _ in 0..1 + rng.below(16) {
                b.push(rng.next_u64() as u8);
            }
        }
        5 => {
            for x in b.iter_mut() {
                *x = rng.next_u64() as u8;
            }
        }
        6 => {
            // Bytes 8..12 of the documented header hold the format version.
            if b.len() > 12 {
                b[8] = b[8].wrapping_add(1 + rng.below(200) as u8);
            }
        }
        _ => b.clear(),
    }
    *b != orig
}

fn tame_real(rng: &mut Rng, v: &Var) -> f64 {
    let s = v.start.unwrap_or(0.0);
    match (v.causality.as_str(), v.name.as_str()) {
        ("input", "r") => rng.uniform(-1e-3, 1e-3),
        ("input", "r_dot") => rng.uniform(-2e-2, 2e-2),
        ("input", "r_ddot") => rng.uniform(-1.0, 1.0),
        ("input", _) => rng.uniform(-10.0, 10.0),
        // f_S >= f_C must hold for every combination of tame values.
        (_, "f_S") => s * rng.uniform(1.0, 1.25),
        (_, "f_C") => s * rng.uniform(0.8, 1.0),
        ("parameter", _) if s.is_finite() && s != 0.0 => s * rng.uniform(0.8, 1.25),
        ("parameter", _) => s,
        (_, "z") => rng.uniform(-2e-6, 2e-6),
        ("output", _) => rng.uniform(-1e-3, 1e-3),
        _ => f64::NAN,
    }
}

#[test]
fn fuzz_call_sequences() {
    let calls = hard_common::env_u64("FUZZ_CALLS", 100_000);
    let seed = hard_common::seed();
    let rss0 = hard_common::vm_rss_kib();
    let start = std::time::Instant::now();
    let mut fz = Fuzzer::new(seed);
    while fz.stats.calls < calls {
        fz.one();
    }
    fz.finish();
    let s = &fz.stats;
    println!(
        "fuzz: seed {seed:#x}, {} calls into {} functions, {} instances, {} corrupted buffers \
         rejected, {} collapses of the model; statuses OK {} Warning {} Discard {} Error {} \
         Fatal {} Pending {}; {:.1} s; VmRSS {} -> {} KiB",
        s.calls,
        s.per_fn.len(),
        s.instances,
        s.corrupted_blobs,
        s.doubtful,
        s.per_status[0],
        s.per_status[1],
        s.per_status[2],
        s.per_status[3],
        s.per_status[4],
        s.per_status[5],
        start.elapsed().as_secs_f64(),
        rss0,
        hard_common::vm_rss_kib()
    );
    for (f, n) in &s.per_fn {
        println!("  {f}: {n}");
    }
    // Every function family was reached, and deep states were reached (steps taken).
    for f in [
        "fmi2DoStep",
        "fmi2SetFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDerivatives",
        "fmi2SetContinuousStates",
    ] {
        assert!(
            s.per_fn.get(f).copied().unwrap_or(0) > 0,
            "{f} never called"
        );
    }
    assert!(
        s.per_status[0] > s.calls / 4,
        "too few OK answers: the fuzzer is not reaching deep states"
    );
}
