//! Forged FMU states: a structure-aware fuzzer of serialized states. The MessagePack payload of
//! honest states (both models, both interfaces, several points of the life cycle) is decoded
//! (by a decoder written here from the MessagePack spec), one field is changed (every numeric
//! field to NaN, +-Inf, 0, -1, tiny and huge values and its neighbour double; integers to 0, -1,
//! 2^63-1, 2^64-1 and their neighbours; booleans flipped; optional values emptied or filled;
//! enum tags swapped; arrays and maps shortened and lengthened), re-encoded, and the length and
//! checksum fixed. For every buffer fmi2DeSerializeFMUstate accepts:
//!
//! - every call returns (a watchdog ends the test if one runs longer than `FORGE_CALL_LIMIT_S`,
//!   default 30 s) and none panics or crashes;
//! - no getter answers fmi2OK with a non-finite value (or a nominal <= 0), no parameter lies
//!   outside its declared range, `lambda_max < 0` exactly when `linearly_stable`;
//! - if every visible variable (and the FMI state, the last successful time) equals the honest
//!   state's, the next calls (doSteps, or initialization and steps) give the honest results bit
//!   for bit; only fields of the step size history (the step size controller's memory, the
//!   stiffness counters, the step counters, the restart flags), for which every checked value
//!   is one a run can reach, may instead give results within the integrator's tolerance; and
//!   what the importer set that no variable shows (the tolerance and stop time of
//!   fmi2SetupExperiment, pending input derivatives) may give another experiment's results
//!   (still checked for the properties above).
//!
//! Then `FORGE_RANDOM` (default 600) buffers with 2 to 4 random edits at once.
//! `cargo test --test hard_forge -- --nocapture`; long run:
//! `FORGE_RANDOM=200000 cargo test --release --test hard_forge -- --nocapture`.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;
#[path = "hard_common/watch.rs"]
mod watch;

use fmi::*;
use hard_common::Rng;
use std::collections::BTreeSet;
use std::ptr;
use watch::Watch;

use motion_stage::instance::{fmu_state, FmuType};
use motion_stage::model::System;

// ------------------------------------------------------------------------------- MessagePack

#[derive(Clone, Debug, PartialEq)]
enum V {
    Nil,
    Bool(bool),
    U(u64),
    I(i64),
    F32(f32),
    F64(f64),
    Str(String),
    Bin(Vec<u8>),
    Arr(Vec<V>),
    Map(Vec<(V, V)>),
}

fn take<'a>(b: &'a [u8], pos: &mut usize, n: usize) -> Result<&'a [u8], String> {
    let s = b
        .get(*pos..*pos + n)
        .ok_or_else(|| format!("truncated at {pos}"))?;
    *pos += n;
    Ok(s)
}

fn be(b: &[u8]) -> u64 {
    b.iter().fold(0, |a, &x| (a << 8) | x as u64)
}

fn decode(b: &[u8], pos: &mut usize) -> Result<V, String> {
    let t = take(b, pos, 1)?[0];
    let seq = |n: usize, pos: &mut usize| -> Result<Vec<V>, String> {
        (0..n).map(|_| decode(b, pos)).collect()
    };
    let map = |n: usize, pos: &mut usize| -> Result<Vec<(V, V)>, String> {
        (0..n)
            .map(|_| Ok((decode(b, pos)?, decode(b, pos)?)))
            .collect()
    };
    let s = |n: usize, pos: &mut usize| -> Result<V, String> {
        Ok(V::Str(
            String::from_utf8(take(b, pos, n)?.to_vec()).map_err(|e| e.to_string())?,
        ))
    };
    Ok(match t {
        0x00..=0x7f => V::U(t as u64),
        0x80..=0x8f => V::Map(map((t & 0x0f) as usize, pos)?),
        0x90..=0x9f => V::Arr(seq((t & 0x0f) as usize, pos)?),
        0xa0..=0xbf => s((t & 0x1f) as usize, pos)?,
        0xc0 => V::Nil,
        0xc2 => V::Bool(false),
        0xc3 => V::Bool(true),
        0xc4..=0xc6 => {
            let n = be(take(b, pos, 1 << (t - 0xc4))?) as usize;
            V::Bin(take(b, pos, n)?.to_vec())
        }
        0xca => V::F32(f32::from_bits(be(take(b, pos, 4)?) as u32)),
        0xcb => V::F64(f64::from_bits(be(take(b, pos, 8)?))),
        0xcc..=0xcf => V::U(be(take(b, pos, 1 << (t - 0xcc))?)),
        0xd0 => V::I(take(b, pos, 1)?[0] as i8 as i64),
        0xd1 => V::I(be(take(b, pos, 2)?) as u16 as i16 as i64),
        0xd2 => V::I(be(take(b, pos, 4)?) as u32 as i32 as i64),
        0xd3 => V::I(be(take(b, pos, 8)?) as i64),
        0xd9..=0xdb => {
            let n = be(take(b, pos, 1 << (t - 0xd9))?) as usize;
            s(n, pos)?
        }
        0xdc | 0xdd => {
            let n = be(take(b, pos, 2 << (t - 0xdc))?) as usize;
            V::Arr(seq(n, pos)?)
        }
        0xde | 0xdf => {
            let n = be(take(b, pos, 2 << (t - 0xde))?) as usize;
            V::Map(map(n, pos)?)
        }
        0xe0..=0xff => V::I(t as i8 as i64),
        other => return Err(format!("type byte {other:#x} not used by this format")),
    })
}

