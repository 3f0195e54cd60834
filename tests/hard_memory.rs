//! Resident memory under churn, measured as VmRSS of this process (/proc/self/status):
//! 100,000 instantiate / initialize / step / free cycles, and 100,000 get / set / free FMU-state
//! cycles (plus serialize / deserialize), each after a warm-up of 2,000 cycles (500 in debug). Bound: growth
//! after warm-up below 8 MiB (a leak of one 100-byte block per cycle would already be ~10 MiB).
//!
//! One #[test] runs both phases in sequence, so no other test of this binary allocates
//! meanwhile. Full run: `cargo test --release --test hard_memory -- --nocapture` (100,000 cycles
//! each); plain `cargo test` (debug) runs 2,000; `MEMORY_CYCLES` sets the count.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
use hard_common::vm_rss_kib;
use std::ptr;

use motion_stage as _;

const BOUND_KIB: u64 = 8 * 1024;
const WARMUP: u64 = if cfg!(debug_assertions) { 500 } else { 2_000 };

fn lifecycle(md: &ModelDescription, ty: i32, k: u64) {
    let fmu = Fmu::instantiate(md, ty, "mem", false);
    assert_eq!(fmu.setup(None), OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, OK);
    assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, OK);
    if ty == CO_SIMULATION {
        assert_eq!(fmu.do_step(0.0, 1e-4), OK);
    } else {
        let mut dx = [0.0; 6];
        let n = md.n_states;
        assert_eq!(unsafe { fmi2EnterContinuousTimeMode(fmu.c) }, OK);
        assert_eq!(unsafe { fmi2GetDerivatives(fmu.c, dx.as_mut_ptr(), n) }, OK);
    }
    // Every 16th cycle also exercises the error path (logged message, formatted string).
    if k.is_multiple_of(16) {
        assert_eq!(fmu.set_real(&[0xdead_beef], &[1.0]), ERROR);
    }
    drop(fmu); // fmi2FreeInstance
}

fn state_cycle(fmu: &Fmu, k: u64) {
    let mut s: FmuState = ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut s) }, OK);
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.c, s) }, OK);
    if k.is_multiple_of(4) {
        let mut size = 0;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(fmu.c, s, &mut size) },
            OK
        );
        let mut buf = vec![0u8; size];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(fmu.c, s, buf.as_mut_ptr(), size) },
            OK
        );
        let mut d: FmuState = ptr::null_mut();
        assert_eq!(
            unsafe { fmi2DeSerializeFMUstate(fmu.c, buf.as_ptr(), size, &mut d) },
            OK
        );
        assert_eq!(unsafe { fmi2FreeFMUstate(fmu.c, &mut d) }, OK);
        // A corrupted copy is rejected, and must not leak either.
        buf[size / 2] ^= 0x10;
        let mut e: FmuState = ptr::null_mut();
        assert_eq!(
            unsafe { fmi2DeSerializeFMUstate(fmu.c, buf.as_ptr(), size, &mut e) },
            ERROR
        );
    }
    assert_eq!(unsafe { fmi2FreeFMUstate(fmu.c, &mut s) }, OK);
    assert!(s.is_null());
}

fn measure(what: &str, cycles: u64, mut f: impl FnMut(u64)) -> (u64, u64, i64) {
    for k in 0..WARMUP {
        f(k);
    }
    let before = vm_rss_kib();
    let mut peak = before;
    for k in 0..cycles {
        f(k);
        if k % 10_000 == 0 {
            peak = peak.max(vm_rss_kib());
        }
    }
    let after = vm_rss_kib();
    let growth = after as i64 - before as i64;
    println!(
        "memory: {cycles} {what} cycles: VmRSS {before} KiB after warm-up, {after} KiB at the end \
         (growth {growth} KiB, peak {peak} KiB; bound {BOUND_KIB} KiB)"
    );
    assert!(
        growth < BOUND_KIB as i64 && peak - before < BOUND_KIB,
        "{what}: VmRSS grew by {growth} KiB (peak +{} KiB)",
        peak - before
    );
    (before, after, growth)
}

#[test]
fn resident_memory_stays_bounded() {
    // 100,000 in release; a debug build (plain `cargo test`) runs 2,000 to stay quick.
    let default = if cfg!(debug_assertions) {
        10_000
    } else {
        100_000
    };
    let cycles = hard_common::env_u64("MEMORY_CYCLES", default);
    let models = [
        ModelDescription::load("MotionStageAlpha"),
        ModelDescription::load("MotionStageBeta"),
    ];
    measure("instantiate/initialize/step/free", cycles, |k| {
        let md = &models[(k % 2) as usize];
        let ty = if k % 3 == 0 {
            MODEL_EXCHANGE
        } else {
            CO_SIMULATION
        };
        lifecycle(md, ty, k);
    });

    let fmus: Vec<Fmu> = models
        .iter()
        .map(|md| {
            let f = Fmu::instantiate(md, CO_SIMULATION, "state", false);
            f.init();
            assert_eq!(f.do_step(0.0, 1e-3), OK);
            f
        })
        .collect();
    measure("get/set/free FMU-state", cycles, |k| {
        state_cycle(&fmus[(k % 2) as usize], k)
    });
}
