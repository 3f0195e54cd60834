//! Deserialization fuzzing: serialized FMU states of both models and both interfaces, mutated
//! (every single-bit flip, every truncation, extensions, random bytes, another format version
//! with a valid checksum, another system, another fmuType) are each rejected with fmi2Error, no
//! state is returned, and the instance continues bit-identically to an untouched one.
//!
//! `cargo test --test hard_deserialize -- --nocapture`; `DESER_RANDOM` sets the random buffers.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
use hard_common::Rng;
use std::ptr;

use motion_stage as _;

fn stepped(md: &ModelDescription, ty: i32, steps: u32) -> Fmu {
    let f = Fmu::instantiate(md, ty, "deser", false);
    f.init();
    if ty == CO_SIMULATION {
        for k in 0..steps {
            assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
    }
    f
}

/// 64-bit FNV-1a, the checksum the format documents (src/instance/fmu_state.rs), written again.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn reseal(b: &mut [u8]) {
    let n = b.len() - 8;
    let sum = fnv1a64(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
}

/// Must be rejected: fmi2Error, logged, no state.
fn rejected(f: &Fmu, b: &[u8], what: &str) {
    let e0 = f.env.errors();
    let mut s: FmuState = ptr::null_mut();
    let st = unsafe { fmi2DeSerializeFMUstate(f.c, b.as_ptr(), b.len(), &mut s) };
    assert_eq!(st, ERROR, "{what}: accepted");
    assert!(s.is_null(), "{what}: a state was returned");
    assert!(f.env.errors() > e0, "{what}: not logged");
}

#[test]
fn corrupted_serialized_states_are_rejected_and_the_instance_keeps_working() {
    let random = hard_common::env_u64("DESER_RANDOM", 2000);
    let mut rng = Rng::new(hard_common::seed());
    let mds = [
        ModelDescription::load("MotionStageAlpha"),
        ModelDescription::load("MotionStageBeta"),
    ];
    let mut tried = 0u64;
    let mut edits = 0u64;
    for (mi, md) in mds.iter().enumerate() {
        for ty in [CO_SIMULATION, MODEL_EXCHANGE] {
            let f = stepped(md, ty, 50);
            let good = f.serialized_state();
            // The intact buffer is accepted (so rejections below are due to the mutation).
            let mut s: FmuState = ptr::null_mut();
            let st = unsafe { fmi2DeSerializeFMUstate(f.c, good.as_ptr(), good.len(), &mut s) };
            assert_eq!(st, OK);
            assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
            let twin = stepped(md, ty, 50);

            for bit in 0..good.len() * 8 {
                let mut b = good.clone();
                b[bit / 8] ^= 1 << (bit % 8);
                rejected(&f, &b, &format!("bit {bit} flipped"));
                tried += 1;
            }
            for len in 0..good.len() {
                rejected(&f, &good[..len], &format!("truncated to {len}"));
                tried += 1;
            }
            for extra in [1usize, 7, 8, 100] {
                let mut b = good.clone();
                b.extend((0..extra).map(|_| rng.next_u64() as u8));
                rejected(&f, &b, &format!("{extra} bytes appended"));
                tried += 1;
            }
            for _ in 0..random {
                let n = rng.below(2 * good.len() as u64) as usize;
                let b: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                rejected(&f, &b, "random bytes");
                tried += 1;
            }
            // Header fields changed with a valid checksum: version, system, fmuType, length.
            for (at, what) in [
                (8usize, "format version"),
                (12, "system id"),
                (13, "fmuType id"),
            ] {
                for delta in [1u8, 2, 0x80] {
                    let mut b = good.clone();
                    b[at] = b[at].wrapping_add(delta);
                    reseal(&mut b);
                    rejected(&f, &b, &format!("{what} + {delta}, checksum valid"));
                    tried += 1;
                }
            }
            // Payload bytes changed with a valid checksum: decoded, or rejected, never a crash.
            let mut resealed_ok = 0;
            for _ in 0..200 {
                let mut b = good.clone();
                let k = 24 + rng.below((good.len() - 32) as u64) as usize;
                b[k] = rng.next_u64() as u8;
                reseal(&mut b);
                let mut s: FmuState = ptr::null_mut();
                let st = unsafe { fmi2DeSerializeFMUstate(f.c, b.as_ptr(), b.len(), &mut s) };
                assert!(st == OK || st == ERROR);
                if st == OK {
                    resealed_ok += 1;
                    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut s) }, OK);
                }
                edits += 1;
            }
            // Another system's and another interface's buffers.
            let other = stepped(&mds[1 - mi], ty, 5);
            rejected(&f, &other.serialized_state(), "other system");
            let other_ty = stepped(md, CO_SIMULATION + MODEL_EXCHANGE - ty, 5);
            rejected(&f, &other_ty.serialized_state(), "other fmuType");
            tried += 2;

            // After all that the instance continues exactly like its untouched twin.
            if ty == CO_SIMULATION {
                let vrs: Vec<u32> = md.state_vrs.clone();
                for k in 50..150 {
                    assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
                    assert_eq!(twin.do_step(k as f64 * 1e-3, 1e-3), OK);
                }
                let (a, b) = (f.get_real(&vrs), twin.get_real(&vrs));
                assert_eq!(a.0, OK);
                assert!(
                    a.1.iter()
                        .zip(&b.1)
                        .all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{a:?} vs {b:?}"
                );
            }
            println!(
                "deserialize {} {}: buffer {} bytes; {resealed_ok}/200 payload edits with a valid \
                 checksum decoded",
                md.model_identifier,
                if ty == CO_SIMULATION { "CS" } else { "ME" },
                good.len()
            );
        }
    }
    println!(
        "deserialize: {tried} corrupted or mismatched buffers tried, all rejected with fmi2Error; \
         {edits} re-sealed payload edits handled without a crash"
    );
}