fn put_len(out: &mut Vec<u8>, n: usize, fix: Option<(u8, usize)>, tags: [u8; 3]) {
    match fix {
        Some((base, max)) if n < max => out.push(base | n as u8),
        _ if tags[0] != 0 && n < 256 => out.extend([tags[0], n as u8]),
        _ if n < 65536 => {
            out.push(tags[1]);
            out.extend((n as u16).to_be_bytes())
        }
        _ => {
            out.push(tags[2]);
            out.extend((n as u32).to_be_bytes())
        }
    }
}

fn encode(v: &V, out: &mut Vec<u8>) {
    match v {
        V::Nil => out.push(0xc0),
        V::Bool(b) => out.push(0xc2 | *b as u8),
        V::U(n) => match *n {
            0..=0x7f => out.push(*n as u8),
            0x80..=0xff => out.extend([0xcc, *n as u8]),
            0x100..=0xffff => {
                out.push(0xcd);
                out.extend((*n as u16).to_be_bytes())
            }
            0x1_0000..=0xffff_ffff => {
                out.push(0xce);
                out.extend((*n as u32).to_be_bytes())
            }
            _ => {
                out.push(0xcf);
                out.extend(n.to_be_bytes())
            }
        },
        V::I(n) if *n >= 0 => encode(&V::U(*n as u64), out),
        V::I(n) => match *n {
            -32..=-1 => out.push(*n as i8 as u8),
            -128..=-33 => out.extend([0xd0, *n as i8 as u8]),
            -32768..=-129 => {
                out.push(0xd1);
                out.extend((*n as i16).to_be_bytes())
            }
            -2147483648..=-32769 => {
                out.push(0xd2);
                out.extend((*n as i32).to_be_bytes())
            }
            _ => {
                out.push(0xd3);
                out.extend(n.to_be_bytes())
            }
        },
        V::F32(x) => {
            out.push(0xca);
            out.extend(x.to_bits().to_be_bytes())
        }
        V::F64(x) => {
            out.push(0xcb);
            out.extend(x.to_bits().to_be_bytes())
        }
        V::Str(s) => {
            put_len(out, s.len(), Some((0xa0, 32)), [0xd9, 0xda, 0xdb]);
            out.extend(s.as_bytes())
        }
        V::Bin(b) => {
            put_len(out, b.len(), None, [0xc4, 0xc5, 0xc6]);
            out.extend(b)
        }
        V::Arr(xs) => {
            put_len(out, xs.len(), Some((0x90, 16)), [0, 0xdc, 0xdd]);
            xs.iter().for_each(|x| encode(x, out))
        }
        V::Map(kv) => {
            put_len(out, kv.len(), Some((0x80, 16)), [0, 0xde, 0xdf]);
            for (k, x) in kv {
                encode(k, out);
                encode(x, out)
            }
        }
    }
}

// ----------------------------------------------------------------------------- the buffer

const HEADER: usize = 24;

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn payload(buf: &[u8]) -> V {
    let body = &buf[HEADER..buf.len() - 8];
    let mut pos = 0;
    let v = decode(body, &mut pos).expect("honest payload decodes");
    assert_eq!(pos, body.len(), "one value fills the payload");
    v
}

/// A buffer with the honest header and `v` as payload, length and checksum fixed.
fn seal(honest: &[u8], v: &V) -> Vec<u8> {
    let mut p = Vec::new();
    encode(v, &mut p);
    let mut out = honest[..HEADER].to_vec();
    out[16..24].copy_from_slice(&(p.len() as u64).to_le_bytes());
    out.extend(&p);
    let sum = fnv1a64(&out);
    out.extend(sum.to_le_bytes());
    out
}

// ------------------------------------------------------------------------------- the tree

/// A leaf (or node) of the payload: its index path and a readable name.
#[derive(Clone, Debug)]
struct Field {
    path: Vec<usize>,
    name: String,
    node: bool,
}

