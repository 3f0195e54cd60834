//! FMU state: get/set and serialize/deserialize give bit-identical continuations; corrupted,
//! truncated and foreign buffers are rejected with the instance unchanged; reset; threads.

mod fmi_support;
use fmi_support::*;

use std::ptr;

fn run(f: &Fmu, t0: f64, n: usize, h: f64) -> Vec<Vec<f64>> {
    let mut vrs = state_vrs(f.system);
    vrs.extend(output_vrs(f.system));
    (0..n)
        .map(|k| {
            assert_eq!(f.step(t0 + k as f64 * h, h), OK, "{:?}", f.log.records());
            f.reals(&vrs)
        })
        .collect()
}

fn serialize(f: &Fmu, st: fmi2FMUstate) -> Vec<u8> {
    let mut size = 0usize;
    assert_eq!(fmi2SerializedFMUstateSize(f.c, st, &mut size), OK);
    let mut buf = vec![0 as fmi2Byte; size];
    assert_eq!(fmi2SerializeFMUstate(f.c, st, buf.as_mut_ptr(), size), OK);
    buf.into_iter().map(|b| b as u8).collect()
}

fn deserialize(f: &Fmu, bytes: &[u8], st: &mut fmi2FMUstate) -> fmi2Status {
    let buf: Vec<fmi2Byte> = bytes.iter().map(|&b| b as fmi2Byte).collect();
    fmi2DeSerializeFMUstate(f.c, buf.as_ptr(), buf.len(), st)
}

#[test]
fn save_continue_restore_continue_is_bit_identical() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        f.init();
        let h = 1e-3;
        run(&f, 0.0, 100, h);
        // Input interpolation and a retuned gain are part of the state.
        assert_eq!(f.set_real(VR_F_EXT, 0.3), OK);
        assert_eq!(
            fmi2SetRealInputDerivatives(f.c, [VR_F_EXT].as_ptr(), 1, [1].as_ptr(), [2.0].as_ptr()),
            OK
        );
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
        assert!(!st.is_null());
        let first = run(&f, 0.1, 150, h);
        assert_eq!(fmi2SetFMUstate(f.c, st), OK);
        let second = run(&f, 0.1, 150, h);
        assert_eq!(first, second);
        // Getting into an existing state object updates it.
        let before = st;
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
        assert_eq!(st, before);
        let third = run(&f, 0.25, 10, h);
        assert_eq!(fmi2SetFMUstate(f.c, st), OK);
        assert_eq!(run(&f, 0.25, 10, h), third);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut st), OK);
        assert!(st.is_null());
        assert_eq!(
            fmi2FreeFMUstate(f.c, &mut st),
            OK,
            "freeing NULL is harmless"
        );
    }
}

#[test]
fn serialized_state_continues_bit_identically_in_a_fresh_instance() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        f.init();
        run(&f, 0.0, 200, 1e-3);
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
        let bytes = serialize(&f, st);
        assert_eq!(&bytes[..8], b"MSTAGE\r\n");
        let expected = run(&f, 0.2, 100, 1e-3);

        let g = Fmu::cs(s);
        let mut st2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            deserialize(&g, &bytes, &mut st2),
            OK,
            "{:?}",
            g.log.records()
        );
        assert_eq!(fmi2SetFMUstate(g.c, st2), OK);
        assert_eq!(run(&g, 0.2, 100, 1e-3), expected);
        // The serialization is deterministic.
        assert_eq!(serialize(&g, st2), bytes);
        assert_eq!(fmi2FreeFMUstate(g.c, &mut st2), OK);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut st), OK);
    }
}

