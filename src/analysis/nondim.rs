//! The Jacobians in the paper's state ordering and their non-dimensional form
//! (Omega matrices, Properties of state Jacobian matrices section).
//!
//! Our states end with `e_int = integral(e)`; the paper's `A_{alpha,i}`, `A_{beta,i}` put
//! `epsilon_i = k_i e_int` first. The two are similar (`y = T x`, `T` = permutation times
//! `diag(1, .., 1, k_i)`), so the eigenvalues agree. With `k_i = 0` the orderings coincide.

use nalgebra::DMatrix;

use super::{equilibrium_jacobian, AnalysisError};
use crate::model::{Params, System};

/// Principal natural frequency: `omega_n,alpha = sqrt(k_p/m_alpha)`,
/// `omega_n,beta = sqrt(k_p/m_t)`.
pub fn omega_n(system: System, p: &Params) -> f64 {
    match system {
        System::Alpha => (p.k_p / p.m_alpha()).sqrt(),
        System::Beta => (p.k_p / p.m_t).sqrt(),
    }
}

/// The Jacobian at the slipping equilibrium in the paper's ordering: `A_alpha`, `A_beta` (PD) or
/// `A_{alpha,i}`, `A_{beta,i}` (PID, `epsilon_i` first), i.e. `T J T^-1`.
pub fn paper_jacobian(system: System, p: &Params) -> Result<DMatrix<f64>, AnalysisError> {
    let j = equilibrium_jacobian(system, p)?;
    if p.k_i == 0.0 {
        return Ok(j);
    }
    let n = j.nrows();
    let last = n - 1;
    let k = p.k_i;
    // Paper index 0 is our `last` (scaled by k_i); paper index i+1 is our i.
    let ours = |i: usize| if i == 0 { last } else { i - 1 };
    let scale = |i: usize| if i == 0 { k } else { 1.0 };
    Ok(DMatrix::from_fn(n, n, |r, c| {
        j[(ours(r), ours(c))] * scale(r) / scale(c)
    }))
}

/// The non-dimensional Jacobian `Omega_1 A Omega_2` in the paper's ordering. Since
/// `Omega_1 Omega_2 = I / omega_n`, it is similar to `A / omega_n`: the eigenvalues divide by
/// `omega_n`. PD drops the `epsilon_i` entry of the Omega matrices. Needs `k_p > 0`.
pub fn nondimensional_jacobian(system: System, p: &Params) -> Result<DMatrix<f64>, AnalysisError> {
    let a = paper_jacobian(system, p)?;
    let w = omega_n(system, p);
    if !(w > 0.0 && w.is_finite()) {
        return Err(AnalysisError::NumericalFailure {
            reason: "omega_n = sqrt(k_p/m) must be > 0 for the non-dimensional Jacobian",
        });
    }
    // Exponents of omega_n in Omega_1 and Omega_2, PID ordering.
    let (e1, e2): (&[i32], &[i32]) = match system {
        System::Alpha => (&[0, -1, -2, -1], &[-1, 0, 1, 0]),
        System::Beta => (&[0, -1, -1, -2, -2, -1], &[-1, 0, 0, 1, 1, 0]),
    };
    let skip = if p.k_i == 0.0 { 1 } else { 0 };
    let (e1, e2) = (&e1[skip..], &e2[skip..]);
    let n = a.nrows();
    Ok(DMatrix::from_fn(n, n, |r, c| {
        w.powi(e1[r]) * a[(r, c)] * w.powi(e2[c])
    }))
}
