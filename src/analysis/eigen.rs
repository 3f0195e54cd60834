//! Eigenvalues of the small fixed-size Jacobians, without allocation and without panics.
//!
//! The Jacobians mix entries from ~1 (kinematic rows) to ~1e7 (`sigma_0 / m_b`), so the matrix is
//! first balanced by a diagonal similarity with powers of two (exact in floating point), then
//! reduced by nalgebra's real Schur decomposition with a bounded iteration count: an unbounded
//! QR iteration could hang the caller, which may be an FMU.

use nalgebra::linalg::Schur;
use nalgebra::{Complex, SMatrix};

use super::AnalysisError;

/// At most this many QR sweeps per eigenvalue problem (a 6x6 typically needs < 30).
const MAX_QR_ITERATIONS: usize = 10_000;

/// Largest dimension handled ([`Spectrum`] stores its values inline).
pub const MAX_DIM: usize = 6;

/// Eigenvalues of an `n x n` matrix (`n <= 6`), sorted by real part, descending (ties: imaginary
/// part descending), stored inline so that maps do not allocate per cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum {
    len: usize,
    values: [Complex<f64>; MAX_DIM],
}

impl Spectrum {
    /// The eigenvalues, sorted.
    pub fn as_slice(&self) -> &[Complex<f64>] {
        &self.values[..self.len]
    }

    /// The largest real part.
    pub fn lambda_max(&self) -> f64 {
        self.as_slice().first().map_or(f64::NEG_INFINITY, |c| c.re)
    }
}

/// Scales row `i` by `1/f` and column `i` by `f` until row and column norms are comparable
/// (Parlett-Reinsch balancing, radix 2, so no rounding is introduced).
pub fn balance<const N: usize>(a: &mut SMatrix<f64, N, N>) {
    const RADIX: f64 = 2.0;
    for _sweep in 0..64 {
        let mut converged = true;
        for i in 0..N {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..N {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            g = r * RADIX;
            while c > g {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * s {
                converged = false;
                for j in 0..N {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
}

/// Square sizes for which [`spectrum`] exists (the Schur decomposition needs concrete
/// dimensions).
pub trait SchurSize<const N: usize> {
    /// Unsorted eigenvalues, or `None` without convergence.
    fn schur_eigenvalues(m: SMatrix<f64, N, N>) -> Option<[Complex<f64>; MAX_DIM]>;
}

/// Marker type carrying the [`SchurSize`] implementations.
pub struct Sizes;

macro_rules! schur_size {
    ($($n:literal),*) => {$(
        impl SchurSize<$n> for Sizes {
            fn schur_eigenvalues(m: SMatrix<f64, $n, $n>) -> Option<[Complex<f64>; MAX_DIM]> {
                let ev = Schur::try_new(m, f64::EPSILON, MAX_QR_ITERATIONS)?.complex_eigenvalues();
                let mut values = [Complex::new(0.0, 0.0); MAX_DIM];
                for (slot, v) in values.iter_mut().zip(ev.iter()) {
                    *slot = *v;
                }
                Some(values)
            }
        }
    )*};
}
schur_size!(1, 2, 3, 4, 5, 6);

/// Sorted complex eigenvalues of a fixed-size matrix (`N <= 6`), balanced first.
pub fn spectrum<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<Spectrum, AnalysisError>
where
    Sizes: SchurSize<N>,
{
    if !a.iter().all(|x| x.is_finite()) {
        return Err(AnalysisError::NumericalFailure {
            reason: "the Jacobian at the equilibrium has a non-finite entry",
        });
    }
    let mut m = *a;
    balance(&mut m);
    let mut values = Sizes::schur_eigenvalues(m).ok_or(AnalysisError::NumericalFailure {
        reason: "the eigenvalue iteration did not converge",
    })?;
    let len = N;
    values[..len].sort_unstable_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(Spectrum { len, values })
}
