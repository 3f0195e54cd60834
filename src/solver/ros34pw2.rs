//! ROS34PW2 (Rang and Angermann 2005, "New Rosenbrock W-methods of order 3 for partial
//! differential algebraic equations of index 1", BIT 45:761): a four-stage Rosenbrock
//! W-method of order 3 with an embedded order-2 solution, stiffly accurate and L-stable. As a
//! W-method it keeps its order with any matrix in place of the Jacobian (and of `df/dt`), so
//! the landing steps of [`Method::Auto`](super::Method::Auto) share one inverse of the
//! iteration matrix over several communication points (the rule is documented on
//! [`Integrator`](super::Integrator)). A step costs three right-hand side calls and four
//! solves, against seven calls, eight solves, a Jacobian and an inverse of Rodas5P.
//!
//! The published tableau (`alpha`, `Gamma`, `b`, `b_hat`) is written once below; the
//! coefficients of the `U_i = sum_j Gamma_ij k_j` form that Rodas5P uses too (one solve per
//! stage, no product with the matrix) are derived from it at compile time.
// The tableau with the digits it was published with.
#![allow(clippy::excessive_precision)]

use nalgebra::SVector;

use super::iteration::Solver;
use super::{err_norm, finite, weights};
use crate::ode::OdeSystem;

const S: usize = 4;
pub(super) const GAMMA: f64 = 4.358_665_215_084_590e-1;
/// `alpha_ij`, strictly lower.
const ALPHA: [[f64; S]; S] = [
    [0.0; S],
    [8.717_330_430_169_180_1e-1, 0.0, 0.0, 0.0],
    [
        8.445_706_001_536_942_3e-1,
        -1.129_906_423_648_418_5e-1,
        0.0,
        0.0,
    ],
    [0.0, 0.0, 1.0, 0.0],
];
/// `Gamma_ij`, lower, `GAMMA` on the diagonal.
const GAMMA_M: [[f64; S]; S] = [
    [GAMMA, 0.0, 0.0, 0.0],
    [-8.717_330_430_169_180_1e-1, GAMMA, 0.0, 0.0],
    [
        -9.033_805_701_304_408_2e-1,
        5.418_067_238_809_532_6e-2,
        GAMMA,
        0.0,
    ],
    [
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021_4e-1,
        GAMMA,
    ],
];
const B: [f64; S] = [
    2.421_238_070_609_534_6e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102_0,
    GAMMA,
];
const B_HAT: [f64; S] = [
    3.781_090_314_581_936_9e-1,
    -9.604_229_221_242_317_8e-2,
    0.5,
    2.179_332_607_542_295_0e-1,
];

/// The error estimate is of order `h^3`: the step size controller's exponent.
#[cfg(test)]
pub(super) const ERR_EXPO: f64 = 1.0 / 3.0;

/// The local error estimate is held to this fraction of the user's tolerance, a sixth of
/// Rodas5P's: the estimate is that of the order-2 solution, and on very stiff friction (System
/// beta with the stiff LuGre parameters of `benchmarks/scenarios.json`, its input changed at
/// every 1 ms point) Rodas5P's fraction let the global error of an order-3 landing step grow
/// to 7e-6 at `rtol = 1e-6`, against 1.45e-6 with Rodas5P alone; this fraction gives
/// Rodas5P's.
pub(super) const LOCAL_TOL_FRACTION: f64 = 1.0 / 30.0;

/// `Gamma^-1` by forward substitution.
const fn gamma_inverse() -> [[f64; S]; S] {
    let mut inv = [[0.0; S]; S];
    let mut i = 0;
    while i < S {
        inv[i][i] = 1.0 / GAMMA_M[i][i];
        let mut j = 0;
        while j < i {
            let mut s = 0.0;
            let mut k = j;
            while k < i {
                s += GAMMA_M[i][k] * inv[k][j];
                k += 1;
            }
            inv[i][j] = -s / GAMMA_M[i][i];
            j += 1;
        }
        i += 1;
    }
    inv
}

