//! Rodas3 (Sandu, Verwer, Blom, Spee, Carmichael, Potra 1997, "Benchmarking stiff ODE solvers
//! for atmospheric chemistry problems II: Rosenbrock solvers", Atmos. Environ. 31:3459): a
//! four-stage Rosenbrock method of order 3 with an embedded order-2 solution, stiffly accurate
//! and L-stable, with `gamma = 1/2`. Its second stage is evaluated at the start point, so a step
//! costs two new right-hand side calls and four solves with `I/(gamma h) - J`, against seven
//! calls and eight solves of Rodas5P. [`Method::Auto`](super::Method::Auto) takes it for the
//! short implicit steps that land on a communication point after an input change (the rule is
//! documented on [`Integrator`](super::Integrator)), where Rodas5P's order is wasted. Written in
//! the same `U_i` variables as Rodas5P; the last increment is the difference of the order-3 and
//! order-2 solutions.

use nalgebra::SVector;

use super::iteration::Solver;
use super::{err_norm, finite, weights};
use crate::ode::OdeSystem;

/// The error estimate `U_4` is of order `h^3`: the step size controller's exponent.
#[cfg(test)]
pub(super) const ERR_EXPO: f64 = 1.0 / 3.0;
pub(super) const GAMMA: f64 = 0.5;
// `gamma_i h f_t` of stages 1 and 2 (stages 3 and 4 have none).
const G1: f64 = 0.5;
const G2: f64 = 1.5;
// Stage points: `x2 = x`, `x3 = x + 2 U_1`, `x4 = x3 + U_3`; `x1 = x4 + U_4`.
const A31: f64 = 2.0;
const C21: f64 = 4.0;
const C31: f64 = 1.0;
const C32: f64 = -1.0;
const C41: f64 = 1.0;
const C42: f64 = -1.0;
const C43: f64 = -8.0 / 3.0;

/// The local error estimate is held to this fraction of the user's tolerance, a sixth of
/// Rodas5P's: the estimate is that of the order-2 solution, and on very stiff friction (System
/// beta with the stiff LuGre parameters of `benchmarks/scenarios.json`, its input changed at
/// every 1 ms point) Rodas5P's fraction let the global error grow to 7e-6 at `rtol = 1e-6`,
/// against 1.45e-6 with Rodas5P alone; 1/20 gave 1.8e-6, this fraction gives Rodas5P's.
pub(super) const LOCAL_TOL_FRACTION: f64 = 1.0 / 30.0;

pub(super) struct Trial<const N: usize> {
    pub x1: SVector<f64, N>,
    /// Weighted RMS of the difference between the order-3 and order-2 solutions.
    pub err: f64,
    /// Whether every stage lay in the smooth piece of the start point (no kink crossed).
    pub smooth: bool,
}

/// A trial step of size `h` from `(t, x)`, given `f0 = f(t, x)`, `f_t = df/dt (t, x)` and the
/// inverse of `I/(GAMMA h) - J`. Two right-hand side calls.
#[allow(clippy::too_many_arguments)]
pub(super) fn trial<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    f_t: &SVector<f64, N>,
    lu: &Solver<N>,
    h: f64,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> Trial<N> {
    let piece = sys.piece(t, x);
    let hi = 1.0 / h;
    let u1 = lu.solve(&(f0 + f_t * (h * G1)));
    let u2 = lu.solve(&(f0 + f_t * (h * G2) + u1 * (C21 * hi)));
    let t1 = t + h;
    let x3 = x + u1 * A31;
    let f3 = sys.rhs(t1, &x3);
    let u3 = lu.solve(&(f3 + (u1 * C31 + u2 * C32) * hi));
    let x4 = x3 + u3;
    let f4 = sys.rhs(t1, &x4);
    let e = lu.solve(&(f4 + (u1 * C41 + u2 * C42 + u3 * C43) * hi));
    let x1 = x4 + e;
    let smooth =
        sys.piece(t1, &x3) == piece && sys.piece(t1, &x4) == piece && sys.piece(t1, &x1) == piece;
    let w = weights(x, &x1, rtol, atol);
    let err = if finite(&x1) {
        err_norm(&e, &w)
    } else {
        f64::NAN
    };
    Trial { x1, err, smooth }
}

#[cfg(test)]
mod tests {
    use super::super::iteration::factor;
    use super::*;
    use nalgebra::SMatrix;

