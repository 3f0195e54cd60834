//! RODAS4 (Hairer, Wanner: Solving ODE II, Sect. IV.7, code RODAS with METH = 1): a six-stage
//! Rosenbrock method of order 4 with an embedded order-3 solution, L-stable and stiffly accurate,
//! with a 3rd-order dense output. One LU of `I/(gamma h) - J` per step, no Newton iteration: the
//! right choice for a handful of states. Written in the `U_i` variables of Hairer's code:
//! `(I/(gamma h) - J) U_i = f(t + c_i h, x + sum a_ij U_j) + sum c_ij U_j / h + d_i h f_t`.
//!
//! The embedded estimate assumes a smooth `f` and controls the end point only; across a kink
//! (LuGre's `|v|` at `v = 0`) both it and the dense output between the end points can be off by
//! far more than the tolerance. So a trial whose stages see more than one smooth piece of `f`
//! ([`OdeSystem::piece`]) also measures the mid-step defect of the dense output,
//! `h (u' - f(t + h/2, u))`, filtered by `(I - gamma h J)^-1` (Shampine's filter: on stiff
//! components the raw defect is the interpolation error times `h lambda`; filtered it is about
//! the error itself), and the step is judged by the larger of the two estimates.

use nalgebra::{SMatrix, SVector};

use super::{err_norm, finite, weights};
use crate::ode::OdeSystem;

const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.362_000_000_000_002_3e-1;
const A21: f64 = 0.1544e1;
const A31: f64 = 0.946_678_528_081_582_6;
const A32: f64 = 0.255_701_169_898_328_4;
const A41: f64 = 0.331_482_518_706_852_1e1;
const A42: f64 = 0.289_612_401_597_220_1e1;
const A43: f64 = 0.998_641_913_997_781_7;
const A51: f64 = 0.122_122_450_922_664_1e1;
const A52: f64 = 0.601_913_448_128_862_9e1;
const A53: f64 = 0.125_370_833_293_208_7e2;
const A54: f64 = -0.687_886_036_105_895;
const C21: f64 = -0.56688e1;
const C31: f64 = -0.243_009_335_683_387_5e1;
const C32: f64 = -0.206_359_915_709_191_5;
const C41: f64 = -0.107_352_905_815_137_5;
const C42: f64 = -0.959_456_225_102_335_5e1;
const C43: f64 = -0.204_702_861_480_961_6e2;
const C51: f64 = 0.749_644_331_396_764_7e1;
const C52: f64 = -0.102_468_043_146_435_2e2;
const C53: f64 = -0.339_999_035_281_990_5e2;
const C54: f64 = 0.117_089_089_320_616e2;
const C61: f64 = 0.808_324_679_592_152_2e1;
const C62: f64 = -0.798_113_298_806_489_3e1;
const C63: f64 = -0.315_215_943_287_437_1e2;
const C64: f64 = 0.163_193_054_312_313_6e2;
const C65: f64 = -0.605_881_823_883_405_4e1;
const DD21: f64 = 0.101_262_350_834_458_6e2;
const DD22: f64 = -0.748_799_587_761_016_7e1;
const DD23: f64 = -0.348_009_186_155_574_7e2;
const DD24: f64 = -0.799_277_170_756_882_3e1;
const DD25: f64 = 0.102_513_772_329_566_2e1;
const DD31: f64 = -0.676_280_339_280_125_3;
const DD32: f64 = 0.608_771_465_168_001_5e1;
const DD33: f64 = 0.164_308_432_089_247_8e2;
const DD34: f64 = 0.247_672_251_141_838_6e2;
const DD35: f64 = -0.659_438_912_571_687_2e1;

/// The inverse of the iteration matrix `I/(gamma h) - J`. Each step solves with it up to seven
/// times; for a handful of states a product with the explicit inverse (independent dot
/// products) is several times faster than two triangular solves (a chain of dependent
/// operations), and as accurate for these well-conditioned matrices (the diagonal dominates as
/// `h` shrinks).
#[derive(Clone, Copy)]
pub(super) struct Solver<const N: usize> {
    inv: SMatrix<f64, N, N>,
}

impl<const N: usize> Solver<N> {
    #[inline]
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        self.inv * b
    }
}