/// `v^T Gamma^-1`.
const fn row_times_inverse(v: &[f64; S]) -> [f64; S] {
    let inv = gamma_inverse();
    let mut out = [0.0; S];
    let mut j = 0;
    while j < S {
        let mut k = j;
        while k < S {
            out[j] += v[k] * inv[k][j];
            k += 1;
        }
        j += 1;
    }
    out
}

/// The coefficients of the `U` form: stage points `x + sum_j A_ij U_j` at `t + c_i h`,
/// stage equations `(I/(gamma h) - J) U_i = f_i + sum_j C_ij U_j / h + g_i h f_t`, solution
/// `x + sum_j M_j U_j`, error estimate `sum_j E_j U_j`.
struct Coefficients {
    a: [[f64; S]; S],
    c: [[f64; S]; S],
    time: [f64; S],
    g: [f64; S],
    m: [f64; S],
    e: [f64; S],
}

const fn derive() -> Coefficients {
    let inv = gamma_inverse();
    let mut k = Coefficients {
        a: [[0.0; S]; S],
        c: [[0.0; S]; S],
        time: [0.0; S],
        g: [0.0; S],
        m: row_times_inverse(&B),
        e: [0.0; S],
    };
    let m_hat = row_times_inverse(&B_HAT);
    let mut i = 0;
    while i < S {
        k.a[i] = row_times_inverse(&ALPHA[i]);
        let mut j = 0;
        while j < S {
            if j < i {
                k.c[i][j] = -inv[i][j];
            }
            k.time[i] += ALPHA[i][j];
            k.g[i] += GAMMA_M[i][j];
            j += 1;
        }
        k.e[i] = k.m[i] - m_hat[i];
        i += 1;
    }
    k
}

const K: Coefficients = derive();
const A: [[f64; S]; S] = K.a;
const C: [[f64; S]; S] = K.c;
const G: [f64; S] = K.g;
const E: [f64; S] = K.e;
// Stiffly accurate: the last stage is at `t + h`, and the solution is its point plus `U_4`.
const _: () = assert!(K.time[3] == 1.0 && K.m[3] == 1.0);

pub(super) struct Trial<const N: usize> {
    pub x1: SVector<f64, N>,
    /// Weighted RMS of the difference between the order-3 and order-2 solutions.
    pub err: f64,
    /// Whether every stage lay in the smooth piece of the start point (no kink crossed).
    pub smooth: bool,
}

