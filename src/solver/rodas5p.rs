//! Rodas5P (Steinebach 2023, "Construction of Rosenbrock-Wanner method Rodas5P and numerical
//! benchmarks within the Julia Differential Equations package", BIT Numer. Math. 63:27): an
//! eight-stage Rosenbrock method of order 5 with an embedded order-4 solution, L-stable and
//! stiffly accurate, with a 4th-order dense output. One inverse of `I/(gamma h) - J` per step,
//! no Newton iteration: the right choice for a handful of states. Written in the `U_i`
//! variables of Hairer's RODAS code (Solving ODE II, Sect. IV.7):
//! `(I/(gamma h) - J) U_i = f(t + c_i h, x + sum a_ij U_j) + sum c_ij U_j / h + d_i h f_t`,
//! the last increment `U_8` being the difference of the order-5 and order-4 solutions.
//!
//! The embedded estimate assumes a smooth `f` and controls the end point only; across a kink
//! (LuGre's `|v|` at `v = 0`) both it and the dense output between the end points can be off by
//! far more than the tolerance. So a trial whose stages see more than one smooth piece of `f`
//! ([`OdeSystem::piece`]) also measures the mid-step defect of the dense output,
//! `h (u' - f(t + h/2, u))`, filtered by `(I - gamma h J)^-1` (Shampine's filter: on stiff
//! components the raw defect is the interpolation error times `h lambda`; filtered it is about
//! the error itself), and the step is judged by the larger of the two estimates.

use nalgebra::SVector;

use super::iteration::Solver;
use super::{err_norm, finite, weights};
use crate::ode::OdeSystem;

/// The error estimate `U_8` is of order `h^5`: the step size controller's exponent.
pub(super) const ERR_EXPO: f64 = 0.2;
pub(super) const GAMMA: f64 = 0.211_937_563_194_290_14;
const C2: f64 = 0.635_812_689_582_870_4;
const C3: f64 = 0.409_579_839_339_753_5;
const C4: f64 = 0.976_930_672_506_071_6;
const C5: f64 = 0.428_840_360_955_866_4;
const D1: f64 = 0.211_937_563_194_290_14;
const D2: f64 = -0.423_875_126_388_580_27;
const D3: f64 = -0.338_462_712_623_592_4;
const D4: f64 = 1.804_645_287_288_273_4;
const D5: f64 = 2.325_825_639_765_069;
const A21: f64 = 3.0;
const A31: f64 = 2.849_394_379_747_939;
const A32: f64 = 0.458_422_422_044_639_23;
const A41: f64 = -6.954_028_509_809_101;
const A42: f64 = 2.489_845_061_869_568;
const A43: f64 = -10.358_996_098_473_584;
const A51: f64 = 2.802_998_627_562_896_4;
const A52: f64 = 0.507_246_473_622_820_6;
const A53: f64 = -0.398_831_254_177_052_4;
const A54: f64 = -0.047_211_872_304_046_41;
const A61: f64 = -7.502_846_399_306_121;
const A62: f64 = 2.561_846_144_803_919;
const A63: f64 = -11.627_539_656_261_098;
const A64: f64 = -0.182_687_676_599_422_56;
const A65: f64 = 0.030_198_172_008_377_946;
const C21: f64 = -14.155_112_264_123_755;
const C31: f64 = -17.972_960_358_859_52;
const C32: f64 = -2.859_693_295_451_294;
const C41: f64 = 147.121_502_757_117_16;
const C42: f64 = -1.412_214_027_182_13;
const C43: f64 = 71.689_402_513_023_58;
const C51: f64 = 165.435_170_248_716_76;
const C52: f64 = -0.459_282_345_649_112_6;
const C53: f64 = 42.909_383_369_586_03;
const C54: f64 = -5.961_986_721_573_306;
const C61: f64 = 24.854_864_614_690_072;
const C62: f64 = -3.000_922_700_283_218_6;
const C63: f64 = 47.493_111_002_076_8;
const C64: f64 = 5.581_419_782_155_812_5;
const C65: f64 = -0.661_069_182_524_947_1;
const C71: f64 = 30.912_732_140_285_99;
const C72: f64 = -3.120_824_334_993_797_4;
const C73: f64 = 77.799_546_460_708_92;
const C74: f64 = 34.286_460_282_947_83;
const C75: f64 = -19.097_331_116_725_623;
const C76: f64 = -28.087_943_162_872_662;
const C81: f64 = 37.802_771_233_905_63;
const C82: f64 = -3.257_196_902_907_227_6;
const C83: f64 = 112.269_188_494_963_27;
const C84: f64 = 66.934_723_124_404_7;
const C85: f64 = -40.066_189_370_910_02;
const C86: f64 = -54.667_802_628_779_68;
const C87: f64 = -9.488_616_523_096_27;
// Dense output: c_{k+2} = sum_i H[k][i] U_i.
const H: [[f64; 8]; 3] = [
    [
        25.948_786_856_663_858,
        -2.557_972_484_584_623_5,
        10.433_815_404_888_879,
        -2.367_925_102_268_520_4,
        0.524_948_541_321_073,
        1.124_108_831_045_040_4,
        0.427_287_619_443_187_4,
        -0.172_022_210_701_554_93,
    ],
    [
        -9.915_688_506_951_71,
        -0.968_994_459_411_515_4,
        3.043_803_724_297_845_3,
        -24.495_224_566_215_796,
        20.176_138_334_709_044,
        15.980_663_614_246_51,
        -6.789_040_303_419_874,
        -6.710_236_069_923_372,
    ],
    [
        11.419_903_575_922_262,
        2.887_964_514_613_699_4,
        72.921_379_959_960_29,
        80.125_118_346_226_43,
        -52.072_871_366_152_654,
        -59.789_936_252_667_29,
        -0.155_826_842_827_519_13,
        4.883_087_185_713_722,
    ],
];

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
    /// Weighted RMS of the difference between the order-5 and order-4 solutions, or of the
    /// weighted filtered defect if larger.
    pub err: f64,
    /// Right-hand side calls made: 7, or 8 with the mid-step defect.
    pub rhs_calls: u64,
    /// Whether every stage lay in the smooth piece of the start point (no kink crossed).
    pub smooth: bool,
}