#[test]
fn corrupted_truncated_and_foreign_states_are_rejected() {
    let f = Fmu::cs(System::Beta);
    f.init();
    run(&f, 0.0, 20, 1e-3);
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
    let bytes = serialize(&f, st);
    let now = f.reals(&state_vrs(System::Beta));

    let check_rejected = |b: &[u8], needle: &str| {
        let mut out: fmi2FMUstate = ptr::null_mut();
        assert_eq!(deserialize(&f, b, &mut out), ERR);
        assert!(out.is_null());
        f.expect_error(&["fmi2DeSerializeFMUstate", needle]);
        assert_eq!(f.reals(&state_vrs(System::Beta)), now, "instance unchanged");
    };
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    flipped[mid] ^= 0x10;
    check_rejected(&flipped, "checksum");
    check_rejected(&bytes[..bytes.len() - 1], "truncated");
    check_rejected(&bytes[..10], "too short");
    check_rejected(&[], "too short");
    let mut magic = bytes.clone();
    magic[0] = b'X';
    check_rejected(&magic, "magic");
    let mut version = bytes.clone();
    version[8] = 99;
    check_rejected(&version, "format version 99");

    // A state of alpha, or of the ME interface, does not fit a beta CS instance.
    let a = Fmu::cs(System::Alpha);
    a.init();
    let mut sa: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(a.c, &mut sa), OK);
    let alpha_bytes = serialize(&a, sa);
    check_rejected(&alpha_bytes, "another model");
    assert_eq!(fmi2SetFMUstate(f.c, sa), ERR);
    f.expect_error(&["fmi2SetFMUstate", "Alpha"]);
    let m = Fmu::me(System::Beta);
    let mut sm: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(m.c, &mut sm), OK);
    check_rejected(&serialize(&m, sm), "another model or interface");

    usable(&f);
    for (fmu, s) in [(&f, &mut st), (&a, &mut sa), (&m, &mut sm)] {
        assert_eq!(fmi2FreeFMUstate(fmu.c, s), OK);
    }
}

fn usable(f: &Fmu) {
    let mut t = 0.0;
    assert_eq!(fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t), OK);
    assert_eq!(f.step(t, 1e-3), OK);
}

#[test]
fn state_restores_the_fmi_state_after_an_error() {
    let f = Fmu::cs(System::Alpha);
    assert_eq!(f.set_boolean(VR_USE_INTERNAL_CONTROLLER, false), OK);
    f.init();
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
    assert_eq!(f.set_real(VR_F_EXT, 1e308), OK);
    assert_eq!(f.step(0.0, 1e-3), ERR);
    assert_eq!(fmi2SetFMUstate(f.c, st), OK);
    assert_eq!(f.step(0.0, 1e-3), OK);
    assert_eq!(f.real(VR_F_EXT), 0.0);
    assert_eq!(fmi2FreeFMUstate(f.c, &mut st), OK);
}

#[test]
fn reset_equals_a_fresh_instance() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        assert_eq!(f.set_real(VR_M_T, 2.0), OK);
        f.init();
        assert_eq!(f.set_real(VR_K_P, 5e4), OK);
        run(&f, 0.0, 50, 1e-3);
        assert_eq!(fmi2Reset(f.c), OK);
        assert_eq!(f.set_real(VR_Q_T, 0.0), OK, "back in Instantiated");
        f.init();
        assert_eq!(f.real(VR_M_T), 1.0);
        assert_eq!(f.real(VR_K_P), 2e4);
        let after_reset = run(&f, 0.0, 50, 1e-3);
        let g = Fmu::cs(s);
        g.init();
        assert_eq!(run(&g, 0.0, 50, 1e-3), after_reset);
    }
}

#[test]
fn instances_are_independent_across_threads() {
    let sequential: Vec<Vec<Vec<f64>>> = SYSTEMS
        .iter()
        .map(|&s| {
            let f = Fmu::cs(s);
            f.init();
            run(&f, 0.0, 100, 1e-3)
        })
        .collect();
    let handles: Vec<_> = (0..4)
        .map(|i| {
            std::thread::spawn(move || {
                let s = SYSTEMS[i % 2];
                let f = Fmu::cs(s);
                f.init();
                (i % 2, run(&f, 0.0, 100, 1e-3))
            })
        })
        .collect();
    for h in handles {
        let (i, r) = h.join().unwrap();
        assert_eq!(r, sequential[i]);
    }
}

/// Each step ends on the importer's clock, `currentCommunicationPoint + h`, however the importer
/// forms its points (here by accumulation, which drifts from k h), and a restored state fed the
/// same points continues bit for bit.
#[test]
fn steps_end_on_the_importers_clock() {
    let f = Fmu::cs(System::Beta);
    f.init();
    let v_r = motion_stage::model::Params::default().v_r;
    let mut t = 0.0;
    for _ in 0..300 {
        assert_eq!(f.step(t, 1e-3), OK);
        t += 1e-3;
        assert_eq!(
            f.real(VR_R_REF),
            v_r * t,
            "r_ref = v_r t at the communication point"
        );
    }
    assert_ne!(t, 0.3, "accumulated time differs from 0.3 in the last bits");
    let mut st: fmi2FMUstate = ptr::null_mut();
    assert_eq!(fmi2GetFMUstate(f.c, &mut st), OK);
    let first = run(&f, t, 100, 1e-3);
    assert_eq!(fmi2SetFMUstate(f.c, st), OK);
    assert_eq!(run(&f, t, 100, 1e-3), first);
    assert_eq!(fmi2FreeFMUstate(f.c, &mut st), OK);
}
