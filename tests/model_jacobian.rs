//! The analytic Jacobians of both systems against central finite differences at random states
//! with v != 0.

use motion_stage::model::{Alpha, Beta, InputSignal, Inputs, Options, Params, ReferenceSource};
use motion_stage::ode::OdeSystem;
use nalgebra::{SMatrix, SVector};

/// A small deterministic generator (xorshift64*), so the test needs no extra crate.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

fn fd_jacobian<const N: usize, S: OdeSystem<N>>(
    s: &S,
    t: f64,
    x: &SVector<f64, N>,
    scale: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let mut j = SMatrix::<f64, N, N>::zeros();
    for k in 0..N {
        // Fourth-order central stencil: truncation ~h^4, so a step large enough to keep
        // rounding small (1e-3 of the component's scale) is still accurate.
        let h = 1e-3 * scale[k];
        let at = |d: f64| {
            let mut y = *x;
            y[k] += d;
            s.rhs(t, &y)
        };
        let d = (at(-2.0 * h) - at(2.0 * h) + (at(h) - at(-h)) * 8.0) / (12.0 * h);
        j.set_column(k, &d);
    }
    j
}

fn assert_close<const N: usize>(a: &SMatrix<f64, N, N>, f: &SMatrix<f64, N, N>, what: &str) {
    let big = a.abs().max();
    for r in 0..N {
        for c in 0..N {
            let (x, y) = (a[(r, c)], f[(r, c)]);
            if x.abs().max(y.abs()) < 1e-9 * big {
                continue; // a tiny entry: finite differences cannot resolve it relatively
            }
            let rel = (x - y).abs() / x.abs().max(y.abs());
            assert!(
                rel <= 1e-6,
                "{what}: entry ({r},{c}) analytic {x} vs FD {y}, rel {rel}"
            );
        }
    }
}

fn options(external: bool, controller: bool) -> Options {
    Options {
        reference_source: if external {
            ReferenceSource::External
        } else {
            ReferenceSource::InternalRamp
        },
        use_internal_controller: controller,
        use_feedforward: true,
    }
}

#[test]
fn alpha_jacobian_matches_finite_differences() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for i in 0..200 {
        let mut s = Alpha::new(Params::default(), options(i % 3 == 0, i % 5 != 0));
        s.input = InputSignal::constant(Inputs {
            r: 1e-3,
            r_dot: 0.01,
            r_ddot: 0.3,
            f_ext: 2.0,
        });
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let x = SVector::<f64, 4>::new(
            rng.uniform(-1e-3, 1e-3),
            sign * rng.uniform(1e-4, 0.05),
            rng.uniform(-4e-6, 4e-6),
            rng.uniform(-1e-5, 1e-5),
        );
        let scale = SVector::<f64, 4>::new(1e-3, x[1].abs(), 3e-6, 1e-5);
        let t = rng.uniform(0.0, 2.0);
        assert_close(&s.jacobian(t, &x), &fd_jacobian(&s, t, &x, &scale), "alpha");
    }
}

#[test]
fn beta_jacobian_matches_finite_differences() {
    let mut rng = Rng(0x0fed_cba9_8765_4321);
    for i in 0..200 {
        let mut s = Beta::new(Params::default(), options(i % 3 == 0, i % 5 != 0));
        s.input = InputSignal::constant(Inputs {
            r: -2e-3,
            r_dot: -0.01,
            r_ddot: 0.1,
            f_ext: -1.0,
        });
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let x = SVector::<f64, 6>::from([
            rng.uniform(-1e-3, 1e-3),
            rng.uniform(-1e-3, 1e-3),
            rng.uniform(-0.05, 0.05),
            sign * rng.uniform(1e-4, 0.05),
            rng.uniform(-4e-6, 4e-6),
            rng.uniform(-1e-5, 1e-5),
        ]);
        let scale = SVector::<f64, 6>::from([1e-3, 1e-3, 1e-2, x[3].abs(), 3e-6, 1e-5]);
        let t = rng.uniform(0.0, 2.0);
        assert_close(&s.jacobian(t, &x), &fd_jacobian(&s, t, &x, &scale), "beta");
    }
}

/// Parameter sets away from the defaults: PD, stiff bristles, no micro-damping, a stiff and a
/// soft isolator, light and heavy bodies, a narrow Stribeck region.
fn parameter_sets() -> Vec<Params> {
    let d = Params::default();
    vec![
        Params { k_i: 0.0, ..d },
        Params {
            sigma_0: 2.2e8,
            sigma_1: 0.0,
            ..d
        },
        Params {
            k_fi: 4e7,
            c_fi: 2e3,
            ..d
        },
        Params {
            k_fi: 4e2,
            c_fi: 0.0,
            m_t: 0.5,
            m_b: 2.0,
            ..d
        },
        Params {
            v_s: 1e-3,
            f_s: 9.0,
            f_c: 2.0,
            sigma_2: 0.0,
            ..d
        },
        Params {
            k_p: 6.5e5,
            k_i: 8e6,
            k_d: 20.0,
            ..d
        },
    ]
}

