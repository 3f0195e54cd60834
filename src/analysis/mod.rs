//! Linear stability analysis at the slipping equilibrium (Linear Stability Analysis section).
//!
//! The Jacobian is the model's analytic one, evaluated at the equilibrium in absolute
//! coordinates; for a ramp reference it equals the paper's error-coordinate matrices. With
//! `k_i = 0` the integral state is left out (3x3 and 5x5), so its zero eigenvalue does not mark
//! every PD case as marginal (docs/MODEL.md, Linear stability analysis).

use nalgebra::{Complex, DMatrix, SMatrix, SVector};
use std::fmt;

pub mod eigen;
pub mod nondim;
pub mod routh;

pub use eigen::Spectrum;
pub use nondim::{nondimensional_jacobian, omega_n, paper_jacobian};
pub use routh::{extreme_sigma_margin, routh_coefficients, RouthCoefficients};

use crate::model::{Alpha, Beta, LuGre, Options, Params, System};
use crate::ode::OdeSystem;

/// Why no linear analysis exists for a parameter set.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalysisError {
    /// `v_r = 0`: the stage sticks, and the slipping equilibrium does not exist.
    NoSlippingEquilibrium { v_r: f64 },
    /// The PD equilibrium needs `k_p > 0` to balance friction.
    NoEquilibriumWithoutStiffness,
    /// The parameter set is invalid.
    Params(crate::model::ParamError),
    /// The eigenvalue problem could not be solved (non-finite Jacobian, no convergence).
    NumericalFailure { reason: &'static str },
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::NoSlippingEquilibrium { v_r } => write!(
                f,
                "no slipping equilibrium at v_r = {v_r}: the stage sticks (v_r must be non-zero)"
            ),
            AnalysisError::NoEquilibriumWithoutStiffness => write!(
                f,
                "no equilibrium with k_p = 0 and k_i = 0: nothing balances the friction force"
            ),
            AnalysisError::Params(e) => write!(f, "{e}"),
            AnalysisError::NumericalFailure { reason } => {
                write!(f, "linear analysis failed: {reason}")
            }
        }
    }
}

impl std::error::Error for AnalysisError {}

/// Eigenvalues of the linearization at the slipping equilibrium and the Hurwitz verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct Stability {
    pub system: System,
    /// Sorted by real part, descending.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Largest real part.
    pub lambda_max: f64,
    /// All real parts negative.
    pub stable: bool,
}

/// Steady friction force at the slipping equilibrium: `f_f0 = sigma_0 h(v_r) + sigma_2 v_r`.
pub fn steady_friction(p: &Params) -> f64 {
    LuGre::from(p).h(p.v_r) * p.sigma_0 + p.sigma_2 * p.v_r
}

fn check(p: &Params) -> Result<(), AnalysisError> {
    p.validate().map_err(AnalysisError::Params)?;
    if p.v_r == 0.0 {
        return Err(AnalysisError::NoSlippingEquilibrium { v_r: p.v_r });
    }
    if p.k_i == 0.0 && p.k_p == 0.0 {
        return Err(AnalysisError::NoEquilibriumWithoutStiffness);
    }
    Ok(())
}

/// Alpha's slipping equilibrium at `t = 0` in absolute coordinates `[q_t, v_t, z, e_int]`
/// (PD: `e = -f_f0/k_p`, `e_int = 0` and left out; PID: `e = 0`, `k_i e_int = -f_f0`).
pub fn alpha_equilibrium(p: &Params) -> Result<SVector<f64, 4>, AnalysisError> {
    check(p)?;
    let f0 = steady_friction(p);
    let z = LuGre::from(p).h(p.v_r);
    Ok(if p.k_i == 0.0 {
        SVector::<f64, 4>::new(-f0 / p.k_p, p.v_r, z, 0.0)
    } else {
        SVector::<f64, 4>::new(0.0, p.v_r, z, -f0 / p.k_i)
    })
}

/// Beta's slipping equilibrium at `t = 0`, `[q_t, q_b, v_t, v_b, z, e_int]`: the isolator carries
/// the friction, `k_FI (q_b - q_t) = -f_f0`.
pub fn beta_equilibrium(p: &Params) -> Result<SVector<f64, 6>, AnalysisError> {
    check(p)?;
    let f0 = steady_friction(p);
    let z = LuGre::from(p).h(p.v_r);
    let (e, e_int) = if p.k_i == 0.0 {
        (-f0 / p.k_p, 0.0)
    } else {
        (0.0, -f0 / p.k_i)
    };
    Ok(SVector::<f64, 6>::from([
        e,
        e - f0 / p.k_fi,
        p.v_r,
        p.v_r,
        z,
        e_int,
    ]))
}

/// The full Jacobians (integral state included) at the slipping equilibrium.
fn alpha_full_jacobian(p: &Params) -> Result<SMatrix<f64, 4, 4>, AnalysisError> {
    let x = alpha_equilibrium(p)?;
    Ok(Alpha::new(*p, Options::default()).jacobian(0.0, &x))
}

fn beta_full_jacobian(p: &Params) -> Result<SMatrix<f64, 6, 6>, AnalysisError> {
    let x = beta_equilibrium(p)?;
    Ok(Beta::new(*p, Options::default()).jacobian(0.0, &x))
}

/// The Jacobian at the slipping equilibrium, without the integral state when `k_i = 0`.
pub fn equilibrium_jacobian(system: System, p: &Params) -> Result<DMatrix<f64>, AnalysisError> {
    let full = match system {
        System::Alpha => {
            let j = alpha_full_jacobian(p)?;
            DMatrix::from_column_slice(4, 4, j.as_slice())
        }
        System::Beta => {
            let j = beta_full_jacobian(p)?;
            DMatrix::from_column_slice(6, 6, j.as_slice())
        }
    };
    let n = full.nrows();
    Ok(if p.k_i == 0.0 {
        full.view((0, 0), (n - 1, n - 1)).into_owned()
    } else {
        full
    })
}

/// Sorted eigenvalues at the slipping equilibrium on fixed-size matrices, without allocation
/// (the per-cell path of the stability maps).
pub fn equilibrium_spectrum(system: System, p: &Params) -> Result<Spectrum, AnalysisError> {
    let pd = p.k_i == 0.0;
    match system {
        System::Alpha => {
            let j = alpha_full_jacobian(p)?;
            if pd {
                eigen::spectrum(&j.fixed_view::<3, 3>(0, 0).into_owned())
            } else {
                eigen::spectrum(&j)
            }
        }
        System::Beta => {
            let j = beta_full_jacobian(p)?;
            if pd {
                eigen::spectrum(&j.fixed_view::<5, 5>(0, 0).into_owned())
            } else {
                eigen::spectrum(&j)
            }
        }
    }
}

/// Eigenvalues, `lambda_max` and the Hurwitz verdict at the slipping equilibrium.
pub fn linear_stability(system: System, p: &Params) -> Result<Stability, AnalysisError> {
    let s = equilibrium_spectrum(system, p)?;
    let lambda_max = s.lambda_max();
    Ok(Stability {
        system,
        eigenvalues: s.as_slice().to_vec(),
        lambda_max,
        stable: lambda_max < 0.0,
    })
}
