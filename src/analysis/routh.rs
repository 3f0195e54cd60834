//! Routh-Hurwitz form of System alpha under PD control (Eq. (32)) and its limit for
//! `sigma_0 -> infinity` (Eq. (33)).

use super::AnalysisError;
use crate::model::{LuGre, Params};

/// Coefficients of the characteristic polynomial `s^3 + b1 s^2 + b2 s + b3` of `A_alpha`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouthCoefficients {
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
}

impl RouthCoefficients {
    /// Routh-Hurwitz for a cubic: `b1 > 0`, `b3 > 0`, `b1 b2 > b3`.
    pub fn stable(&self) -> bool {
        self.b1 > 0.0 && self.b3 > 0.0 && self.b1 * self.b2 > self.b3
    }
}

fn check(p: &Params) -> Result<(), AnalysisError> {
    p.validate().map_err(AnalysisError::Params)?;
    if p.v_r == 0.0 {
        return Err(AnalysisError::NoSlippingEquilibrium { v_r: p.v_r });
    }
    Ok(())
}

/// Eq. (32) at `v = v_r`, for alpha under PD (`k_i` is ignored):
/// `b1 = a_z + (k_d + sigma_2 - sigma_1 rho_f v^2/v_s^2)/m_alpha`,
/// `b2 = (k_p + k_d a_z + sigma_2 a_z - sigma_0 rho_f v^2/v_s^2)/m_alpha`,
/// `b3 = a_z k_p/m_alpha`.
pub fn routh_coefficients(p: &Params) -> Result<RouthCoefficients, AnalysisError> {
    check(p)?;
    let l = LuGre::from(p);
    let v = p.v_r;
    let m = p.m_alpha();
    let a_z = l.a_z(v);
    let w = l.rho_f(v) * v * v / (p.v_s * p.v_s);
    Ok(RouthCoefficients {
        b1: a_z + (p.k_d + p.sigma_2 - p.sigma_1 * w) / m,
        b2: (p.k_p + p.k_d * a_z + p.sigma_2 * a_z - p.sigma_0 * w) / m,
        b3: a_z * p.k_p / m,
    })
}

/// Leading term of `b1 b2 - b3` for `sigma_0 -> infinity` (Eq. (33)); alpha under PD
/// is stable in that limit when it is positive:
/// `a_z^2/m_alpha (k_d + sigma_2 - 2 |v| (f_S - f_C) exp(-(v/v_s)^2) / v_s^2)`.
///
/// The printed Eq. (33) has `a_z^2/m_alpha^2` and no factor 2 in the Stribeck term.
/// Expanding Eq. (32) with `sigma_0 rho_f v^2/v_s^2 = 2 a_z |v| (f_S - f_C) e / v_s^2`
/// gives the form here; the factor 2 moves the stability boundary (default parameters,
/// `sigma_0 = 2.2e9`: `k_d ~ 55.9` instead of `20.9`), which the eigenvalues confirm. The
/// prefactor only scales the value. `k_p` and `sigma_1` drop out, as the paper says.
pub fn extreme_sigma_margin(p: &Params) -> Result<f64, AnalysisError> {
    check(p)?;
    let l = LuGre::from(p);
    let v = p.v_r;
    let a_z = l.a_z(v);
    let stribeck = (-(v / p.v_s).powi(2)).exp();
    let drop = 2.0 * v.abs() * (p.f_s - p.f_c) * stribeck / (p.v_s * p.v_s);
    Ok(a_z * a_z / p.m_alpha() * (p.k_d + p.sigma_2 - drop))
}
