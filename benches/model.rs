//! Speed of the hot paths: one right-hand side and one analytic Jacobian of System beta (the
//! stability map's benchmark is study/benches/maps.rs).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use motion_stage::model::{Beta, Options, Params};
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

criterion_group!(benches, model);
criterion_main!(benches);