/// Walks the positional tree (structs as arrays) beside the same value encoded with field
/// names (structs as maps), to name every position.
fn fields(v: &V, named: Option<&V>, path: &mut Vec<usize>, name: &str, out: &mut Vec<Field>) {
    let kids: Vec<(&V, Option<&V>, String)> = match (v, named) {
        (V::Arr(xs), Some(V::Map(kv))) if kv.len() == xs.len() => xs
            .iter()
            .zip(kv)
            .map(|(x, (k, nx))| {
                let key = match k {
                    V::Str(s) => s.clone(),
                    other => format!("{other:?}"),
                };
                (x, Some(nx), format!("{name}.{key}"))
            })
            .collect(),
        (V::Arr(xs), n) => xs
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let nx = match n {
                    Some(V::Arr(ns)) => ns.get(i),
                    _ => None,
                };
                (x, nx, format!("{name}[{i}]"))
            })
            .collect(),
        (V::Map(kv), n) => kv
            .iter()
            .enumerate()
            .map(|(i, (k, x))| {
                let nx = match n {
                    Some(V::Map(nk)) => nk.get(i).map(|(_, y)| y),
                    _ => None,
                };
                let key = match k {
                    V::Str(s) => s.clone(),
                    other => format!("{other:?}"),
                };
                (x, nx, format!("{name}.{key}"))
            })
            .collect(),
        _ => {
            out.push(Field {
                path: path.clone(),
                name: name.to_string(),
                node: false,
            });
            return;
        }
    };
    out.push(Field {
        path: path.clone(),
        name: name.to_string(),
        node: true,
    });
    for (i, (x, nx, n)) in kids.into_iter().enumerate() {
        // Map values sit at odd positions of the (key, value) list.
        path.push(if matches!(v, V::Map(_)) { 2 * i + 1 } else { i });
        fields(x, nx, path, &n, out);
        path.pop();
    }
}

fn at_mut<'a>(v: &'a mut V, path: &[usize]) -> &'a mut V {
    let mut cur = v;
    for &i in path {
        cur = match cur {
            V::Arr(xs) => &mut xs[i],
            V::Map(kv) => &mut kv[i / 2].1,
            _ => unreachable!("path into a leaf"),
        };
    }
    cur
}

fn at<'a>(v: &'a V, path: &[usize]) -> &'a V {
    let mut cur = v;
    for &i in path {
        cur = match cur {
            V::Arr(xs) => &xs[i],
            V::Map(kv) => &kv[i / 2].1,
            _ => unreachable!("path into a leaf"),
        };
    }
    cur
}

fn all_strings(v: &V, out: &mut BTreeSet<String>) {
    match v {
        V::Str(s) => {
            out.insert(s.clone());
        }
        V::Arr(xs) => xs.iter().for_each(|x| all_strings(x, out)),
        V::Map(kv) => kv.iter().for_each(|(k, x)| {
            all_strings(k, out);
            all_strings(x, out)
        }),
        _ => {}
    }
}

/// The replacements tried for one field.
fn edits(v: &V, node: bool, strings: &BTreeSet<String>) -> Vec<(String, V)> {
    let mut e: Vec<(String, V)> = Vec::new();
    let f = |x: f64| (format!("{x:e}"), V::F64(x));
    match v {
        V::F64(_) | V::F32(_) if !node => {
            let x = match v {
                V::F32(y) => *y as f64,
                V::F64(y) => *y,
                _ => 0.0,
            };
            for y in [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                0.0,
                -1.0,
                5e-324,
                f64::MIN_POSITIVE,
                1e-300,
                1e308,
                f64::MAX,
                -f64::MAX,
                -x,
                x.next_up(),
                x.next_down(),
            ] {
                e.push(f(y));
            }
        }
        V::U(_) | V::I(_) if !node => {
            let n = match v {
                V::U(n) => *n as i128,
                V::I(n) => *n as i128,
                _ => 0,
            };
            for m in [0, -1, i64::MAX as i128, u64::MAX as i128, n + 1, n - 1] {
                let val = if m < 0 {
                    V::I(m as i64)
                } else {
                    V::U(m as u64)
                };
                e.push((format!("{m}"), val));
            }
        }
        V::Bool(b) => e.push((format!("{}", !b), V::Bool(!b))),
        V::Nil => {
            for y in [V::F64(0.0), V::F64(1e308), V::U(1), V::Bool(true)] {
                e.push((format!("Some({y:?})"), y));
            }
        }
        V::Str(s) => {
            for t in strings.iter().filter(|t| *t != s) {
                e.push((format!("tag {t}"), V::Str(t.clone())));
            }
            e.push(("tag Bogus".into(), V::Str("Bogus".into())));
        }
        V::Arr(xs) if node => {
            let mut shorter = xs.clone();
            shorter.pop();
            e.push(("one element less".into(), V::Arr(shorter)));
            let mut longer = xs.clone();
            if let Some(l) = xs.last() {
                longer.push(l.clone());
            }
            e.push(("one element more".into(), V::Arr(longer)));
        }
        V::Map(kv) if node => {
            let mut shorter = kv.clone();
            shorter.pop();
            e.push(("one entry less".into(), V::Map(shorter)));
        }
        _ => {}
    }
    if !matches!(v, V::Nil) {
        e.push(("None".into(), V::Nil));
    }
    e
}

/// Fields whose every accepted value is one a run can reach with the same visible variables:
/// they steer the step sizes, so the continuation may differ within the tolerance.
fn history_field(name: &str) -> bool {
    const HISTORY: [&str; 15] = [
        ".dirty",
        ".integrator.h",
        ".integrator.ln_err_old",
        ".integrator.h_old",
        ".integrator.first_step",
        ".integrator.restart",
        ".integrator.active",
        ".integrator.stiff_hits",
        ".integrator.nonstiff_hits",
        ".integrator.explicit_hits",
        ".integrator.power",
        ".integrator.stats",
        ".integrator.f_valid",
        ".integrator.fxn",
        ".integrator.landing",
    ];
    HISTORY.iter().any(|h| {
        name.find(h)
            .is_some_and(|i| matches!(name[i + h.len()..].chars().next(), None | Some('.' | '[')))
    })
}

