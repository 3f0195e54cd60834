//! The LuGre friction model (Modeling section) and its partial derivatives.
//!
//! `z' = v - a_z(v) z` (docs/MODEL.md Eq. (1); the paper's Eq. (8) drops the factor `z`,
//! correction 1),
//! `a_z(v) = |v| / g(v)`, `g(v) = (f_C + (f_S - f_C) exp(-(v/v_s)^2)) / sigma_0`,
//! `f_f = sigma_0 z + sigma_1 z' + sigma_2 v`.

use super::params::Params;
use crate::math;

/// The six friction parameters, copied out of [`Params`] so the hot path reads a small struct,
/// with `1/v_s`. Built only from [`Params`], so the reciprocal always matches `v_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LuGre {
    f_s: f64,
    f_c: f64,
    v_s: f64,
    sigma_0: f64,
    sigma_1: f64,
    sigma_2: f64,
    /// `1/v_s`, worked out with the parameters rather than in every evaluation.
    inv_v_s: f64,
}

/// Friction force and bristle rate at one `(v, z)`, with the partial derivatives that the
/// Jacobian needs. Computed together because they share `g(v)` and the exponential.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionEval {
    /// `z'`.
    pub z_dot: f64,
    /// `f_f`, the friction force resisting the motion of the sliding body.
    pub force: f64,
    /// `d z' / d v = 1 - z da_z/dv`.
    pub dzdot_dv: f64,
    /// `d z' / d z = -a_z(v)`.
    pub dzdot_dz: f64,
    /// `d f_f / d v = sigma_1 dz'/dv + sigma_2`.
    pub dforce_dv: f64,
    /// `d f_f / d z = sigma_0 - sigma_1 a_z(v)`.
    pub dforce_dz: f64,
}

impl From<&Params> for LuGre {
    fn from(p: &Params) -> Self {
        Self {
            f_s: p.f_s,
            f_c: p.f_c,
            v_s: p.v_s,
            sigma_0: p.sigma_0,
            sigma_1: p.sigma_1,
            sigma_2: p.sigma_2,
            inv_v_s: 1.0 / p.v_s,
        }
    }
}

impl LuGre {
    /// `v / v_s` as `v (1/v_s)`: a multiplication on the right-hand side's critical path (before
    /// the exponential) instead of a division. A subnormal `v_s` has no finite reciprocal and
    /// divides.
    #[inline]
    fn ratio(&self, v: f64) -> f64 {
        if self.inv_v_s.is_finite() {
            v * self.inv_v_s
        } else {
            v / self.v_s
        }
    }

    /// `exp(-(v/v_s)^2)`, the Stribeck shape.
    #[inline]
    fn stribeck(&self, v: f64) -> f64 {
        let r = self.ratio(v);
        math::exp(-r * r)
    }

    /// `g(v)`: the steady bristle deflection at speed `|v|` (always > 0).
    #[inline]
    pub fn g(&self, v: f64) -> f64 {
        (self.f_c + (self.f_s - self.f_c) * self.stribeck(v)) / self.sigma_0
    }

    /// `a_z(v) = |v| / g(v)`.
    #[inline]
    pub fn a_z(&self, v: f64) -> f64 {
        v.abs() / self.g(v)
    }

    /// `h(v) = v / a_z(v) = sgn(v) g(v)`: the bristle deflection at the slipping equilibrium.
    #[inline]
    pub fn h(&self, v: f64) -> f64 {
        sgn(v) * self.g(v)
    }

    /// `d a_z / d v = sgn(v) [g v_s^2 + 2 v^2 (g - f_C/sigma_0)] / (g^2 v_s^2)`.
    /// At `v = 0` the one-sided slopes are `+-1/g`; `sgn(0) = 0` takes their mean.
    /// Written as `sgn(v)/g (1 + 2 (v/v_s)^2 e (f_S - f_C) / (sigma_0 g))`, with `e` the Stribeck
    /// shape, so that a tiny `v_s` (where `v_s^2` underflows) gives no `0/0`.
    #[inline]
    pub fn da_z_dv(&self, v: f64) -> f64 {
        let (r2e, e) = self.r2_stribeck(v);
        let g = (self.f_c + (self.f_s - self.f_c) * e) / self.sigma_0;
        sgn(v) / g * (1.0 + 2.0 * r2e * (self.f_s - self.f_c) / self.sigma_0 / g)
    }

