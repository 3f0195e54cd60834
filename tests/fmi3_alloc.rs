//! The FMI 3.0 Co-Simulation hot path (fmi3SetFloat64 of inputs, fmi3DoStep, fmi3GetFloat64 of
//! states and outputs) allocates nothing once the instance is initialized, as FMI 2.0's.

mod fmi3_support;
use fmi3_support::*;

mod alloc_counter;
use alloc_counter::assert_steps_do_not_allocate;

#[test]
fn fmi3_co_simulation_steps_do_not_allocate() {
    for s in SYSTEMS {
        let f = Fmu3::cs(s);
        assert_eq!(f.set_int64(VR_REFERENCE_SOURCE, 2), OK);
        f.init();
        let outs: Vec<u32> = state_vrs(s).into_iter().chain(output_vrs(s)).collect();
        let mut y = vec![0.0; outs.len()];
        let inputs = [VR_R, VR_R_DOT, VR_R_DDOT, VR_F_EXT];
        let h = 1e-3;
        let step = |t: f64| {
            let u = [0.01 * t, 0.01, 0.0, 0.1];
            let a = unsafe { fmi3SetFloat64(f.c, inputs.as_ptr(), 4, u.as_ptr(), 4) };
            let (b, _) = f.step(t, h);
            let c = f.get_f64(&outs, &mut y);
            [a, b, c]
        };
        // A step of size 0 is refused.
        let rejected = |t| f.step(t, 0.0).0;
        assert_steps_do_not_allocate(&format!("{s:?}"), h, (OK, ERR), step, rejected);
    }
}
