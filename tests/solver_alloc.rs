//! The integrators do not allocate: a counting global allocator sees no allocation during
//! `integrate_to`, for every method, on System beta (stiff and not).

use motion_stage::model::params::Params;
use motion_stage::model::stage::{Beta, Stage, StageModel};
use motion_stage::solver::{Integrator, Method, Settings};
use nalgebra::SVector;
mod alloc_counter;
use alloc_counter::{counted, ALLOCATIONS};
use std::sync::atomic::Ordering;

#[test]
fn integrate_to_does_not_allocate() {
    // The counter does see an allocation on this thread.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    counted(|| std::hint::black_box(vec![0u8; 16]));
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst) - before, 1);

    let stiff = Params {
        sigma_0: 2.2e8,
        sigma_1: 2370.0,
        ..Params::default()
    };
    for p in [Params::default(), stiff] {
        let sys: Beta = Stage::new(p, Default::default());
        for method in Method::ALL {
            let s = Settings::with_nominals(method, 1e-6, &sys.state_nominals());
            let mut ig = Integrator::new(s, 0.0, SVector::zeros());
            let before = ALLOCATIONS.load(Ordering::SeqCst);
            counted(|| {
                for i in 1..=200u32 {
                    if i % 50 == 0 {
                        ig.invalidate();
                    }
                    ig.integrate_to(&sys, f64::from(i) * 1e-3).unwrap();
                }
            });
            let after = ALLOCATIONS.load(Ordering::SeqCst);
            assert!(ig.stats().steps > 100);
            assert_eq!(
                after - before,
                0,
                "{method:?}: {} allocations",
                after - before
            );
        }
    }
}