/// What the importer gave that no variable shows: the arguments of fmi2SetupExperiment and the
/// input derivatives of fmi2SetRealInputDerivatives.
fn experiment_field(name: &str) -> bool {
    [
        ".setup_tolerance",
        ".stop_time",
        ".rel_tol_set",
        ".slopes",
        ".stage.input.slope",
    ]
    .iter()
    .any(|e| name.contains(e))
}

// --------------------------------------------------------------------- honest states, checks

struct Model {
    md: ModelDescription,
    system: System,
    reals: Vec<u32>,
    /// Which of `reals` are state derivatives.
    derivative: Vec<bool>,
    ints: Vec<u32>,
    bools: Vec<u32>,
    params: Vec<(u32, String, Option<f64>, Option<f64>)>,
}

impl Model {
    fn load(id: &str, system: System) -> Model {
        let md = ModelDescription::load(id);
        let of = |ty: Ty| {
            md.vars
                .iter()
                .filter(|v| v.ty == ty)
                .map(|v| v.vr)
                .collect()
        };
        let reals: Vec<u32> = of(Ty::Real);
        let derivative = reals
            .iter()
            .map(|&vr| {
                md.by_vr(vr, Ty::Real)
                    .is_some_and(|v| v.derivative.is_some())
            })
            .collect();
        let mut ints: Vec<u32> = of(Ty::Integer);
        ints.extend(of(Ty::Enumeration));
        let bools = of(Ty::Boolean);
        let params = md
            .vars
            .iter()
            .filter(|v| v.ty == Ty::Real && v.causality == "parameter")
            .map(|v| (v.vr, v.name.clone(), v.min, v.max))
            .collect();
        Model {
            md,
            system,
            reals,
            derivative,
            ints,
            bools,
            params,
        }
    }
}

