//! The integrators on problems with known solutions: convergence order, tolerance
//! proportionality, dense output, exact landing, errors, serialization.

use motion_stage::ode::OdeSystem;
use motion_stage::solver::{Integrator, Method, Settings, SolverError};
use nalgebra::{SMatrix, SVector, Vector1, Vector2};

/// `x' = -x`, `x(t) = x0 exp(-t)`.
struct Decay;
impl OdeSystem<1> for Decay {
    fn rhs(&self, _t: f64, x: &Vector1<f64>) -> Vector1<f64> {
        -x
    }
    fn jacobian(&self, _t: f64, _x: &Vector1<f64>) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(-1.0)
    }
}

/// `q'' = -q`, `[q, v](t) = [cos t, -sin t]` from `[1, 0]`.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }
    fn jacobian(&self, _t: f64, _x: &Vector2<f64>) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0)
    }
}

/// `x' = A x` with `A = P diag(-1, -1e6) P^-1`, `P = [[1, 1], [1, -1]]`:
/// `x(t) = P diag(exp(-t), exp(-1e6 t)) P^-1 x0`.
struct Stiff;
const L2: f64 = -1e6;
impl Stiff {
    fn a() -> SMatrix<f64, 2, 2> {
        let (l1, l2) = (-1.0, L2);
        SMatrix::<f64, 2, 2>::new(
            (l1 + l2) / 2.0,
            (l1 - l2) / 2.0,
            (l1 - l2) / 2.0,
            (l1 + l2) / 2.0,
        )
    }
    fn exact(t: f64, x0: &Vector2<f64>) -> Vector2<f64> {
        // Modal coordinates: w1 = (x0 + x1)/2 decays with -1, w2 = (x0 - x1)/2 with -1e6.
        let w1 = (x0[0] + x0[1]) / 2.0 * (-t).exp();
        let w2 = (x0[0] - x0[1]) / 2.0 * (L2 * t).exp();
        Vector2::new(w1 + w2, w1 - w2)
    }
}
impl OdeSystem<2> for Stiff {
    fn rhs(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Self::a() * x
    }
    fn jacobian(&self, _t: f64, _x: &Vector2<f64>) -> SMatrix<f64, 2, 2> {
        Self::a()
    }
}

/// Non-autonomous: `x' = -5 (x - sin t) + cos t`, solution `sin t + x0 exp(-5 t)`; checks the
/// `df/dt` term of the Rosenbrock method.
struct Forced;
impl OdeSystem<1> for Forced {
    fn rhs(&self, t: f64, x: &Vector1<f64>) -> Vector1<f64> {
        Vector1::new(-5.0 * (x[0] - t.sin()) + t.cos())
    }
    fn jacobian(&self, _t: f64, _x: &Vector1<f64>) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(-5.0)
    }
}

/// Settings that make every step exactly `h` long after the start: a tolerance so loose that no
/// step is rejected and `max_step = h`.
fn fixed<const N: usize>(method: Method, h: f64) -> Settings<N> {
    Settings {
        method,
        rtol: 1e6,
        atol: SVector::repeat(1e6),
        max_step: h,
        max_steps: 100_000_000,
    }
}

fn run_fixed<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    method: Method,
    h: f64,
    x0: SVector<f64, N>,
    t_end: f64,
) -> SVector<f64, N> {
    let mut ig = Integrator::new(fixed(method, h), 0.0, x0);
    // Invalidated: the last step is cut to land on t_end instead of being interpolated.
    ig.invalidate();
    ig.integrate_to(sys, t_end).unwrap();
    assert_eq!(ig.stats().rejected_steps, 0);
    ig.state()
}

