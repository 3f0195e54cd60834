//! Linear stability analysis at the slipping equilibrium (Linear Stability Analysis section).
//!
//! The Jacobian is the model's analytic one, evaluated at the equilibrium in absolute
//! coordinates; for a ramp reference it equals the paper's error-coordinate matrices. With
//! `k_i = 0` the integral state is left out (3x3 and 5x5), so its zero eigenvalue does not mark
//! every PD case as marginal (NOTES.md).

use nalgebra::{Complex, DMatrix, SVector};
use std::fmt;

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
    /// Valid but extreme parameters make the linearization overflow, or its eigenvalues do not
    /// converge: no verdict rather than a NaN or an endless iteration.
    NotComputable,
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
            AnalysisError::NotComputable => write!(
                f,
                "the linearization overflows or its eigenvalues do not converge for these \
                 parameter values"
            ),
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

/// The Jacobian at the slipping equilibrium, without the integral state when `k_i = 0`.
pub fn equilibrium_jacobian(system: System, p: &Params) -> Result<DMatrix<f64>, AnalysisError> {
    let opts = Options::default();
    let full = match system {
        System::Alpha => {
            let x = alpha_equilibrium(p)?;
            let j = Alpha::new(*p, opts).jacobian(0.0, &x);
            DMatrix::from_column_slice(4, 4, j.as_slice())
        }
        System::Beta => {
            let x = beta_equilibrium(p)?;
            let j = Beta::new(*p, opts).jacobian(0.0, &x);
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

/// Eigenvalues, `lambda_max` and the Hurwitz verdict at the slipping equilibrium.
pub fn linear_stability(system: System, p: &Params) -> Result<Stability, AnalysisError> {
    let j = equilibrium_jacobian(system, p)?;
    if !j.iter().all(|v| v.is_finite()) {
        return Err(AnalysisError::NotComputable);
    }
    // nalgebra's `complex_eigenvalues` iterates without limit; a bounded Schur iteration cannot
    // hang the caller (an FMU inside someone's simulator).
    let schur = j
        .try_schur(f64::EPSILON, 10_000)
        .ok_or(AnalysisError::NotComputable)?;
    let mut eigenvalues: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    if !eigenvalues
        .iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
    {
        return Err(AnalysisError::NotComputable);
    }
    eigenvalues.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    let lambda_max = eigenvalues
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Stability {
        system,
        eigenvalues,
        lambda_max,
        stable: lambda_max < 0.0,
    })
}