/// Honest states of one model and interface, with a name each.
fn honest_states(m: &Model, ty: i32) -> Vec<(String, Vec<u8>)> {
    let md = &m.md;
    let mut out = Vec::new();
    let f = Fmu::instantiate(md, ty, "honest", false);
    assert_eq!(f.set_real(&[md.vr("k_p")], &[2.5e4]), OK);
    out.push(("instantiated".to_string(), f.serialized_state()));
    f.init();
    out.push(("initialized".to_string(), f.serialized_state()));
    if ty == CO_SIMULATION {
        for k in 0..50 {
            assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        out.push(("50 steps".to_string(), f.serialized_state()));
        // Steps with a few internal steps each, ending inside the last internal step.
        for k in 0..7 {
            assert_eq!(f.do_step(0.05 + k as f64 * 1e-4, 1e-4), OK);
        }
        out.push(("short steps".to_string(), f.serialized_state()));
        // The implicit method, and the external reference with input derivatives pending.
        let g = Fmu::instantiate(md, ty, "honest", false);
        let vr = |n: &str| md.vr(n);
        let set_int =
            |vr: u32, v: i32| unsafe { fmi2SetInteger(g.c, [vr].as_ptr(), 1, [v].as_ptr()) };
        assert_eq!(set_int(vr("solver"), 3), OK);
        assert_eq!(set_int(vr("reference_source"), 2), OK);
        g.init();
        let ins = [vr("r"), vr("r_dot")];
        for k in 0..30 {
            let t = k as f64 * 1e-3;
            assert_eq!(g.set_real(&ins, &[0.01 * t, 0.01]), OK);
            assert_eq!(g.do_step(t, 1e-3), OK);
        }
        out.push((
            "implicit, external reference".to_string(),
            g.serialized_state(),
        ));
        assert_eq!(
            unsafe {
                fmi2SetRealInputDerivatives(g.c, ins.as_ptr(), 1, [1].as_ptr(), [0.01].as_ptr())
            },
            OK
        );
        assert_eq!(g.do_step(0.03, 1e-3), OK);
        out.push((
            "after a step with input derivatives".to_string(),
            g.serialized_state(),
        ));
        assert_eq!(unsafe { fmi2Terminate(g.c) }, OK);
        out.push(("terminated".to_string(), g.serialized_state()));
        // Plant only, with the PID in the master (its input changes at every point): once
        // stiff, landing steps that share an iteration matrix; after such a step, and with the
        // next change pending.
        let p = Fmu::instantiate(md, ty, "honest", false);
        let vr_off = [vr("use_internal_controller")];
        let off = unsafe { fmi2SetBoolean(p.c, vr_off.as_ptr(), 1, [0].as_ptr()) };
        assert_eq!(off, OK);
        p.init();
        let errors = [vr("e"), vr("e_int"), vr("e_dot")];
        // With a disturbance, so that the errors do not settle to rounding noise.
        let force = |k: u32| {
            let (s, e) = p.get_real(&errors);
            assert_eq!(s, OK);
            let disturbance = 0.5 * (f64::from(k) * 0.02).sin();
            disturbance - (2e4 * e[0] + 1e5 * e[1] + 300.0 * e[2])
        };
        for k in 0..2500 {
            assert_eq!(p.set_real(&[vr("F_ext")], &[force(k)]), OK);
            assert_eq!(p.do_step(f64::from(k) * 1e-3, 1e-3), OK);
        }
        out.push((
            "plant only, landing steps".to_string(),
            p.serialized_state(),
        ));
        assert_eq!(p.set_real(&[vr("F_ext")], &[force(2500)]), OK);
        out.push((
            "plant only, input changed".to_string(),
            p.serialized_state(),
        ));
    } else {
        unsafe {
            assert_eq!(fmi2EnterContinuousTimeMode(f.c), OK);
            assert_eq!(fmi2SetTime(f.c, 0.01), OK);
            let x: Vec<f64> = (0..m.md.n_states)
                .map(|i| 1e-4 * (i as f64 + 1.0))
                .collect();
            assert_eq!(fmi2SetContinuousStates(f.c, x.as_ptr(), x.len()), OK);
        }
        out.push(("continuous time mode".to_string(), f.serialized_state()));
    }
    out
}

/// Everything an importer can read: each Real, Integer and Boolean with its status, the last
/// successful time (CS) and the ME vectors, as bits.
fn visible(f: &Fmu, m: &Model) -> Vec<(i32, u64)> {
    let mut v = Vec::new();
    for &vr in &m.reals {
        let (s, x) = f.get_real(&[vr]);
        v.push((s, if s == OK { x[0].to_bits() } else { 0 }));
    }
    for &vr in &m.ints {
        let mut x = 0;
        let s = unsafe { fmi2GetInteger(f.c, [vr].as_ptr(), 1, &mut x) };
        v.push((s, if s == OK { x as u64 } else { 0 }));
    }
    for &vr in &m.bools {
        let mut x = 0;
        let s = unsafe { fmi2GetBoolean(f.c, [vr].as_ptr(), 1, &mut x) };
        v.push((s, if s == OK { x as u64 } else { 0 }));
    }
    if f.fmu_type == CO_SIMULATION {
        let mut t = 0.0;
        let s = unsafe { fmi2GetRealStatus(f.c, 2, &mut t) };
        v.push((s, if s == OK { t.to_bits() } else { 0 }));
    } else {
        let n = m.md.n_states;
        type G = unsafe extern "C" fn(Component, *mut f64, usize) -> i32;
        let gs: [G; 3] = [
            fmi2GetContinuousStates,
            fmi2GetDerivatives,
            fmi2GetNominalsOfContinuousStates,
        ];
        for g in gs {
            let mut x = vec![0.0; n];
            let s = unsafe { g(f.c, x.as_mut_ptr(), n) };
            v.push((s, 0));
            if s == OK {
                v.extend(x.iter().map(|y| (OK, y.to_bits())));
            }
        }
    }
    v
}

/// The properties every accepted state must have, whatever it is equal to.
fn check_sound(f: &Fmu, m: &Model, what: &str, past_init: bool) {
    let vis = visible(f, m);
    for (k, &vr) in m.reals.iter().enumerate() {
        if vis[k].0 == OK {
            let x = f64::from_bits(vis[k].1);
            assert!(x.is_finite(), "{what}: fmi2GetReal({vr}) OK with {x}");
        }
    }
    for (vr, name, lo, hi) in &m.params {
        let (s, x) = f.get_real(&[*vr]);
        if s == OK {
            assert!(
                lo.is_none_or(|lo| x[0] >= lo) && hi.is_none_or(|hi| x[0] <= hi),
                "{what}: parameter {name} = {} outside [{lo:?}, {hi:?}]",
                x[0]
            );
        }
    }
    let real = |n: &str| f.get_real(&[m.md.vr(n)]);
    if past_init {
        let (s_s, f_s) = real("f_S");
        let (s_c, f_c) = real("f_C");
        if s_s == OK && s_c == OK {
            assert!(f_s[0] >= f_c[0], "{what}: f_S {} < f_C {}", f_s[0], f_c[0]);
        }
    }
    let (s_l, lam) = real("lambda_max");
    let mut stable = 0;
    let s_b = unsafe { fmi2GetBoolean(f.c, [m.md.vr("linearly_stable")].as_ptr(), 1, &mut stable) };
    if s_b == OK {
        if s_l == OK {
            assert_eq!(
                lam[0] < 0.0,
                stable == 1,
                "{what}: lambda_max {} vs verdict",
                lam[0]
            );
        } else {
            assert_eq!(stable, 0, "{what}: stable without lambda_max");
        }
    }
    let n = m.md.n_states;
    if f.fmu_type == MODEL_EXCHANGE {
        type G = unsafe extern "C" fn(Component, *mut f64, usize) -> i32;
        let gs: [(&str, G); 3] = [
            ("states", fmi2GetContinuousStates),
            ("derivatives", fmi2GetDerivatives),
            ("nominals", fmi2GetNominalsOfContinuousStates),
        ];
        for (g_name, g) in gs {
            let mut x = vec![f64::NAN; n];
            if unsafe { g(f.c, x.as_mut_ptr(), n) } == OK {
                assert!(x.iter().all(|v| v.is_finite()), "{what}: {g_name} {x:?}");
                if g_name == "nominals" {
                    assert!(x.iter().all(|v| *v > 0.0), "{what}: nominals {x:?}");
                }
            }
        }
    } else {
        let mut t = f64::NAN;
        if unsafe { fmi2GetRealStatus(f.c, 2, &mut t) } == OK {
            assert!(t.is_finite(), "{what}: last successful time {t}");
        }
        let outs: Vec<u32> =
            m.md.vars
                .iter()
                .filter(|v| v.ty == Ty::Real && v.causality == "output")
                .map(|v| v.vr)
                .collect();
        let mut d = vec![f64::NAN; outs.len()];
        let orders = vec![1; outs.len()];
        let s = unsafe {
            fmi2GetRealOutputDerivatives(
                f.c,
                outs.as_ptr(),
                outs.len(),
                orders.as_ptr(),
                d.as_mut_ptr(),
            )
        };
        if s == OK {
            assert!(
                d.iter().all(|v| v.is_finite()),
                "{what}: output derivatives {d:?}"
            );
        }
    }
    let mut dv = vec![f64::NAN; n];
    let ders: Vec<u32> =
        m.md.vars
            .iter()
            .filter(|v| v.derivative.is_some())
            .map(|v| v.vr)
            .collect();
    let seed = vec![1.0; n];
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            f.c,
            ders.as_ptr(),
            ders.len(),
            m.md.state_vrs.as_ptr(),
            n,
            seed.as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    if s == OK {
        assert!(
            dv.iter().all(|v| v.is_finite()),
            "{what}: directional derivative {dv:?}"
        );
    }
}

/// The calls that follow: steps for CS between steps, initialization and steps before it, time
/// and state changes in ME. Statuses and every Real after each.
fn continuation(f: &Fmu, m: &Model, fmi_state: &str) -> Vec<(i32, Vec<f64>)> {
    let mut out = Vec::new();
    let read = |s: i32, out: &mut Vec<(i32, Vec<f64>)>| {
        let vals = m.reals.iter().map(|&vr| f.get_real(&[vr]).1[0]).collect();
        out.push((s, vals));
    };
    unsafe {
        if fmi_state == "Instantiated" {
            let s = fmi2EnterInitializationMode(f.c);
            read(s, &mut out);
        }
        if fmi_state == "Instantiated" || fmi_state == "InitializationMode" {
            let s = fmi2ExitInitializationMode(f.c);
            read(s, &mut out);
        }
        if f.fmu_type == CO_SIMULATION {
            let mut t = 0.0;
            let s = fmi2GetRealStatus(f.c, 2, &mut t);
            if s != OK {
                return out;
            }
            for k in 0..8 {
                let s = f.do_step(t + k as f64 * 1e-3, 1e-3);
                read(s, &mut out);
                if s != OK {
                    break;
                }
            }
        } else {
            fmi2EnterContinuousTimeMode(f.c);
            for k in 1..4 {
                let s = fmi2SetTime(f.c, 0.01 + k as f64 * 1e-3);
                read(s, &mut out);
                let x: Vec<f64> = (0..m.md.n_states).map(|i| 1e-5 * (i + k) as f64).collect();
                let s = fmi2SetContinuousStates(f.c, x.as_ptr(), x.len());
                read(s, &mut out);
            }
        }
    }
    out
}

fn bits(c: &[(i32, Vec<f64>)]) -> Vec<(i32, Vec<u64>)> {
    c.iter()
        .map(|(s, v)| (*s, v.iter().map(|x| x.to_bits()).collect()))
        .collect()
}

/// How far a restarted or otherwise re-stepped continuation may lie from the honest one after
/// 8 steps of 1 ms (relative): a restart alone moves the fast bristle state z by 5e-5.
const TOLERANCE: f64 = 1e-3;

/// `a` and `b` agree in status and, except the derivatives (which near the sliding equilibrium
/// are small differences of large terms), in every Real within [`TOLERANCE`].
fn close(a: &[(i32, Vec<f64>)], b: &[(i32, Vec<f64>)], derivative: &[bool]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|((sa, va), (sb, vb))| {
            sa == sb
                && va.iter().zip(vb).zip(derivative).all(|((x, y), &d)| {
                    d || (x.is_nan() && y.is_nan())
                        || (x - y).abs() <= TOLERANCE * (x.abs() + y.abs()) + 1e-12
                })
        })
}