/// Observed order `log2(e(h) / e(h/2))` over three halvings, smallest of them.
fn observed_order<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    method: Method,
    h0: f64,
    x0: SVector<f64, N>,
    t_end: f64,
    exact: SVector<f64, N>,
) -> f64 {
    let errs: Vec<f64> = (0..4)
        .map(|k| {
            let h = h0 / f64::powi(2.0, k);
            (run_fixed(sys, method, h, x0, t_end) - exact).amax()
        })
        .collect();
    errs.windows(2)
        .map(|w| (w[0] / w[1]).log2())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn dopri5_is_fifth_order() {
    let t = 2.0;
    let p = observed_order(
        &Decay,
        Method::Explicit,
        0.2,
        Vector1::new(1.0),
        t,
        Vector1::new((-t).exp()),
    );
    assert!((4.6..5.6).contains(&p), "decay: order {p}");
    let p = observed_order(
        &Oscillator,
        Method::Explicit,
        0.4,
        Vector2::new(1.0, 0.0),
        t,
        Vector2::new(t.cos(), -t.sin()),
    );
    assert!((4.6..5.6).contains(&p), "oscillator: order {p}");
    // The stiff system with steps inside the stability region, across the fast transient.
    let x0 = Vector2::new(1.0, 0.0);
    let t = 1e-5;
    let p = observed_order(&Stiff, Method::Explicit, 4e-7, x0, t, Stiff::exact(t, &x0));
    assert!((4.6..5.6).contains(&p), "stiff: order {p}");
}

/// Order 5; on the linear problems with constant coefficients the observed order runs above 5
/// (5.3 to 6.0), on the forced one it is 4.8 to 4.9. Step sizes are chosen so that the finest
/// error stays well above round-off (and above the finite-difference `df/dt` of `Forced`).
#[test]
fn rodas5p_is_fifth_order() {
    let t = 2.0;
    let p = observed_order(
        &Decay,
        Method::Implicit,
        0.5,
        Vector1::new(1.0),
        t,
        Vector1::new((-t).exp()),
    );
    assert!((4.6..6.2).contains(&p), "decay: order {p}");
    let p = observed_order(
        &Oscillator,
        Method::Implicit,
        0.5,
        Vector2::new(1.0, 0.0),
        t,
        Vector2::new(t.cos(), -t.sin()),
    );
    assert!((4.6..6.2).contains(&p), "oscillator: order {p}");
    // Steps 1e4 to 1e5 times longer than the fast time constant: L-stability damps it and the
    // slow mode converges with order 5.
    let x0 = Vector2::new(1.0, 0.0);
    let t = 4.0;
    let p = observed_order(&Stiff, Method::Implicit, 1.0, x0, t, Stiff::exact(t, &x0));
    assert!((4.6..6.2).contains(&p), "stiff: order {p}");
    let p = observed_order(
        &Forced,
        Method::Implicit,
        0.2,
        Vector1::new(1.0),
        2.0,
        Vector1::new(2f64.sin() + (-10f64).exp()),
    );
    assert!((4.6..6.2).contains(&p), "forced: order {p}");
}

/// Served values come from the continuous extensions of order 4, DOPRI5's and Rodas5P's (local
/// errors `h^5`; the order observed at mid-step points is at least that).
#[test]
fn dense_output_order() {
    for (method, h0, min_order) in [(Method::Explicit, 0.4, 3.7), (Method::Implicit, 0.2, 3.7)] {
        let errs: Vec<f64> = (0..4)
            .map(|k| {
                let h = h0 / f64::powi(2.0, k);
                let mut ig = Integrator::new(fixed::<2>(method, h), 0.0, Vector2::new(1.0, 0.0));
                let mut e: f64 = 0.0;
                // Points at 0.3 and 0.7 of the steps after the start-up (step sizes grow to h).
                for i in 0..(8.0 / h) as usize {
                    for s in [0.3, 0.7] {
                        let t = 2.0 + (i as f64 + s) * h;
                        ig.integrate_to(&Oscillator, t).unwrap();
                        let x = ig.state();
                        e = e.max((x - Vector2::new(t.cos(), -t.sin())).amax());
                    }
                }
                assert!(ig.stats().served_from_dense_output > 0);
                e
            })
            .collect();
        for w in errs.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!(
                p > min_order,
                "{method:?}: dense order {p}, errors {errs:?}"
            );
        }
    }
}

