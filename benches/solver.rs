//! Speed of the internal integrators on the paper's closed loops (issue targets in brackets):
//! 2 s of beta at the defaults [<= 1 ms], the stiff bristle case [<= 2 ms], and 10 s of alpha
//! called at 1 kHz versus one call [<= 2x].

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use motion_stage::model::params::Params;
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::ode::OdeSystem;
use motion_stage::solver::{Integrator, Method, Settings, Stats};
use nalgebra::SVector;
use std::time::Duration;

fn run<const N: usize, S>(sys: &S, method: Method, rtol: f64, t_end: f64, calls: u32) -> Stats
where
    S: OdeSystem<N> + StageModel<N>,
{
    let s = Settings::with_nominals(method, rtol, &sys.state_nominals());
    let mut ig = Integrator::new(s, 0.0, SVector::<f64, N>::zeros());
    for i in 1..=calls {
        ig.integrate_to(sys, t_end * f64::from(i) / f64::from(calls))
            .expect("integration failed");
    }
    black_box(ig.state());
    ig.stats()
}

fn stiff() -> Params {
    Params {
        sigma_0: 2.2e8,
        sigma_1: 2370.0,
        ..Params::default()
    }
}

fn benches(c: &mut Criterion) {
    let beta: Stage<6> = Stage::new(Params::default(), Default::default());
    let beta_stiff: Stage<6> = Stage::new(stiff(), Default::default());
    let alpha: Stage<4> = Stage::new(Params::default(), Default::default());
    let mut g = c.benchmark_group("solver");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for method in Method::ALL {
        eprintln!(
            "beta 2 s {}: {:?}",
            method.name(),
            run(&beta, method, 1e-6, 2.0, 1)
        );
        g.bench_function(format!("beta_default_2s_{}", method.name()), |b| {
            b.iter(|| run(&beta, method, 1e-6, 2.0, 1))
        });
    }
    for method in [Method::Auto, Method::Implicit] {
        eprintln!(
            "beta stiff 0.5 s {}: {:?}",
            method.name(),
            run(&beta_stiff, method, 1e-6, 0.5, 1)
        );
        g.bench_function(format!("beta_stiff_0.5s_{}", method.name()), |b| {
            b.iter(|| run(&beta_stiff, method, 1e-6, 0.5, 1))
        });
    }
    eprintln!(
        "alpha 10 s one call: {:?}",
        run(&alpha, Method::Auto, 1e-6, 10.0, 1)
    );
    eprintln!(
        "alpha 10 s at 1 kHz: {:?}",
        run(&alpha, Method::Auto, 1e-6, 10.0, 10_000)
    );
    g.bench_function("alpha_10s_one_call", |b| {
        b.iter(|| run(&alpha, Method::Auto, 1e-6, 10.0, 1))
    });
    g.bench_function("alpha_10s_1kHz_calls", |b| {
        b.iter(|| run(&alpha, Method::Auto, 1e-6, 10.0, 10_000))
    });
    g.finish();
}

criterion_group!(solver, benches);
criterion_main!(solver);