#[derive(Default, Debug)]
struct Tally {
    buffers: u64,
    rejected: u64,
    accepted: u64,
    visibly_equal: u64,
    identical: u64,
    within_tolerance: u64,
    other_experiment: u64,
    visibly_different: u64,
}

struct Honest {
    name: String,
    bytes: Vec<u8>,
    tree: V,
    fields: Vec<Field>,
    strings: BTreeSet<String>,
    fmi_state: String,
    vis: Vec<(i32, u64)>,
    cont: Vec<(i32, Vec<f64>)>,
}

fn fmi_state_of(tree: &V, fields: &[Field]) -> String {
    fields
        .iter()
        .find(|f| f.name.ends_with(".state") && f.name.matches('.').count() == 2)
        .and_then(|f| match at(tree, &f.path) {
            V::Str(s) => Some(s.clone()),
            _ => None,
        })
        .unwrap_or_default()
}

fn prepare(f: &Fmu, m: &Model, ty: i32, name: String, bytes: Vec<u8>) -> Honest {
    let tree = payload(&bytes);
    let mut re = Vec::new();
    encode(&tree, &mut re);
    assert_eq!(
        re,
        bytes[HEADER..bytes.len() - 8],
        "the encoder writes what rmp-serde wrote"
    );
    let kind = if ty == CO_SIMULATION {
        FmuType::CoSimulation
    } else {
        FmuType::ModelExchange
    };
    let core = fmu_state::deserialize(&bytes, m.system, kind).expect("honest state accepted");
    let named_bytes = rmp_serde::to_vec_named(&core).unwrap();
    let named = decode(&named_bytes, &mut 0).unwrap();
    let mut fs = Vec::new();
    fields(&tree, Some(&named), &mut Vec::new(), "", &mut fs);
    let mut strings = BTreeSet::new();
    all_strings(&tree, &mut strings);
    let fmi_state = fmi_state_of(&tree, &fs);
    assert!(!fmi_state.is_empty(), "the FMI state field is found");
    let st = deser(f, &bytes).expect("honest state accepted through the C API");
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, st) }, OK);
    let vis = visible(f, m);
    let cont = continuation(f, m, &fmi_state);
    free(f, st);
    Honest {
        name,
        bytes,
        tree,
        fields: fs,
        strings,
        fmi_state,
        vis,
        cont,
    }
}