/// Largest error of the oscillator at t = 0.5, 1, ..., 10 for a tolerance (atol = rtol). The
/// largest over many points, not the error at one: the error of a single point can pass near
/// zero as the phase of the error wave shifts with the tolerance.
fn oscillator_error(method: Method, rtol: f64) -> f64 {
    let s = Settings::with_nominals(method, rtol, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
    (1..=20)
        .map(|k| {
            let t = 0.5 * k as f64;
            ig.integrate_to(&Oscillator, t).unwrap();
            (ig.state() - Vector2::new(t.cos(), -t.sin())).amax()
        })
        .fold(0.0, f64::max)
}

#[test]
fn tolerance_proportionality() {
    for method in [Method::Explicit, Method::Implicit, Method::Auto] {
        let rtols = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
        let errs: Vec<f64> = rtols.iter().map(|&r| oscillator_error(method, r)).collect();
        // Least-squares slope of log(err) over log(rtol).
        let n = rtols.len() as f64;
        let xs: Vec<f64> = rtols.iter().map(|r| r.log10()).collect();
        let ys: Vec<f64> = errs.iter().map(|e| e.log10()).collect();
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        let slope = xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / xs.iter().map(|x| (x - mx) * (x - mx)).sum::<f64>();
        assert!(
            (0.8..1.25).contains(&slope),
            "{method:?}: slope {slope}, errors {errs:?}"
        );
        for (w, r) in errs.windows(2).zip(&rtols) {
            let ratio = w[0] / w[1];
            assert!(
                (5.0..20.0).contains(&ratio),
                "{method:?} at rtol {r}: ratio {ratio}, errors {errs:?}"
            );
        }
        // And the error is of the order of the tolerance, not far above it.
        for (e, r) in errs.iter().zip(&rtols) {
            assert!(*e < 100.0 * r, "{method:?}: error {e} at rtol {r}");
        }
    }
}

#[test]
fn stiff_linear_system_implicit_takes_long_steps() {
    let x0 = Vector2::new(1.0, 0.0);
    for method in [Method::Implicit, Method::Auto] {
        let s = Settings::with_nominals(method, 1e-6, &Vector2::repeat(1.0));
        let mut ig = Integrator::new(s, 0.0, x0);
        ig.integrate_to(&Stiff, 10.0).unwrap();
        let err = (ig.state() - Stiff::exact(10.0, &x0)).amax();
        assert!(err < 1e-6, "{method:?}: error {err}");
        let st = ig.stats();
        assert!(st.steps < 300, "{method:?}: {st:?}");
    }
    // The explicit method is held to the stability limit h < 3.3e-6.
    let s = Settings::with_nominals(Method::Explicit, 1e-6, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, x0);
    ig.integrate_to(&Stiff, 0.1).unwrap();
    assert!(ig.stats().steps > 25_000, "{:?}", ig.stats());
    assert!((ig.state() - Stiff::exact(0.1, &x0)).amax() < 1e-6);
}

#[test]
fn exact_landing_one_million_calls() {
    for method in [Method::Auto, Method::Explicit, Method::Implicit] {
        let s = Settings::with_nominals(method, 1e-8, &Vector2::repeat(1.0));
        let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
        for i in 1..=1_000_000u32 {
            let t = f64::from(i) / 1e6;
            ig.integrate_to(&Oscillator, t).unwrap();
            assert_eq!(ig.t(), t);
        }
        assert!((ig.t() - 1.0).abs() <= 1e-12);
        let err = (ig.state() - Vector2::new(1f64.cos(), -1f64.sin())).amax();
        assert!(err < 1e-7, "{method:?}: error {err}");
        let st = ig.stats();
        // The steps are those of one long call, not one per call.
        assert!(st.steps < 2_000, "{method:?}: {st:?}");
        assert!(st.served_from_dense_output > 990_000, "{method:?}: {st:?}");
    }
}

#[test]
fn invalidated_calls_land_on_every_point() {
    for method in [Method::Auto, Method::Explicit, Method::Implicit] {
        let s = Settings::with_nominals(method, 1e-8, &Vector2::repeat(1.0));
        let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
        for i in 1..=10_000u32 {
            let t = f64::from(i) * 1e-4;
            ig.invalidate();
            ig.integrate_to(&Oscillator, t).unwrap();
            assert_eq!(ig.t(), t);
        }
        let st = ig.stats();
        assert_eq!(st.served_from_dense_output, 0);
        assert!(st.steps >= 10_000);
        let err = (ig.state() - Vector2::new(1f64.cos(), -1f64.sin())).amax();
        assert!(err < 1e-7, "{method:?}: error {err}");
    }
}

/// Restarting at a served point (invalidate) continues from the interpolated state: the result
/// stays close to the uninterrupted run. The undamped oscillator is the worst case: each of the
/// 142 restarts adds an interpolation error of about rtol that never decays.
#[test]
fn served_then_invalidated_stays_within_tolerance() {
    for method in [Method::Auto, Method::Explicit, Method::Implicit] {
        let s = Settings::with_nominals(method, 1e-7, &Vector2::repeat(1.0));
        let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
        for i in 1..=1000u32 {
            ig.integrate_to(&Oscillator, f64::from(i) * 1e-2).unwrap();
            if i % 7 == 0 {
                ig.invalidate();
            }
        }
        let mut plain = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
        plain.integrate_to(&Oscillator, 10.0).unwrap();
        let exact = Vector2::new(10f64.cos(), -10f64.sin());
        let (err, err_plain) = ((ig.state() - exact).amax(), (plain.state() - exact).amax());
        let diff = (ig.state() - plain.state()).amax();
        assert!(
            diff < 100.0 * 1e-7,
            "{method:?}: error {err}, uninterrupted {err_plain}"
        );
    }
}

/// `x' = -x` until t = 0.5, NaN after.
struct NanAfterHalf;
impl OdeSystem<1> for NanAfterHalf {
    fn rhs(&self, t: f64, x: &Vector1<f64>) -> Vector1<f64> {
        if t > 0.5 {
            Vector1::new(f64::NAN)
        } else {
            -x
        }
    }
    fn jacobian(&self, _t: f64, _x: &Vector1<f64>) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(-1.0)
    }
}