/// `I/(gamma h) - J`, inverted; `None` if singular or not finite.
///
/// In-place Gauss-Jordan elimination with partial pivoting (`N^3` multiply-adds), which runs
/// once per step: about half the time of an LU followed by `N` solves for the columns of the
/// inverse (6 x 6: 220 ns against 460 ns). Row swaps turn into column swaps of the result,
/// undone at the end.
pub(super) fn factor<const N: usize>(jac: &SMatrix<f64, N, N>, h: f64) -> Option<Solver<N>> {
    let d = 1.0 / (GAMMA * h);
    let mut a = [[0.0; N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i == j {
                d - jac[(i, j)]
            } else {
                -jac[(i, j)]
            };
        }
    }
    let mut swaps = [0usize; N];
    for k in 0..N {
        let mut p = k;
        let mut best = a[k][k].abs();
        for (i, row) in a.iter().enumerate().skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        a.swap(p, k);
        swaps[k] = p;
        // The single elements of a row (its pivot column) are written after the row's vector
        // update, not before: a scalar store followed by a vector load of the same row stalls
        // store forwarding. `pr[k]` is not used by the update (`row[k]` is overwritten).
        let inv = 1.0 / a[k][k];
        let mut pr = a[k];
        for v in pr.iter_mut() {
            *v *= inv;
        }
        for (i, row) in a.iter_mut().enumerate() {
            if i != k {
                let f = row[k];
                for (v, p) in row.iter_mut().zip(pr.iter()) {
                    *v -= f * p;
                }
                row[k] = -f * inv;
            }
        }
        a[k] = pr;
        a[k][k] = inv;
    }
    for k in (0..N).rev() {
        let p = swaps[k];
        if p != k {
            for row in a.iter_mut() {
                row.swap(k, p);
            }
        }
    }
    let inv = SMatrix::<f64, N, N>::from_fn(|i, j| a[i][j]);
    if super::finite_m(&inv) {
        Some(Solver { inv })
    } else {
        None
    }
}

/// The filtered defect counts as an error estimate divided by this weight.
pub(super) const DEFECT_WEIGHT: f64 = 2.0;

/// The local error per step is held to this fraction of the user's tolerance: on long, lightly
/// damped oscillations (System beta at the defaults) the global error grows to some 20 to 30
/// local errors, and the tolerance is meant for the global error.
pub(super) const LOCAL_TOL_FRACTION: f64 = 1.0 / 5.0;

pub(super) struct Trial<const N: usize> {
    pub x1: SVector<f64, N>,
    /// Dense output coefficients, see [`eval`].
    pub dense: [SVector<f64, N>; 5],
    /// Weighted RMS of the difference between the order-4 and order-3 solutions, or of the
    /// weighted filtered defect if larger.
    pub err: f64,
    /// Right-hand side calls made: 5, or 6 with the mid-step defect.
    pub rhs_calls: u64,
    /// Whether every stage lay in the smooth piece of the start point (no kink crossed).
    pub smooth: bool,
}

