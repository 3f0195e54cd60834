//! Dormand-Prince 5(4) (Hairer, Norsett, Wanner: Solving ODE I, Sect. II.5 and code DOPRI5):
//! seven stages with the last one at the new point (FSAL), a 4th-order error estimate, the
//! 4th-order continuous extension, and Hairer's stiffness indicator `h |lambda|`.
//!
//! The error estimate of the pair assumes a smooth right-hand side. Across a kink (LuGre's `|v|`
//! at a velocity reversal) it can be 50 times too small, and the step is accepted with an error far
//! above the tolerance. So a trial whose stages see more than one smooth piece of `f`
//! ([`OdeSystem::piece`]) also measures the defect of the continuous extension at mid-step,
//! `h (u'(t + h/2) - f(t + h/2, u(t + h/2)))`, one more right-hand side call. On smooth
//! solutions it is of the same order `h^5` as the pair's estimate and about as large (so smooth
//! steps skip it); at a kink it is much larger. Such a step is judged by the larger of the two
//! (the defect divided by [`DEFECT_WEIGHT`]), which also certifies the values served from its
//! dense output.

use nalgebra::SVector;

use super::{finite, weights, wms};
use crate::ode::OdeSystem;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The defect of the dense output counts as an error estimate divided by this weight.
pub(super) const DEFECT_WEIGHT: f64 = 2.0;

/// The local error per step is held to this fraction of the user's tolerance: on long, lightly
/// damped oscillations (System beta at the defaults) the global error grows to some 20 to 30
/// local errors, and the tolerance is meant for the global error.
pub(super) const LOCAL_TOL_FRACTION: f64 = 1.0 / 5.0;

/// One trial step with the continuous extension over it.
pub(super) struct Trial<const N: usize> {
    pub x1: SVector<f64, N>,
    /// `f(t + h, x1)`, the first stage of the next step.
    pub k7: SVector<f64, N>,
    /// Dense output coefficients, see [`eval`].
    pub dense: [SVector<f64, N>; 5],
    /// Square of the weighted RMS error estimate (the larger of the pair's and the weighted
    /// defect); accept when `<= 1`. Not finite if a stage was not. Squared: the step size
    /// controller takes its logarithm, and a square root would only lengthen the critical path.
    pub err_sq: f64,
    /// Right-hand side calls made: 6, or 7 with the mid-step defect.
    pub rhs_calls: u64,
    /// Whether `h |lambda| > h_lambda_max` for the estimate `|lambda| = ||k7 - k6|| / ||x1 - x6||`
    /// (only when asked for); DOPRI5's stability boundary is about 3.3 on the negative real axis.
    pub stiff: bool,
    /// Whether every stage lay in the smooth piece of the start point (no kink crossed).
    pub smooth: bool,
}

/// A trial step of size `h` from `(t, x)` with `k1 = f(t, x)`. Six right-hand side calls, seven
/// when the stages cross a kink. Always inlined: in the step, the stages and the controller that
/// follows share registers. Rodas5P's trial stays out of line: inlined too, it slowed the
/// plant-only masters.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn trial<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    rtol: f64,
    atol: &SVector<f64, N>,
    h_lambda_max: Option<f64>,
) -> Trial<N> {
    let piece = sys.piece(t, x);
    let mut smooth = true;
    let mut stage = |tc: f64, y: SVector<f64, N>| {
        smooth &= sys.piece(tc, &y) == piece;
        sys.rhs(tc, &y)
    };
    // Each stage adds the newest slope last, scaled by a coefficient times `h`: the sum of the
    // older ones is ready while the previous right-hand side still runs, so only one multiply
    // and one add separate two calls on the step's critical path.
    let k2 = stage(t + C2 * h, x + k1 * (h * A21));
    let k3 = stage(t + C3 * h, (x + k1 * (h * A31)) + k2 * (h * A32));
    let s4 = x + (k1 * A41 + k2 * A42) * h;
    let k4 = stage(t + C4 * h, s4 + k3 * (h * A43));
    let s5 = x + (k1 * A51 + k2 * A52 + k3 * A53) * h;
    let k5 = stage(t + C5 * h, s5 + k4 * (h * A54));
    let s6 = x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64) * h;
    let x6 = s6 + k5 * (h * A65);
    let k6 = stage(t + h, x6);
    let s7 = x + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75) * h;
    let x1 = s7 + k6 * (h * A76);
    let k7 = stage(t + h, x1);
    let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    let w = weights(x, &x1, rtol, atol);
    // Continuous extension (Hairer's CONTD5).
    let c1 = x1 - x;
    let c2 = k1 * h - c1;
    let c3 = c1 - k7 * h - c2;
    let c4 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
    let dense = [*x, c1, c2, c3, c4];
    let mut rhs_calls = 6;
    let mut ok = finite(&x1) && finite(&k7);
    let mut err_sq = wms(&e, &w);
    if !smooth {
        // At s = 1/2: u = c0 + (c1 + p/2)/2 with p = c2 + (c3 + c4/2)/2, and h u' = c1 + c3/4.
        let p = c2 + (c3 + c4 * 0.5) * 0.5;
        let u_mid = x + (c1 + p * 0.5) * 0.5;
        let f_mid = sys.rhs(t + 0.5 * h, &u_mid);
        rhs_calls += 1;
        let defect = f_mid * h - (c1 + c3 * 0.25);
        ok &= finite(&f_mid);
        err_sq = err_sq.max(wms(&defect, &w) / (DEFECT_WEIGHT * DEFECT_WEIGHT));
    }
    if !ok {
        err_sq = f64::NAN;
    }
    // Compared squared, without a division or a root.
    let stiff =
        h_lambda_max.is_some_and(|m| (h * h) * wms(&(k7 - k6), &w) > (m * m) * wms(&(x1 - x6), &w));
    Trial {
        x1,
        k7,
        dense,
        err_sq,
        rhs_calls,
        stiff,
        smooth,
    }
}

/// The continuous extension over a step from `t0`:
/// `x(t0 + s h) = c0 + s (c1 + (1-s) (c2 + s (c3 + (1-s) c4)))`.
#[inline]
pub(super) fn eval<const N: usize>(c: &[SVector<f64, N>; 5], s: f64) -> SVector<f64, N> {
    let s1 = 1.0 - s;
    c[0] + (c[1] + (c[2] + (c[3] + c[4] * s1) * s) * s1) * s
}