/// `x' = 1 / (1 - t)`: `x = -ln(1 - t)`, finite values but steps shrinking towards t = 1.
struct Singular;
impl OdeSystem<1> for Singular {
    fn rhs(&self, t: f64, _x: &Vector1<f64>) -> Vector1<f64> {
        Vector1::new(1.0 / (1.0 - t))
    }
    fn jacobian(&self, _t: f64, _x: &Vector1<f64>) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::zeros()
    }
}

#[test]
fn typed_errors_keep_the_last_good_point() {
    for method in [Method::Auto, Method::Explicit, Method::Implicit] {
        let s = Settings::with_nominals(method, 1e-8, &Vector1::repeat(1.0));
        // Non-finite derivative.
        let mut ig = Integrator::new(s, 0.0, Vector1::new(1.0));
        ig.integrate_to(&NanAfterHalf, 0.2).unwrap();
        let e = ig.integrate_to(&NanAfterHalf, 1.0).unwrap_err();
        assert!(
            matches!(e, SolverError::NonFinite { t } if t <= 0.5),
            "{e:?}"
        );
        assert!(ig.t() >= 0.2 && ig.t() <= 0.5);
        assert!((ig.state()[0] - (-ig.t()).exp()).abs() < 1e-7);
        // Non-finite initial state: nothing moves.
        let mut ig = Integrator::new(s, 0.0, Vector1::new(f64::NAN));
        let e = ig.integrate_to(&Decay, 1.0).unwrap_err();
        assert_eq!(e, SolverError::NonFinite { t: 0.0 });
        assert_eq!(ig.t(), 0.0);
        // Step size below the time resolution.
        let mut ig = Integrator::new(s, 0.0, Vector1::new(0.0));
        let e = ig.integrate_to(&Singular, 2.0).unwrap_err();
        assert!(
            matches!(e, SolverError::StepTooSmall { t, .. } if t < 1.0 && t > 0.99),
            "{e:?}"
        );
        let t = ig.t();
        assert!(t > 0.99 && t < 1.0);
        let exact = -(1.0 - t).ln();
        // Close to the singularity `1 - t` itself has few significant digits left.
        assert!(
            (ig.state()[0] - exact).abs() < 1e-4 * exact,
            "{} vs {exact}",
            ig.state()[0]
        );
        // Too many steps: stops with progress, and a further call continues.
        let mut s2 = Settings::with_nominals(method, 1e-8, &Vector2::repeat(1.0));
        s2.max_steps = 20;
        let mut ig = Integrator::new(s2, 0.0, Vector2::new(1.0, 0.0));
        let e = ig.integrate_to(&Oscillator, 100.0).unwrap_err();
        assert!(
            matches!(e, SolverError::TooManySteps { max_steps: 20, .. }),
            "{e:?}"
        );
        let t1 = ig.t();
        assert!(t1 > 0.0 && t1 < 100.0);
        assert!((ig.state() - Vector2::new(t1.cos(), -t1.sin())).amax() < 1e-6);
        let _ = ig.integrate_to(&Oscillator, 100.0);
        assert!(ig.t() > t1);
        // Invalid targets.
        let mut ig = Integrator::new(s, 1.0, Vector1::new(1.0));
        for t_end in [0.5, f64::NAN, f64::INFINITY] {
            let e = ig.integrate_to(&Decay, t_end).unwrap_err();
            assert!(
                matches!(e, SolverError::InvalidTarget { t: 1.0, .. }),
                "{e:?}"
            );
        }
        assert_eq!(ig.stats().rhs_evals, 0);
    }
}