/// A trial step of size `h` from `(t, x)`, given `f0 = f(t, x)`, `w_t` (`df/dt`, or any
/// approximation of it) and the inverse of `I/(GAMMA h) - W` for any `W` near the Jacobian.
/// Three right-hand side calls. Always inlined into the landing step, as DOPRI5's trial into its
/// step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn trial<Sys: OdeSystem<N>, const N: usize>(
    sys: &Sys,
    t: f64,
    x: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    w_t: &SVector<f64, N>,
    lu: &Solver<N>,
    h: f64,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> Trial<N> {
    let piece = sys.piece(t, x);
    let hi = 1.0 / h;
    let u1 = lu.solve(&(f0 + w_t * (h * G[0])));
    let (t2, t3, t1) = (t + K.time[1] * h, t + K.time[2] * h, t + h);
    let x2 = x + u1 * A[1][0];
    let f2 = sys.rhs(t2, &x2);
    let u2 = lu.solve(&(f2 + w_t * (h * G[1]) + u1 * (C[1][0] * hi)));
    let x3 = x + u1 * A[2][0] + u2 * A[2][1];
    let f3 = sys.rhs(t3, &x3);
    let u3 = lu.solve(&(f3 + w_t * (h * G[2]) + (u1 * C[2][0] + u2 * C[2][1]) * hi));
    let x4 = x + u1 * A[3][0] + u2 * A[3][1] + u3 * A[3][2];
    let f4 = sys.rhs(t1, &x4);
    let u4 = lu.solve(&(f4 + w_t * (h * G[3]) + (u1 * C[3][0] + u2 * C[3][1] + u3 * C[3][2]) * hi));
    let x1 = x4 + u4;
    let smooth = sys.piece(t2, &x2) == piece
        && sys.piece(t3, &x3) == piece
        && sys.piece(t1, &x4) == piece
        && sys.piece(t1, &x1) == piece;
    let w = weights(x, &x1, rtol, atol);
    let err = if finite(&x1) {
        let e = u1 * E[0] + u2 * E[1] + u3 * E[2] + u4 * E[3];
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

    /// One step with `W = J + dj` and `w_t = f_t + dt`: the exact Jacobian for `dj = dt = 0`.
    fn step<Sys: OdeSystem<N>, const N: usize>(
        sys: &Sys,
        t: f64,
        x: &SVector<f64, N>,
        h: f64,
        dj: f64,
        dt: f64,
    ) -> (SVector<f64, N>, f64) {
        let f0 = sys.rhs(t, x);
        let w_t = sys.time_derivative(t, x).expect("analytic").add_scalar(dt);
        let w = sys.jacobian(t, x).add_scalar(dj);
        let lu = factor(&w, h, GAMMA, Sys::UNIT_ROWS).expect("regular");
        let atol = SVector::<f64, N>::repeat(1.0);
        let tr = trial(sys, t, x, &f0, &w_t, &lu, h, 0.0, &atol);
        // With rtol 0 and atol 1 the error norm is the RMS of the estimate.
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

    /// Order 3 with the exact Jacobian and with wrong ones for `J` and `f_t` (the W-method
    /// property): the local error of one step falls as `h^4` (16x per halving), the embedded
    /// estimate as `h^3` (8x).
    /// A wrong coefficient, or one that holds only for the exact Jacobian, leaves an error of
    /// order `h^2` or `h^3` with the perturbed matrix.
    #[test]
    fn local_error_and_estimate_have_order_three_with_any_matrix() {
        let x0 = SVector::<f64, 1>::new(1.0);
        for (dj, dt) in [(0.0, 0.0), (1.5, 0.0), (-0.7, 0.4), (3.0, -2.0)] {
            let errs: Vec<(f64, f64)> = [0.05, 0.025, 0.0125, 0.00625]
                .iter()
                .map(|&h| {
                    let (x1, est) = step(&Riccati, 0.0, &x0, h, dj, dt);
                    ((x1[0] - reference(h)).abs(), est)
                })
                .collect();
            for w in errs.windows(2) {
                let (local, estimate) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
                assert!(local > 13.0, "W = J + {dj}: local error ratio {local}");
                assert!(
                    (6.5..10.0).contains(&estimate),
                    "W = J + {dj}: estimate ratio {estimate}"
                );
            }
        }
        assert!((ERR_EXPO - 1.0 / 3.0).abs() < 1e-15);
    }

    /// The derived coefficients reproduce the published tableau: `Gamma^-1` times `Gamma` is
    /// the identity, and the stage points of the `k` form (`alpha`) equal those of the `U` form.
    #[test]
    fn derived_coefficients_match_the_tableau() {
        let inv = gamma_inverse();
        for i in 0..S {
            for j in 0..S {
                let p: f64 = (0..S).map(|k| GAMMA_M[i][k] * inv[k][j]).sum();
                assert!(
                    (p - f64::from(u8::from(i == j))).abs() < 1e-14,
                    "{i} {j}: {p}"
                );
                // A Gamma = alpha.
                let a: f64 = (0..S).map(|k| A[i][k] * GAMMA_M[k][j]).sum();
                assert!((a - ALPHA[i][j]).abs() < 1e-14, "{i} {j}: {a}");
            }
        }
        // Consistency of both solutions: sum b = sum b_hat = 1.
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert!((B_HAT.iter().sum::<f64>() - 1.0).abs() < 1e-14);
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
        let (x1, _) = step(&sys, 0.0, &SVector::<f64, 1>::new(2.0), h, 0.0, 0.0);
        let (smooth, _) = step(&sys, 0.0, &SVector::<f64, 1>::new(1.0), h, 0.0, 0.0);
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
