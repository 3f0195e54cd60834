//! The stability map of the figures: 200 x 200 eigenvalue problems of System beta.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use motion_stage::model::{Params, System};
use std::time::Duration;
use study::maps::{stability_map, Axis, Spacing};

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

criterion_group!(benches, map);
criterion_main!(benches);