#[test]
fn auto_switches_both_ways() {
    /// Stiff while t < 1 (fast mode -1e5 coupled in), non-stiff after: `x2' = -k(t) (x2 - x1)`.
    struct Switching;
    fn k(t: f64) -> f64 {
        if t < 1.0 {
            1e5
        } else {
            1.0
        }
    }
    impl OdeSystem<2> for Switching {
        fn rhs(&self, t: f64, x: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new((3.0 * t).cos(), -k(t) * (x[1] - x[0]))
        }
        fn jacobian(&self, t: f64, _x: &Vector2<f64>) -> SMatrix<f64, 2, 2> {
            SMatrix::<f64, 2, 2>::new(0.0, 0.0, k(t), -k(t))
        }
    }
    let s = Settings::with_nominals(Method::Auto, 1e-6, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector2::new(0.0, 0.0));
    ig.integrate_to(&Switching, 0.9).unwrap();
    assert_eq!(ig.active_method(), Method::Implicit);
    ig.integrate_to(&Switching, 20.0).unwrap();
    assert_eq!(ig.active_method(), Method::Explicit);
    assert_eq!(ig.stats().method_switches, 2);
    let st = ig.stats();
    assert!(st.implicit_steps > 0 && st.implicit_steps < st.steps);
    assert!((ig.state()[0] - (60f64).sin() / 3.0).abs() < 1e-5);
}

#[test]
fn serialized_run_continues_bit_for_bit() {
    for method in [Method::Auto, Method::Explicit, Method::Implicit] {
        let mut s = Settings::with_nominals(method, 1e-6, &Vector2::repeat(1.0));
        s.max_step = f64::INFINITY;
        let mut a = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
        for i in 1..=300u32 {
            a.integrate_to(&Stiff, f64::from(i) * 1e-3).unwrap();
        }
        let json = serde_json::to_string(&a).unwrap();
        let mut b: Integrator<2> = serde_json::from_str(&json).unwrap();
        assert_eq!(a, b);
        for i in 301..=2000u32 {
            let t = f64::from(i) * 1e-3;
            if i % 500 == 0 {
                a.invalidate();
                b.invalidate();
            }
            a.integrate_to(&Stiff, t).unwrap();
            b.integrate_to(&Stiff, t).unwrap();
            let (xa, xb) = (a.state(), b.state());
            assert_eq!(xa[0].to_bits(), xb[0].to_bits());
            assert_eq!(xa[1].to_bits(), xb[1].to_bits());
        }
        assert_eq!(a.stats(), b.stats());
    }
}

/// `x' = |cos t|`, kinked at every zero of `cos t`: `x(t) = 2n + (-1)^n sin t` with
/// `n = floor(t/pi + 1/2)`. `Kinked(true)` names its smooth pieces, `Kinked(false)` claims to be
/// smooth everywhere (the default of [`OdeSystem::piece`]).
struct Kinked(bool);
impl Kinked {
    fn exact(t: f64) -> f64 {
        let n = (t / std::f64::consts::PI + 0.5).floor();
        let sign = if n as i64 % 2 == 0 { 1.0 } else { -1.0 };
        2.0 * n + sign * t.sin()
    }
}
impl OdeSystem<1> for Kinked {
    fn rhs(&self, t: f64, _x: &Vector1<f64>) -> Vector1<f64> {
        Vector1::new(t.cos().abs())
    }
    fn jacobian(&self, _t: f64, _x: &Vector1<f64>) -> SMatrix<f64, 1, 1> {
        SMatrix::<f64, 1, 1>::new(0.0)
    }
    fn piece(&self, t: f64, _x: &Vector1<f64>) -> u32 {
        if self.0 {
            u32::from(t.cos() >= 0.0)
        } else {
            0
        }
    }
}

