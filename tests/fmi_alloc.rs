//! The Co-Simulation hot path (fmi2SetReal of inputs, fmi2SetRealInputDerivatives, fmi2DoStep,
//! fmi2GetReal) allocates nothing once the instance is initialized.

mod fmi_support;
use fmi_support::*;

mod alloc_counter;
use alloc_counter::assert_steps_do_not_allocate;

#[test]
fn co_simulation_steps_do_not_allocate() {
    for s in SYSTEMS {
        let f = Fmu::cs(s);
        assert_eq!(f.set_integer(VR_REFERENCE_SOURCE, 2), OK);
        f.init();
        let outs = output_vrs(s);
        let mut y = vec![0.0; outs.len()];
        let inputs = [VR_R, VR_R_DOT, VR_R_DDOT, VR_F_EXT];
        let h = 1e-3;
        let step = |t: f64| {
            let u = [0.01 * t, 0.01, 0.0, 0.1];
            let a = fmi2SetReal(f.c, inputs.as_ptr(), 4, u.as_ptr());
            let b = fmi2SetRealInputDerivatives(
                f.c,
                inputs.as_ptr(),
                2,
                [1, 1].as_ptr(),
                [0.01, 0.0].as_ptr(),
            );
            let c = fmi2DoStep(f.c, t, h, 1);
            let d = fmi2GetReal(f.c, outs.as_ptr(), outs.len(), y.as_mut_ptr());
            [a, b, c, d]
        };
        // A step of size 0 is refused.
        let rejected = |t| fmi2DoStep(f.c, t, 0.0, 1);
        assert_steps_do_not_allocate(&format!("{s:?}"), h, (OK, ERR), step, rejected);
    }
}
