//! The slipping equilibria are equilibria: in error coordinates every derivative vanishes to
//! rounding (in absolute coordinates q_t' = q_b' = v_r, so e' = q_t' - v_r is what vanishes).

mod common;

use common::{friction, parameter_sets};
use motion_stage::analysis::{alpha_equilibrium, beta_equilibrium, steady_friction};
use motion_stage::model::{Alpha, Beta, Options, Params};
use motion_stage::ode::OdeSystem;
use nalgebra::SVector;

const TOL: f64 = 1e-12;

#[test]
fn alpha_equilibrium_is_an_equilibrium() {
    for p in parameter_sets() {
        let s = Alpha::new(p, Options::default());
        let x0 = alpha_equilibrium(&p).unwrap();
        let f0 = steady_friction(&p).abs();
        let m = p.m_alpha();
        for t in [0.0, 0.37, 5.0] {
            // The equilibrium moves with the ramp: q_t = e + v_r t.
            let mut x = x0;
            x[0] += p.v_r * t;
            let f = s.rhs(t, &x);
            assert!(
                (f[0] - p.v_r).abs() <= TOL * p.v_r.abs(),
                "e' = {}",
                f[0] - p.v_r
            );
            assert!(f[1].abs() <= TOL * f0 / m, "e'' = {} at {p:?}", f[1]);
            assert!(f[2].abs() <= TOL * p.v_r.abs(), "z' = {}", f[2]);
            if p.k_i != 0.0 {
                assert!(f[3].abs() <= TOL * (f0 / p.k_p.max(1.0)), "e = {}", f[3]);
            }
        }
    }
}

#[test]
fn beta_equilibrium_is_an_equilibrium() {
    for p in parameter_sets() {
        let s = Beta::new(p, Options::default());
        let x0 = beta_equilibrium(&p).unwrap();
        let f0 = steady_friction(&p).abs();
        for t in [0.0, 0.37, 5.0] {
            let mut x = x0;
            x[0] += p.v_r * t;
            x[1] += p.v_r * t;
            let f = s.rhs(t, &x);
            assert!((f[0] - p.v_r).abs() <= TOL * p.v_r.abs());
            assert!((f[1] - p.v_r).abs() <= TOL * p.v_r.abs());
            assert!(f[2].abs() <= TOL * f0 / p.m_t, "e_t'' = {}", f[2]);
            assert!(f[3].abs() <= TOL * f0 / p.m_b, "e_b'' = {}", f[3]);
            assert!(f[4].abs() <= TOL * p.v_r.abs(), "z' = {}", f[4]);
            if p.k_i != 0.0 {
                assert!(f[5].abs() <= TOL * (f0 / p.k_p.max(1.0)));
            }
        }
    }
}

/// The equilibria in the paper's closed form (slipping equilibrium, PD and PID, r'' = 0):
/// PD `[-f_f0/k_p, e_b0pd, 0, 0, h(v_r), 0]` with `e_b0pd = -k_t f_f0/(k_p k_FI)`,
/// `k_t = k_p + k_FI`; PID `[0, -f_f0/k_FI, 0, 0, h(v_r), -f_f0]` (the last is `epsilon_i`).
#[test]
fn equilibria_match_the_papers_expressions() {
    for p in parameter_sets() {
        let fr = friction(&p, p.v_r);
        let f0 = p.sigma_0 * fr.h + p.sigma_2 * p.v_r;
        let a = alpha_equilibrium(&p).unwrap();
        let b = beta_equilibrium(&p).unwrap();
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-13 * x.abs().max(y.abs());
        assert!(close(a[2], fr.h) && close(b[4], fr.h));
        assert!(a[1] == p.v_r && b[2] == p.v_r && b[3] == p.v_r);
        if p.k_i == 0.0 {
            let kt = p.k_p + p.k_fi;
            assert!(close(a[0], -f0 / p.k_p) && close(b[0], -f0 / p.k_p));
            assert!(close(b[1], -kt * f0 / (p.k_p * p.k_fi)));
        } else {
            assert!(a[0] == 0.0 && b[0] == 0.0);
            assert!(close(b[1], -f0 / p.k_fi));
            assert!(close(p.k_i * a[3], -f0) && close(p.k_i * b[5], -f0));
        }
    }
}

#[test]
fn pid_equilibrium_without_proportional_gain() {
    // k_p = 0 with k_i > 0: the integral alone balances friction.
    let p = Params {
        k_p: 0.0,
        ..Params::default()
    };
    let x: SVector<f64, 4> = alpha_equilibrium(&p).unwrap();
    let f = Alpha::new(p, Options::default()).rhs(0.0, &x);
    assert!(f[1].abs() <= TOL * steady_friction(&p));
}