/// Worst error of `x` over a 1 ms output grid to t = 20 (dense output included), and the stats.
fn kinked_run(method: Method, named: bool, rtol: f64) -> (f64, motion_stage::solver::Stats) {
    let s = Settings::with_nominals(method, rtol, &Vector1::new(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector1::new(0.0));
    let mut worst: f64 = 0.0;
    for i in 1..=20_000u32 {
        let t = f64::from(i) * 1e-3;
        ig.integrate_to(&Kinked(named), t).unwrap();
        worst = worst.max((ig.state()[0] - Kinked::exact(t)).abs());
    }
    (worst, ig.stats())
}

#[test]
fn steps_across_a_named_kink_are_checked_by_the_defect_and_only_those() {
    let rtol = 1e-8;
    let range = Kinked::exact(20.0) - Kinked::exact(0.0);
    for method in [Method::Explicit, Method::Implicit] {
        let (err, st) = kinked_run(method, true, rtol);
        let (err_blind, _) = kinked_run(method, false, rtol);
        eprintln!("{method:?}: error {err:.2e} (claimed smooth: {err_blind:.2e}), {st:?}");
        assert!(err < 10.0 * rtol * range, "{method:?}: error {err:e}");
        if method == Method::Explicit {
            // Blind to the kinks, DOPRI5's error estimate misses them.
            assert!(err_blind > 5.0 * err, "{err_blind:e} vs {err:e}");
        }
    }
    // DOPRI5 calls f six times per trial, seven on the trials across one of the six kinks in
    // 20 s (plus two calls to start).
    let (_, st) = kinked_run(Method::Explicit, true, rtol);
    let trials = st.steps + st.rejected_steps;
    let extra = st.rhs_evals - 2 - 6 * trials;
    assert!(
        extra > 0 && extra <= 6 * 15,
        "{extra} defect checks, {st:?}"
    );
}

/// [`Stiff`] driven by an input held over each interval: `x' = A x + [u, 0]`, as a plant whose
/// input a master changes at every communication point.
struct Driven(f64);
impl Driven {
    /// The exact step over `tau` with `u` held, in the modal coordinates of [`Stiff`].
    fn exact_step(x: &Vector2<f64>, u: f64, tau: f64) -> Vector2<f64> {
        let modal = |w: f64, b: f64, l: f64| (l * tau).exp() * w + ((l * tau).exp() - 1.0) / l * b;
        let w1 = modal((x[0] + x[1]) / 2.0, u / 2.0, -1.0);
        let w2 = modal((x[0] - x[1]) / 2.0, u / 2.0, L2);
        Vector2::new(w1 + w2, w1 - w2)
    }
}
impl OdeSystem<2> for Driven {
    fn rhs(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Stiff::a() * x + Vector2::new(self.0, 0.0)
    }
    fn jacobian(&self, _t: f64, _x: &Vector2<f64>) -> SMatrix<f64, 2, 2> {
        Stiff::a()
    }
}

/// An input that changes at every point of a stiff run: `Auto` lands each step with ROS34PW2
/// (four right-hand side calls per step instead of Rodas5P's eight to ten), most of them with
/// an iteration matrix formed at an earlier point, as accurate as the tolerance asks. Runs
/// serialized after each of ten consecutive landing steps (a matrix formed there and re-used
/// ones) pass the restore check and continue bit for bit; with the matrix formed for another
/// step size, or dropped, the check refuses them.
#[test]
fn input_changes_at_every_point_land_with_a_shared_matrix() {
    let (h, n, rtol) = (1e-3, 2000u32, 1e-6);
    let u = |k: u32| (f64::from(k) * h * 7.0).sin();
    let s = Settings::with_nominals(Method::Auto, rtol, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
    let mut exact = Vector2::new(1.0, 0.0);
    let mut err: f64 = 0.0;
    let mut copies: Vec<Integrator<2>> = Vec::new();
    for k in 0..n {
        ig.input_changed();
        ig.integrate_to(&Driven(u(k)), f64::from(k + 1) * h)
            .unwrap();
        exact = Driven::exact_step(&exact, u(k), h);
        err = err.max((ig.state() - exact).amax());
        for c in copies.iter_mut() {
            c.input_changed();
            c.integrate_to(&Driven(u(k)), f64::from(k + 1) * h).unwrap();
            assert_eq!(c.state().map(f64::to_bits), ig.state().map(f64::to_bits));
        }
        if (n / 2..n / 2 + 10).contains(&k) {
            let json = serde_json::to_string(&ig).unwrap();
            let c: Integrator<2> = serde_json::from_str(&json).unwrap();
            c.check_restored(&Driven(u(k)), ig.t(), &ig.state(), true)
                .expect("a state after a landing step is one a run produces");
            copies.push(c);
            let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
            // The Jacobian of this system is constant: only the step size changes the matrix.
            let hw = v["landing"]["h"].as_f64().expect("a landing matrix");
            v["landing"]["h"] = (hw * (1.0 + 1e-10)).into();
            let moved: Integrator<2> = serde_json::from_value(v.clone()).unwrap();
            let refused = moved.check_restored(&Driven(u(k)), ig.t(), &ig.state(), true);
            assert!(refused.is_err(), "a moved landing matrix at k = {k}");
            v["landing"] = serde_json::Value::Null;
            let dropped: Integrator<2> = serde_json::from_value(v).unwrap();
            let refused = dropped.check_restored(&Driven(u(k)), ig.t(), &ig.state(), true);
            assert!(refused.is_err(), "a dropped landing matrix at k = {k}");
        }
    }
    assert!(err < 10.0 * rtol, "error {err:e}");
    let st = ig.stats();
    assert_eq!(ig.active_method(), Method::Implicit, "{st:?}");
    // After the switch every step lands on a point: with `f` after the input change and three
    // stages, four calls a step (five with the difference quotient for `df/dt` where a matrix
    // is formed; Rodas5P takes ten), and one inverse of the iteration matrix per nine steps at
    // best.
    let implicit_calls = st.rhs_evals - 6 * (st.steps - st.implicit_steps);
    assert!(st.implicit_steps >= u64::from(n) / 2, "{st:?}");
    assert!(implicit_calls < 5 * st.implicit_steps, "{st:?}");
    assert!(4 * st.lu_decompositions < st.implicit_steps, "{st:?}");
    // Rodas5P alone, the same run: every step has to take its ten calls.
    let s = Settings::with_nominals(Method::Implicit, rtol, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
    for k in 0..n {
        ig.input_changed();
        ig.integrate_to(&Driven(u(k)), f64::from(k + 1) * h)
            .unwrap();
    }
    assert!(
        ig.stats().rhs_evals >= 9 * ig.stats().steps,
        "{:?}",
        ig.stats()
    );
    assert!((ig.state() - exact).amax() < 10.0 * rtol);
}

/// A plant whose stiffness fades (`x' = A(t) x + [u, 0]`, the fast eigenvalue going from
/// `-1e5` to `-1`), its input changed at every 1 ms point: `Auto` goes implicit, lands the
/// points with shared matrices, and goes back to DOPRI5 as the stiffness fades. The state
/// after every point, through both switches, passes the restore check.
#[test]
fn every_point_of_a_run_through_landing_steps_and_switches_passes_the_restore_check() {
    struct Fading(f64);
    impl Fading {
        fn a(t: f64) -> SMatrix<f64, 2, 2> {
            let l2 = -1e5 * (-8.0 * t).exp() - 1.0;
            SMatrix::<f64, 2, 2>::new(-1.0, 0.5, 0.0, l2)
        }
    }
    impl OdeSystem<2> for Fading {
        fn rhs(&self, t: f64, x: &Vector2<f64>) -> Vector2<f64> {
            Fading::a(t) * x + Vector2::new(self.0, 1.0)
        }
        fn jacobian(&self, t: f64, _x: &Vector2<f64>) -> SMatrix<f64, 2, 2> {
            Fading::a(t)
        }
    }
    let h = 1e-3;
    let u = |k: u32| (f64::from(k) * h * 7.0).sin();
    let s = Settings::with_nominals(Method::Auto, 1e-6, &Vector2::repeat(1.0));
    let mut ig = Integrator::new(s, 0.0, Vector2::new(1.0, 0.0));
    let mut landed_with_shared = false;
    for k in 0..2000 {
        ig.input_changed();
        ig.integrate_to(&Fading(u(k)), f64::from(k + 1) * h)
            .unwrap();
        let json = serde_json::to_string(&ig).unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        landed_with_shared |= v["landing"]["reuses"].as_u64().is_some_and(|r| r > 0);
        let c: Integrator<2> = serde_json::from_str(&json).unwrap();
        if let Err(e) = c.check_restored(&Fading(u(k)), ig.t(), &ig.state(), true) {
            panic!("point {k}: {e}; {:?}", ig.stats());
        }
    }
    let st = ig.stats();
    assert!(landed_with_shared, "{st:?}");
    assert!(st.method_switches >= 2, "{st:?}");
    assert_eq!(ig.active_method(), Method::Explicit, "{st:?}");
}