    /// `((v/v_s)^2 exp(-(v/v_s)^2), exp(-(v/v_s)^2))`. The product tends to 0 as `v/v_s` grows;
    /// taking it as 0 once the exponential underflows keeps `inf * 0` from giving a NaN.
    #[inline]
    fn r2_stribeck(&self, v: f64) -> (f64, f64) {
        let r = self.ratio(v);
        let r2 = r * r;
        let e = math::exp(-r2);
        (if e > 0.0 { r2 * e } else { 0.0 }, e)
    }

    /// `rho_f(v) = 2 - 2 f_C / (f_C + (f_S - f_C) exp(-(v/v_s)^2))`, docs/MODEL.md Eq. (23).
    #[inline]
    pub fn rho_f(&self, v: f64) -> f64 {
        2.0 - 2.0 * self.f_c / (self.f_c + (self.f_s - self.f_c) * self.stribeck(v))
    }

    /// `z' = v - a_z(v) z`.
    #[inline]
    pub fn z_dot(&self, v: f64, z: f64) -> f64 {
        v - self.a_z(v) * z
    }

    /// `f_f = sigma_0 z + sigma_1 z' + sigma_2 v`.
    #[inline]
    pub fn force(&self, v: f64, z: f64) -> f64 {
        self.sigma_0 * z + self.sigma_1 * self.z_dot(v, z) + self.sigma_2 * v
    }

    /// Everything the right-hand side and the Jacobian need at `(v, z)`, sharing one exponential.
    ///
    /// Arranged for a short dependency chain after the exponential (the right-hand side's
    /// critical path): one division for `1/(sigma_0 g)`, then `z' = v - (|v| sigma_0 z) / (sigma_0 g)`
    /// and `f_f = sigma_0 z + (sigma_1 + sigma_2) v - sigma_1 (|v| sigma_0 z) / (sigma_0 g)`
    /// (that is `sigma_1 z'` expanded), whose other terms are ready before the exponential is.
    #[inline]
    pub fn eval(&self, v: f64, z: f64) -> FrictionEval {
        let (r2e, e) = self.r2_stribeck(v);
        let sigma_0_g = self.f_c + (self.f_s - self.f_c) * e;
        let inv_sigma_0_g = 1.0 / sigma_0_g;
        let g = sigma_0_g / self.sigma_0;
        let s = sgn(v);
        let abs_v_sigma_0 = v.abs() * self.sigma_0;
        let a_z = abs_v_sigma_0 * inv_sigma_0_g;
        let da = s / g * (1.0 + 2.0 * r2e * (self.f_s - self.f_c) * inv_sigma_0_g);
        let pull = abs_v_sigma_0 * z;
        let z_dot = v - pull * inv_sigma_0_g;
        let force = (self.sigma_0 * z + (self.sigma_1 + self.sigma_2) * v)
            - (self.sigma_1 * pull) * inv_sigma_0_g;
        let dzdot_dv = 1.0 - z * da;
        FrictionEval {
            z_dot,
            force,
            dzdot_dv,
            dzdot_dz: -a_z,
            dforce_dv: self.sigma_1 * dzdot_dv + self.sigma_2,
            dforce_dz: self.sigma_0 - self.sigma_1 * a_z,
        }
    }
}

/// `sgn(v)` with `sgn(0) = 0` (unlike `f64::signum`, which gives 1 at +0).
#[inline]
pub fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lugre() -> LuGre {
        LuGre::from(&Params::default())
    }

    #[test]
    fn h_is_the_fixed_point_of_z() {
        let l = lugre();
        for v in [-0.05, -0.01, 1e-5, 0.01, 0.2] {
            assert!(l.z_dot(v, l.h(v)).abs() <= 1e-15 * v.abs().max(1e-300) * 10.0);
        }
    }

    #[test]
    fn eval_matches_the_single_formulas() {
        let l = lugre();
        for (v, z) in [(0.013, 2.1e-6), (-0.004, -1e-6), (0.0, 1e-6)] {
            let e = l.eval(v, z);
            assert!((e.z_dot - l.z_dot(v, z)).abs() <= 1e-12 * (1.0 + v.abs()));
            assert!((e.force - l.force(v, z)).abs() <= 1e-9);
            assert!((e.dzdot_dv - (1.0 - z * l.da_z_dv(v))).abs() <= 1e-9);
        }
    }
}