/// A trial step of size `h` from `(t, x)`, given `f0 = f(t, x)`, `f_t = df/dt (t, x)` and the
/// factored iteration matrix for this `h`. Seven right-hand side calls, eight when the stages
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
    let f = stage(t + C5 * h, &(x + u1 * A51 + u2 * A52 + u3 * A53 + u4 * A54));
    let u5 = lu.solve(&(f + f_t * (h * D5) + (u1 * C51 + u2 * C52 + u3 * C53 + u4 * C54) * hi));
    let x6 = x + u1 * A61 + u2 * A62 + u3 * A63 + u4 * A64 + u5 * A65;
    let f = stage(t + h, &x6);
    let u6 = lu.solve(&(f + (u1 * C61 + u2 * C62 + u3 * C63 + u4 * C64 + u5 * C65) * hi));
    let x7 = x6 + u6;
    let f = stage(t + h, &x7);
    let u7 =
        lu.solve(&(f + (u1 * C71 + u2 * C72 + u3 * C73 + u4 * C74 + u5 * C75 + u6 * C76) * hi));
    let x8 = x7 + u7;
    let f = stage(t + h, &x8);
    let e = lu.solve(
        &(f + (u1 * C81 + u2 * C82 + u3 * C83 + u4 * C84 + u5 * C85 + u6 * C86 + u7 * C87) * hi),
    );
    let x1 = x8 + e;
    smooth &= sys.piece(t + h, &x1) == piece;
    let us = [u1, u2, u3, u4, u5, u6, u7, e];
    let d = |k: usize| {
        us.iter()
            .zip(H[k].iter())
            .fold(SVector::<f64, N>::zeros(), |acc, (u, c)| acc + u * *c)
    };
    let dense = [*x, x1, d(0), d(1), d(2)];
    let w = weights(x, &x1, rtol, atol);
    let mut ok = finite(&x1);
    let mut err = err_norm(&e, &w);
    let mut rhs_calls = 7;
    if !smooth {
        let u_mid = eval(&dense, 0.5);
        let f_mid = sys.rhs(t + 0.5 * h, &u_mid);
        rhs_calls += 1;
        let defect = f_mid * h - slope(&dense, 0.5);
        let filtered = lu.solve(&defect) * (hi / GAMMA);
        ok &= finite(&filtered);
        err = err.max(err_norm(&filtered, &w) / DEFECT_WEIGHT);
    }
    if !ok {
        err = f64::NAN;
    }
    Trial {
        x1,
        dense,
        err,
        rhs_calls,
        smooth,
    }
}

/// Dense output over a step from `t0`:
/// `x(t0 + s h) = c0 (1-s) + s (c1 + (1-s) (c2 + s (c3 + s c4)))`.
#[inline]
pub(super) fn eval<const N: usize>(c: &[SVector<f64, N>; 5], s: f64) -> SVector<f64, N> {
    let s1 = 1.0 - s;
    c[0] * s1 + (c[1] + (c[2] + (c[3] + c[4] * s) * s) * s1) * s
}

/// `h dx/dt` of the dense output at `s`.
fn slope<const N: usize>(c: &[SVector<f64, N>; 5], s: f64) -> SVector<f64, N> {
    let q = c[2] + (c[3] + c[4] * s) * s;
    let dq = c[3] + c[4] * (2.0 * s);
    c[1] - c[0] + q * (1.0 - 2.0 * s) + dq * (s * (1.0 - s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mid-step defect's `h u'` is the derivative of the dense output (central differences).
    #[test]
    fn slope_is_the_derivative_of_the_dense_output() {
        let c: [SVector<f64, 2>; 5] = std::array::from_fn(|k| {
            SVector::<f64, 2>::new(0.3 + k as f64 * 1.7, -2.0 + (k * k) as f64 * 0.45)
        });
        for s in [0.0, 0.25, 0.5, 0.8, 1.0] {
            let d = 1e-5;
            let fd = (eval(&c, s + d) - eval(&c, s - d)) / (2.0 * d);
            let err = (slope(&c, s) - fd).amax();
            assert!(err < 1e-8, "s = {s}: {err:e}");
        }
        // Ends: the dense output interpolates the step's two points.
        assert_eq!(eval(&c, 0.0), c[0]);
        assert!((eval(&c, 1.0) - c[1]).amax() < 1e-15);
    }
}