fn deser(f: &Fmu, b: &[u8]) -> Option<FmuState> {
    let mut s: FmuState = ptr::null_mut();
    let errors = f.env.errors();
    let st = unsafe { fmi2DeSerializeFMUstate(f.c, b.as_ptr(), b.len(), &mut s) };
    match st {
        OK => {
            assert!(!s.is_null());
            Some(s)
        }
        ERROR => {
            assert!(s.is_null(), "a refused buffer returns no state");
            assert_eq!(f.env.errors(), errors + 1, "the refusal is logged");
            None
        }
        other => panic!("fmi2DeSerializeFMUstate returned {other}"),
    }
}

fn free(f: &Fmu, mut s: FmuState) {
    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
}

/// One forged buffer through every check; `edited`: the names of the changed fields.
fn try_buffer(
    f: &Fmu,
    m: &Model,
    h: &Honest,
    buf: &[u8],
    edited: &[String],
    what: &str,
    t: &mut Tally,
) {
    t.buffers += 1;
    let Some(st) = deser(f, buf) else {
        t.rejected += 1;
        return;
    };
    t.accepted += 1;
    assert_eq!(unsafe { fmi2SetFMUstate(f.c, st) }, OK, "{what}");
    free(f, st);
    let forged_tree = payload(buf);
    let fs = fmi_state_of(&forged_tree, &h.fields);
    let past_init = !matches!(fs.as_str(), "Instantiated" | "InitializationMode");
    check_sound(f, m, what, past_init);
    // In Instantiated nothing is readable: the first readings are the ones after
    // fmi2EnterInitializationMode, the first entry of the continuation.
    let instantiated = fs == "Instantiated";
    if fs != h.fmi_state || (!instantiated && visible(f, m) != h.vis) {
        t.visibly_different += 1;
        return;
    }
    let cont = continuation(f, m, &fs);
    if instantiated && bits(&cont[..1]) != bits(&h.cont[..1]) {
        t.visibly_different += 1;
        return;
    }
    t.visibly_equal += 1;
    check_sound(f, m, what, true);
    if bits(&cont) == bits(&h.cont) {
        t.identical += 1;
    } else if edited.iter().any(|n| history_field(n)) && close(&cont, &h.cont, &m.derivative) {
        // With a step size history edited, other fields (the last step) may be unused: a
        // restart discards them. The results must still agree within the tolerance.
        t.within_tolerance += 1;
    } else if edited.iter().any(|n| experiment_field(n)) {
        // Another fmi2SetupExperiment (tolerance, stop time) or other input derivatives than
        // the honest run's: a state that valid calls give with the same variables, continuing
        // soundly (checked above).
        t.other_experiment += 1;
    } else {
        let mut worst = (0.0, 0, 0, 0.0, 0.0);
        for (k, ((_, va), (_, vb))) in cont.iter().zip(&h.cont).enumerate() {
            // Among the variables `close` compares (not the derivatives).
            for (i, (x, y)) in va.iter().zip(vb).enumerate() {
                if m.derivative[i] {
                    continue;
                }
                let r = (x - y).abs() / (x.abs() + y.abs() + 1e-300);
                if r > worst.0 {
                    worst = (r, k, i, *x, *y);
                }
            }
        }
        panic!(
            "{what}: every visible variable equals the honest state's, but the next calls differ: \
             statuses {:?} vs honest {:?}; worst relative difference {:.3e} at call {}, Real #{} \
             ({} vs honest {})",
            cont.iter().map(|c| c.0).collect::<Vec<_>>(),
            h.cont.iter().map(|c| c.0).collect::<Vec<_>>(),
            worst.0,
            worst.1,
            worst.2,
            worst.3,
            worst.4
        );
    }
}