    /// `x' = -x^2 + cos(t)`, `x(0) = 1`: nonlinear and non-autonomous, so that the `f_t` terms
    /// count.
    struct Riccati;

    impl OdeSystem<1> for Riccati {
        fn rhs(&self, t: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(-x[0] * x[0] + t.cos())
        }
        fn jacobian(&self, _t: f64, x: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(-2.0 * x[0])
        }
        fn time_derivative(&self, t: f64, _x: &SVector<f64, 1>) -> Option<SVector<f64, 1>> {
            Some(SVector::<f64, 1>::new(-t.sin()))
        }
    }

    fn step<S: OdeSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
    ) -> (SVector<f64, N>, f64) {
        let f0 = sys.rhs(t, x);
        let f_t = sys.time_derivative(t, x).expect("analytic");
        let lu = factor(&sys.jacobian(t, x), h, GAMMA, S::UNIT_ROWS).expect("regular");
        let atol = SVector::<f64, N>::repeat(1.0);
        let tr = trial(sys, t, x, &f0, &f_t, &lu, h, 0.0, &atol);
        // With rtol 0 and atol 1 the error norm is the RMS of U_4.
        (tr.x1, tr.err)
    }

    /// A reference solution of the Riccati problem by many small steps of the classical
    /// Runge-Kutta method (error far below the local errors measured here).
    fn reference(t_end: f64) -> f64 {
        let f = |t: f64, x: f64| -x * x + t.cos();
        let n = 20_000;
        let h = t_end / n as f64;
        let mut x = 1.0;
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, x);
            let k2 = f(t + h / 2.0, x + h / 2.0 * k1);
            let k3 = f(t + h / 2.0, x + h / 2.0 * k2);
            let k4 = f(t + h, x + h * k3);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        x
    }

    /// Order 3: the local error of one step falls at least as `h^4` (16x per halving; on this
    /// scalar problem it falls as `h^5`), the embedded estimate as `h^3` (8x): the coefficients
    /// and the `f_t` terms are right (a wrong one leaves an error of order `h^2` or `h^3`).
    #[test]
    fn local_error_and_estimate_have_the_orders_of_the_method() {
        let x0 = SVector::<f64, 1>::new(1.0);
        let errs: Vec<(f64, f64)> = [0.1, 0.05, 0.025, 0.0125]
            .iter()
            .map(|&h| {
                let (x1, est) = step(&Riccati, 0.0, &x0, h);
                ((x1[0] - reference(h)).abs(), est)
            })
            .collect();
        for w in errs.windows(2) {
            let (local, estimate) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
            assert!(local > 13.0, "local error ratio {local}");
            assert!((6.5..10.0).contains(&estimate), "estimate ratio {estimate}");
        }
        assert!((ERR_EXPO - 1.0 / 3.0).abs() < 1e-15);
    }

    /// L-stable and stiffly accurate: on `x' = lambda (x - cos t) - sin t` (solution `cos t`
    /// plus a transient) a step far beyond `1/|lambda|` lands on the smooth solution.
    #[test]
    fn stiff_components_are_damped_in_one_step() {
        struct Prothero(f64);
        impl OdeSystem<1> for Prothero {
            fn rhs(&self, t: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
                SVector::<f64, 1>::new(self.0 * (x[0] - t.cos()) - t.sin())
            }
            fn jacobian(&self, _t: f64, _x: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
                SMatrix::<f64, 1, 1>::new(self.0)
            }
            fn time_derivative(&self, t: f64, _x: &SVector<f64, 1>) -> Option<SVector<f64, 1>> {
                Some(SVector::<f64, 1>::new(self.0 * t.sin() - t.cos()))
            }
        }
        let h = 0.01;
        let sys = Prothero(-1e8);
        let (x1, _) = step(&sys, 0.0, &SVector::<f64, 1>::new(2.0), h);
        let (smooth, _) = step(&sys, 0.0, &SVector::<f64, 1>::new(1.0), h);
        // The transient of size 1 is damped to R(h lambda) = O(1 / (h lambda)) = O(1e-6)
        // (R(infinity) = 0; an A-stable method with |R(infinity)| near 1 would keep most of
        // it), and the step from the smooth solution is accurate.
        assert!(
            (x1[0] - smooth[0]).abs() < 1e-5,
            "{} vs {}",
            x1[0],
            smooth[0]
        );
        assert!((smooth[0] - h.cos()).abs() < 1e-9, "{}", smooth[0]);
    }
}