#[test]
fn jacobians_match_finite_differences_over_parameter_sets() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    for (n, p) in parameter_sets().into_iter().enumerate() {
        for i in 0..60 {
            let mut opts = options(i % 3 == 0, i % 4 != 0);
            opts.use_feedforward = i % 2 == 0;
            let input = InputSignal::constant(Inputs {
                r: 5e-4,
                r_dot: 0.02,
                r_ddot: -0.2,
                f_ext: 0.5,
            });
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            // Bristle deflections up to the steady one, f_S / sigma_0.
            let zmax = 1.5 * p.f_s / p.sigma_0;
            let t = rng.uniform(0.0, 1.0);

            let mut a = Alpha::new(p, opts);
            a.input = input;
            let xa = SVector::<f64, 4>::new(
                rng.uniform(-1e-3, 1e-3),
                sign * rng.uniform(0.05 * p.v_s, 3.0 * p.v_s),
                rng.uniform(-zmax, zmax),
                rng.uniform(-1e-5, 1e-5),
            );
            let sa = SVector::<f64, 4>::new(1e-3, xa[1].abs(), zmax, 1e-5);
            assert_close(
                &a.jacobian(t, &xa),
                &fd_jacobian(&a, t, &xa, &sa),
                &format!("alpha set {n}"),
            );

            let mut b = Beta::new(p, opts);
            b.input = input;
            let xb = SVector::<f64, 6>::from([
                rng.uniform(-1e-3, 1e-3),
                rng.uniform(-1e-3, 1e-3),
                rng.uniform(-0.05, 0.05),
                sign * rng.uniform(0.05 * p.v_s, 3.0 * p.v_s),
                rng.uniform(-zmax, zmax),
                rng.uniform(-1e-5, 1e-5),
            ]);
            let sb = SVector::<f64, 6>::from([1e-3, 1e-3, 1e-2, xb[3].abs(), zmax, 1e-5]);
            assert_close(
                &b.jacobian(t, &xb),
                &fd_jacobian(&b, t, &xb, &sb),
                &format!("beta set {n}"),
            );
        }
    }
}

/// `df/dt` at fixed state by a central difference: `f` is affine in `t` over an interval (ramp,
/// inputs with constant slopes), so the stencil is exact up to rounding.
fn fd_time<const N: usize, S: OdeSystem<N>>(s: &S, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
    let h = 1e-3;
    (s.rhs(t + h, x) - s.rhs(t - h, x)) / (2.0 * h)
}

fn assert_close_v<const N: usize>(a: &SVector<f64, N>, f: &SVector<f64, N>, what: &str) {
    let big = a.abs().max().max(f.abs().max());
    assert!(big > 0.0, "{what}: both zero");
    let err = (a - f).abs().max();
    assert!(err <= 1e-7 * big, "{what}: analytic {a:?} vs FD {f:?}");
}

#[test]
fn time_derivatives_match_finite_differences() {
    let mut rng = Rng(0x7171_0000_2222_3333);
    for i in 0..48 {
        let mut opts = options(i % 2 == 0, i % 3 != 0);
        opts.use_feedforward = i % 4 < 2;
        // Inputs with slopes (first-order interpolation), here from t0 = 0.3.
        let input = InputSignal {
            t0: 0.3,
            value: Inputs {
                r: 1e-3,
                r_dot: 0.01,
                r_ddot: 0.2,
                f_ext: 0.5,
            },
            slope: Inputs {
                r: rng.uniform(-0.05, 0.05),
                r_dot: rng.uniform(-1.0, 1.0),
                r_ddot: rng.uniform(-10.0, 10.0),
                f_ext: rng.uniform(-20.0, 20.0),
            },
        };
        let t = rng.uniform(0.3, 0.8);
        let mut a = Alpha::new(Params::default(), opts);
        a.input = input;
        let xa = SVector::<f64, 4>::new(1e-4, 0.012, 2e-6, 1e-6);
        let da = a.time_derivative(t, &xa).expect("alpha knows df/dt");
        assert_close_v(&da, &fd_time(&a, t, &xa), &format!("alpha case {i}"));

        let mut b = Beta::new(Params::default(), opts);
        b.input = input;
        let xb = SVector::<f64, 6>::from([1e-4, 2e-4, 0.011, 0.009, 2e-6, 1e-6]);
        let db = b.time_derivative(t, &xb).expect("beta knows df/dt");
        assert_close_v(&db, &fd_time(&b, t, &xb), &format!("beta case {i}"));
    }
}