/// A trial step of size `h` from `(t, x)`, given `f0 = f(t, x)`, `f_t = df/dt (t, x)` and the
/// factored iteration matrix for this `h`. Five right-hand side calls, six when the stages
/// cross a kink.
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
    let mut smooth = true;
    let mut stage = |tc: f64, y: &SVector<f64, N>| {
        smooth &= sys.piece(tc, y) == piece;
        sys.rhs(tc, y)
    };
    let hi = 1.0 / h;
    let u1 = lu.solve(&(f0 + f_t * (h * D1)));
    let f = stage(t + C2 * h, &(x + u1 * A21));
    let u2 = lu.solve(&(f + f_t * (h * D2) + u1 * (C21 * hi)));
    let f = stage(t + C3 * h, &(x + u1 * A31 + u2 * A32));
    let u3 = lu.solve(&(f + f_t * (h * D3) + (u1 * C31 + u2 * C32) * hi));
    let f = stage(t + C4 * h, &(x + u1 * A41 + u2 * A42 + u3 * A43));
    let u4 = lu.solve(&(f + f_t * (h * D4) + (u1 * C41 + u2 * C42 + u3 * C43) * hi));
    let x5 = x + u1 * A51 + u2 * A52 + u3 * A53 + u4 * A54;
    let f = stage(t + h, &x5);
    let u5 = lu.solve(&(f + (u1 * C51 + u2 * C52 + u3 * C53 + u4 * C54) * hi));
    let x6 = x5 + u5;
    let f = stage(t + h, &x6);
    let e = lu.solve(&(f + (u1 * C61 + u2 * C62 + u3 * C63 + u4 * C64 + u5 * C65) * hi));
    let x1 = x6 + e;
    smooth &= sys.piece(t + h, &x1) == piece;
    let c2 = u1 * DD21 + u2 * DD22 + u3 * DD23 + u4 * DD24 + u5 * DD25;
    let c3 = u1 * DD31 + u2 * DD32 + u3 * DD33 + u4 * DD34 + u5 * DD35;
    let w = weights(x, &x1, rtol, atol);
    let mut ok = finite(&x1);
    let mut err = err_norm(&e, &w);
    let mut rhs_calls = 5;
    if !smooth {
        // At s = 1/2: u = (c0 + c1 + (c2 + c3/2)/2) / 2 and h u' = c1 - c0 + c3/4.
        let u_mid = (x + x1 + (c2 + c3 * 0.5) * 0.5) * 0.5;
        let f_mid = sys.rhs(t + 0.5 * h, &u_mid);
        rhs_calls += 1;
        let defect = f_mid * h - (x1 - x + c3 * 0.25);
        let filtered = lu.solve(&defect) * (hi / GAMMA);
        ok &= finite(&filtered);
        err = err.max(err_norm(&filtered, &w) / DEFECT_WEIGHT);
    }
    if !ok {
        err = f64::NAN;
    }
    Trial {
        x1,
        dense: [*x, x1, c2, c3, SVector::zeros()],
        err,
        rhs_calls,
        smooth,
    }
}

/// Dense output over a step from `t0`: `x(t0 + s h) = c0 (1-s) + s (c1 + (1-s) (c2 + s c3))`;
/// `c4` is unused.
#[inline]
pub(super) fn eval<const N: usize>(c: &[SVector<f64, N>; 5], s: f64) -> SVector<f64, N> {
    let s1 = 1.0 - s;
    c[0] * s1 + (c[1] + (c[2] + c[3] * s) * s1) * s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M * inv(M) = I` for `M = I/(gamma h) - J`, including pivots that must be swapped.
    fn check<const N: usize>(jac: SMatrix<f64, N, N>, h: f64) {
        let mut m = -jac;
        for i in 0..N {
            m[(i, i)] += 1.0 / (GAMMA * h);
        }
        let inv = factor(&jac, h).expect("regular").inv;
        let err = (m * inv - SMatrix::<f64, N, N>::identity()).abs().max();
        assert!(err < 1e-12, "{err:e}");
    }

    #[test]
    fn inverse_of_the_iteration_matrix() {
        let h = 0.25;
        // 1/(gamma h) = 16 on the diagonal: J[0][0] = 16 leaves a zero pivot, J[1][1] = 16 too.
        #[rustfmt::skip]
        let j = SMatrix::<f64, 4, 4>::from_row_slice(&[
            16.0, 3.0, -1.0, 0.5,
            2.0, 16.0, 4.0, -2.0,
            -7.0, 1.0, 2.0, 9.0,
            0.1, -5.0, 3.0, 1.0,
        ]);
        check(j, h);
        let j6 = SMatrix::<f64, 6, 6>::from_fn(|i, k| {
            ((i * 7 + k * 3) % 11) as f64 - 5.0 + if i == k { 16.0 } else { 0.0 }
        });
        check(j6, h);
        check(SMatrix::<f64, 1, 1>::new(-3.0), 1e-3);
    }

    #[test]
    fn singular_or_non_finite_iteration_matrix_is_refused() {
        // J = I/(gamma h): the iteration matrix is zero.
        let j = SMatrix::<f64, 2, 2>::identity() * 16.0;
        assert!(factor(&j, 0.25).is_none());
        let mut j = SMatrix::<f64, 2, 2>::zeros();
        j[(0, 1)] = f64::NAN;
        assert!(factor(&j, 0.25).is_none());
    }
}