#[test]
fn forged_states_are_refused_or_sound() {
    let watch = Watch::start(hard_common::env_u64("FORGE_CALL_LIMIT_S", 30) as f64);
    let n_random = hard_common::env_u64("FORGE_RANDOM", 600);
    let mut rng = Rng::new(hard_common::seed());
    let mut t = Tally::default();
    let mut by_field: std::collections::BTreeMap<String, (u64, u64)> = Default::default();
    let start = std::time::Instant::now();
    for (id, system) in [
        ("MotionStageAlpha", System::Alpha),
        ("MotionStageBeta", System::Beta),
    ] {
        let m = Model::load(id, system);
        for ty in [CO_SIMULATION, MODEL_EXCHANGE] {
            let f = Fmu::instantiate(&m.md, ty, "forge", false);
            let honest: Vec<Honest> = honest_states(&m, ty)
                .into_iter()
                .map(|(n, b)| prepare(&f, &m, ty, n, b))
                .collect();
            for h in honest.iter().filter(|h| h.name.starts_with("plant only")) {
                let landing = h
                    .fields
                    .iter()
                    .find(|f| f.name.ends_with(".integrator.landing"));
                let landing = landing.map(|f| at(&h.tree, &f.path));
                assert!(
                    landing.is_some_and(|v| !matches!(v, V::Nil)),
                    "{id}: no landing matrix in '{}'",
                    h.name
                );
            }
            for h in &honest {
                for fld in &h.fields {
                    let orig = at(&h.tree, &fld.path);
                    for (label, new) in edits(orig, fld.node, &h.strings) {
                        let mut tree = h.tree.clone();
                        *at_mut(&mut tree, &fld.path) = new;
                        let buf = seal(&h.bytes, &tree);
                        let what = format!("{id}/{ty} '{}': {} := {label}", h.name, fld.name);
                        let before = t.accepted;
                        watch.call(
                            || what.clone(),
                            || {
                                try_buffer(
                                    &f,
                                    &m,
                                    h,
                                    &buf,
                                    std::slice::from_ref(&fld.name),
                                    &what,
                                    &mut t,
                                )
                            },
                        );
                        let e = by_field.entry(fld.name.clone()).or_default();
                        e.0 += 1;
                        e.1 += t.accepted - before;
                    }
                }
            }
            // Several edits at once, with random values as well.
            for k in 0..n_random {
                let h = &honest[rng.below(honest.len() as u64) as usize];
                let mut tree = h.tree.clone();
                let mut edited = Vec::new();
                let mut labels = Vec::new();
                for _ in 0..2 + rng.below(3) {
                    let leaves: Vec<&Field> = h.fields.iter().filter(|f| !f.node).collect();
                    let fld = leaves[rng.below(leaves.len() as u64) as usize];
                    let cur = at(&tree, &fld.path).clone();
                    let mut options = edits(&cur, false, &h.strings);
                    if let V::F64(x) = cur {
                        options.push(("random".into(), V::F64(rng.nasty_f64(x))));
                    }
                    if options.is_empty() {
                        continue;
                    }
                    let (label, new) = options[rng.below(options.len() as u64) as usize].clone();
                    *at_mut(&mut tree, &fld.path) = new;
                    labels.push(format!("{} := {label}", fld.name));
                    edited.push(fld.name.clone());
                }
                let buf = seal(&h.bytes, &tree);
                let what = format!("{id}/{ty} '{}' random #{k}: {}", h.name, labels.join(", "));
                watch.call(
                    || what.clone(),
                    || try_buffer(&f, &m, h, &buf, &edited, &what, &mut t),
                );
            }
        }
    }
    let accepted_fields = by_field.values().filter(|(_, a)| *a > 0).count();
    if std::env::var_os("FORGE_LIST_FIELDS").is_some() {
        for (n, (e, a)) in &by_field {
            println!("{n}: {a} of {e} edits accepted");
        }
    }
    println!("{t:?}");
    println!(
        "{:.1} s; slowest buffer {:.3} s",
        start.elapsed().as_secs_f64(),
        watch.slowest.lock().unwrap().0
    );
    println!(
        "{} fields edited, {accepted_fields} with some edit accepted (FORGE_LIST_FIELDS=1 lists them)",
        by_field.len()
    );
    assert!(t.rejected > 0 && t.accepted > 0 && t.identical > 0, "{t:?}");
}
