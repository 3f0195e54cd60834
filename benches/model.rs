//! Speed of the hot paths: one right-hand side and one analytic Jacobian of System beta, and a
//! 200 x 200 k_p-k_d stability map of beta (targets: 50 ns, 200 ns, 0.5 s on 2 cores).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use motion_stage::analysis::{stability_map, Axis, Spacing};
use motion_stage::model::{Beta, Options, Params, System};
use motion_stage::ode::OdeSystem;
use nalgebra::SVector;
use std::time::Duration;

fn state() -> SVector<f64, 6> {
    SVector::<f64, 6>::from([1.1e-4, -2.0e-4, 0.0102, 0.0097, 2.7e-6, -5.0e-6])
}

fn model(c: &mut Criterion) {
    let s = Beta::new(Params::default(), Options::default());
    let x = state();
    let mut g = c.benchmark_group("beta");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.bench_function("rhs", |b| b.iter(|| s.rhs(black_box(0.3), black_box(&x))));
    g.bench_function("jacobian", |b| {
        b.iter(|| s.jacobian(black_box(0.3), black_box(&x)))
    });
    g.finish();
}

fn map(c: &mut Criterion) {
    let p = Params::default();
    let x = Axis::new("k_p", 1e3, 1e7, 200, Spacing::Log).unwrap();
    let y = Axis::new("k_d", 1.0, 1e4, 200, Spacing::Log).unwrap();
    let mut g = c.benchmark_group("map");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    g.bench_function("beta_kp_kd_200x200", |b| {
        b.iter(|| stability_map(System::Beta, black_box(&p), &x, &y))
    });
    g.finish();
}

criterion_group!(benches, model, map);
criterion_main!(benches);
