//! The cost of the FMI layer: System beta stepped at 1 kHz for 10 s through the exported C
//! functions versus the same integration through the Rust API (Integrator + Beta), and the
//! per-call overhead with steps so short that integration is nearly free.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use std::ffi::CString;
use std::time::Duration;

#[path = "../tests/fmi_support/mod.rs"]
mod fmi_support;

use fmi_support::ffi::*;
use fmi_support::recorder::silent_callbacks;
use motion_stage::fmi2::types::*;
use motion_stage::instance::model_description::guid;
use motion_stage::instance::variables::VR_Q_T;
use motion_stage::model::{Beta, Options, Params, StageModel, System};
use motion_stage::solver::{Integrator, Method, Settings};
use nalgebra::SVector;

/// An initialized Co-Simulation instance of beta.
fn instance() -> fmi2Component {
    let cb = silent_callbacks();
    let name = CString::new("bench").unwrap();
    let g = CString::new(guid(System::Beta)).unwrap();
    let c = fmi2Instantiate(
        name.as_ptr(),
        fmi2CoSimulation,
        g.as_ptr(),
        std::ptr::null(),
        &cb,
        0,
        0,
    );
    assert!(!c.is_null());
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
    assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
    assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
    c
}

/// Steps `c` from 0 (reading q_t after each step if `read`) and frees it.
fn c_api_run(c: fmi2Component, steps: usize, h: f64, read: bool) -> f64 {
    let vr = [VR_Q_T];
    let mut q = [0.0];
    let mut acc = 0.0;
    for k in 0..steps {
        let st = fmi2DoStep(c, k as f64 * h, h, 1);
        debug_assert_eq!(st, fmi2OK);
        if read {
            fmi2GetReal(c, vr.as_ptr(), 1, q.as_mut_ptr());
            acc += q[0];
        }
    }
    if !read {
        fmi2GetReal(c, vr.as_ptr(), 1, q.as_mut_ptr());
        acc = q[0];
    }
    fmi2FreeInstance(c);
    acc
}

fn rust_api_run(steps: usize, h: f64, read: bool) -> f64 {
    let stage = Beta::new(Params::default(), Options::default());
    let settings = Settings::with_nominals(Method::Auto, 1e-6, &stage.state_nominals());
    let mut integ = Integrator::new(settings, 0.0, SVector::<f64, 6>::zeros());
    let mut acc = 0.0;
    let sys = stage.prepared();
    // The same targets as doStep: currentCommunicationPoint k h plus h.
    for k in 0..steps {
        integ.integrate_to(&sys, k as f64 * h + h).unwrap();
        if read {
            acc += integ.state()[0];
        }
    }
    if read {
        acc
    } else {
        integ.state()[0]
    }
}

fn bench(c: &mut Criterion) {
    // Same numbers from both paths, so the comparison is of equal work.
    for read in [false, true] {
        assert_eq!(
            c_api_run(instance(), 100, 1e-3, read),
            rust_api_run(100, 1e-3, read)
        );
    }
    let groups: [(&str, usize, f64, bool, u64); 3] = [
        ("beta_1kHz_10s", 10_000, 1e-3, false, 3),
        ("beta_1kHz_10s_reading_q_t", 10_000, 1e-3, true, 3),
        ("overhead_10000_steps_of_1us", 10_000, 1e-6, false, 2),
    ];
    for (name, steps, h, read, secs) in groups {
        let mut g = c.benchmark_group(name);
        g.sample_size(20)
            .measurement_time(Duration::from_secs(secs))
            .warm_up_time(Duration::from_millis(500));
        g.bench_function("fmi2DoStep", |b| {
            b.iter_batched(
                instance,
                |c| black_box(c_api_run(c, steps, h, read)),
                BatchSize::PerIteration,
            )
        });
        g.bench_function("rust_api", |b| {
            b.iter(|| black_box(rust_api_run(steps, h, read)))
        });
        g.finish();
    }

    let mut g = c.benchmark_group("lifecycle");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    g.bench_function("instantiate_initialize_free", |b| {
        b.iter(|| fmi2FreeInstance(black_box(instance())))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
