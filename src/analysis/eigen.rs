//! Eigenvalues of the small fixed-size Jacobians, without allocation and without panics.
//!
//! The Jacobians mix entries from ~1 (kinematic rows) to ~1e7 (`sigma_0 / m_b`), so the matrix is
//! first balanced by a diagonal similarity with powers of two (exact in floating point). The
//! eigenvalues then come from a Hessenberg reduction and the shifted double-step QR iteration
//! without accumulating the orthogonal factor (EISPACK `elmhes` + `hqr`), about 4x cheaper than
//! a full Schur decomposition, which matters for stability maps. If that iteration does not
//! converge, nalgebra's Schur decomposition with a bounded iteration count is the fallback; every
//! loop is bounded, since the caller may be an FMU.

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
/// (Parlett-Reinsch balancing, radix 2, so no rounding is introduced). Returns `false` when a
/// row or column sum overflows (entries near the largest double): the scaling loops would not
/// end, and no eigenvalue of such a matrix can be trusted.
pub fn balance<const N: usize>(a: &mut SMatrix<f64, N, N>) -> bool {
    const RADIX: f64 = 2.0;
    // Each scaling step moves `c` by a factor 4: from the smallest subnormal to the largest
    // double takes 1075 of them.
    const MAX_SCALINGS: u32 = 1100;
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
            if !(c.is_finite() && r.is_finite() && (c + r).is_finite()) {
                return false;
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            let mut n = 0;
            while c < g && n < MAX_SCALINGS {
                f *= RADIX;
                c *= RADIX * RADIX;
                n += 1;
            }
            g = r * RADIX;
            while c > g && n < 2 * MAX_SCALINGS {
                f /= RADIX;
                c /= RADIX * RADIX;
                n += 1;
            }
            if !(c.is_finite() && f.is_finite() && f > 0.0) {
                return false;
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
    true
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
    if !balance(&mut m) || !m.iter().all(|x| x.is_finite()) {
        return Err(AnalysisError::NumericalFailure {
            reason: "the Jacobian's row or column sums overflow for these parameter values",
        });
    }
    let mut values = match hessenberg_qr(&m) {
        Some(v) => v,
        None => Sizes::schur_eigenvalues(m).ok_or(AnalysisError::NumericalFailure {
            reason: "the eigenvalue iteration did not converge",
        })?,
    };
    let len = N;
    // Finite entries can still overflow in the iteration (e.g. sigma_1 = 1e300): no verdict then.
    if !values[..len]
        .iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
    {
        return Err(AnalysisError::NumericalFailure {
            reason: "the eigenvalues overflow for these parameter values",
        });
    }
    values[..len].sort_unstable_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    Ok(Spectrum { len, values })
}

/// Reduces `a` to upper Hessenberg form by stabilized elementary similarity transformations
/// (Gaussian elimination with partial pivoting, EISPACK `elmhes`); entries below the
/// subdiagonal are set to zero.
// Index loops: each step updates two or three rows at once, as in the published algorithm.
#[allow(clippy::needless_range_loop)]
fn to_hessenberg<const N: usize>(a: &mut [[f64; N]; N]) {
    for m in 1..N.saturating_sub(1) {
        let mut x: f64 = 0.0;
        let mut piv = m;
        for (j, row) in a.iter().enumerate().skip(m) {
            if row[m - 1].abs() > x.abs() {
                x = row[m - 1];
                piv = j;
            }
        }
        if piv != m {
            a.swap(piv, m);
            for row in a.iter_mut() {
                row.swap(piv, m);
            }
        }
        if x != 0.0 {
            for i in m + 1..N {
                let y = a[i][m - 1] / x;
                if y != 0.0 {
                    a[i][m - 1] = 0.0;
                    for j in m..N {
                        a[i][j] -= y * a[m][j];
                    }
                    for row in a.iter_mut() {
                        row[m] += y * row[i];
                    }
                }
            }
        }
    }
}

/// `|a|` with the sign of `b` (Fortran `SIGN`).
#[inline]
fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// All eigenvalues of a real matrix by the shifted double-step QR iteration on its Hessenberg
/// form (EISPACK `hqr`), unsorted; `None` after 30 iterations on one eigenvalue.
#[allow(clippy::needless_range_loop)]
pub fn hessenberg_qr<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<[Complex<f64>; MAX_DIM]> {
    if N > MAX_DIM {
        return None;
    }
    let mut a = [[0.0; N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m[(i, j)];
        }
    }
    to_hessenberg(&mut a);
    let mut wr = [0.0; MAX_DIM];
    let mut wi = [0.0; MAX_DIM];
    let eps = f64::EPSILON;
    let mut anorm = 0.0;
    for (i, row) in a.iter().enumerate() {
        for x in row.iter().skip(i.saturating_sub(1)) {
            anorm += x.abs();
        }
    }
    let mut nn = N as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            // Look for a single small subdiagonal element.
            let mut l = nn;
            while l >= 1 {
                let (lu, lm) = (l as usize, l as usize - 1);
                let mut s = a[lm][lm].abs() + a[lu][lu].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[lu][lm].abs() <= eps * s {
                    a[lu][lm] = 0.0;
                    break;
                }
                l -= 1;
            }
            let n = nn as usize;
            let mut x = a[n][n];
            if l == nn {
                // One root found.
                wr[n] = x + t;
                wi[n] = 0.0;
                nn -= 1;
                break;
            }
            let mut y = a[n - 1][n - 1];
            let mut w = a[n][n - 1] * a[n - 1][n];
            if l == nn - 1 {
                // Two roots found.
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let mut z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    wr[n - 1] = x + z;
                    wr[n] = if z != 0.0 { x - w / z } else { x + z };
                    wi[n - 1] = 0.0;
                    wi[n] = 0.0;
                } else {
                    wr[n - 1] = x + p;
                    wr[n] = x + p;
                    wi[n - 1] = -z;
                    wi[n] = z;
                }
                nn -= 2;
                break;
            }
            // No roots yet: one double-shift QR step on rows/columns l..=n.
            if its == 30 {
                return None;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for (i, row) in a.iter_mut().enumerate().take(n + 1) {
                    row[i] -= x;
                }
                let s = a[n][n - 1].abs() + a[n - 1][n - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            let l = l as usize;
            let (mut p, mut q, mut r, mut z);
            // Look for two consecutive small subdiagonal elements.
            let mut m = n - 2;
            loop {
                z = a[m][m];
                let r0 = x - z;
                let s0 = y - z;
                p = (r0 * s0 - w) / a[m + 1][m] + a[m][m + 1];
                q = a[m + 1][m + 1] - z - r0 - s0;
                r = a[m + 2][m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[m][m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (a[m - 1][m - 1].abs() + z.abs() + a[m + 1][m + 1].abs());
                if u <= eps * v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=n {
                a[i][i - 2] = 0.0;
                if i != m + 2 {
                    a[i][i - 3] = 0.0;
                }
            }
            // Double QR step on rows l..=n and columns m..=n.
            for k in m..n {
                if k != m {
                    p = a[k][k - 1];
                    q = a[k + 1][k - 1];
                    r = if k != n - 1 { a[k + 2][k - 1] } else { 0.0 };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s != 0.0 {
                    if k == m {
                        if l != m {
                            a[k][k - 1] = -a[k][k - 1];
                        }
                    } else {
                        a[k][k - 1] = -s * x;
                    }
                    p += s;
                    x = p / s;
                    y = q / s;
                    z = r / s;
                    q /= p;
                    r /= p;
                    for j in k..=n {
                        let mut pp = a[k][j] + q * a[k + 1][j];
                        if k != n - 1 {
                            pp += r * a[k + 2][j];
                            a[k + 2][j] -= pp * z;
                        }
                        a[k + 1][j] -= pp * y;
                        a[k][j] -= pp * x;
                    }
                    let mmin = n.min(k + 3);
                    for row in a.iter_mut().take(mmin + 1).skip(l) {
                        let mut pp = x * row[k] + y * row[k + 1];
                        if k != n - 1 {
                            pp += z * row[k + 2];
                            row[k + 2] -= pp * r;
                        }
                        row[k + 1] -= pp * q;
                        row[k] -= pp;
                    }
                }
            }
        }
    }
    let mut out = [Complex::new(0.0, 0.0); MAX_DIM];
    for i in 0..N {
        out[i] = Complex::new(wr[i], wi[i]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn check<const N: usize>(m: &SMatrix<f64, N, N>)
    where
        Sizes: SchurSize<N>,
    {
        let fast = hessenberg_qr(m).expect("converges");
        let reference = DMatrix::from_column_slice(N, N, m.as_slice()).complex_eigenvalues();
        let scale = m.abs().max().max(1e-300);
        let mut used = [false; MAX_DIM];
        for x in reference.iter() {
            let (j, d) = (0..N)
                .filter(|j| !used[*j])
                .map(|j| (j, (fast[j] - x).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            used[j] = true;
            assert!(d <= 1e-9 * scale, "{m}: {x} vs {}", fast[j]);
        }
        assert!(spectrum(m).is_ok());
    }

    #[test]
    fn agrees_with_nalgebra_on_random_matrices() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for _ in 0..500 {
            check(&SMatrix::<f64, 3, 3>::from_fn(|_, _| rng.next()));
            check(&SMatrix::<f64, 4, 4>::from_fn(|_, _| rng.next()));
            check(&SMatrix::<f64, 5, 5>::from_fn(|_, _| rng.next()));
            check(&SMatrix::<f64, 6, 6>::from_fn(|_, _| rng.next()));
        }
    }

    #[test]
    fn structured_matrices() {
        // Companion matrix of (s+1)(s+2)(s+3)(s^2+1)(s-4): roots known exactly.
        let roots = [
            Complex::new(-1.0, 0.0),
            Complex::new(-2.0, 0.0),
            Complex::new(-3.0, 0.0),
            Complex::new(0.0, 1.0),
            Complex::new(0.0, -1.0),
            Complex::new(4.0, 0.0),
        ];
        // Build the monic polynomial from its roots.
        let mut poly = vec![Complex::new(1.0, 0.0)];
        for r in roots {
            let mut next = vec![Complex::new(0.0, 0.0); poly.len() + 1];
            for (i, a) in poly.iter().enumerate() {
                next[i + 1] += *a;
                next[i] -= *a * r;
            }
            poly = next;
        }
        let m = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
            if i == 0 {
                -poly[5 - j].re
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let s = spectrum(&m).unwrap();
        for r in roots {
            let d = s
                .as_slice()
                .iter()
                .map(|x| (x - r).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "{r}: {d}");
        }
        assert!((s.lambda_max() - 4.0).abs() < 1e-9);
        // Diagonal, triangular and zero matrices.
        let d = SMatrix::<f64, 4, 4>::from_diagonal(&nalgebra::Vector4::new(3.0, -1.0, 0.0, 2.0));
        assert_eq!(spectrum(&d).unwrap().lambda_max(), 3.0);
        // (nalgebra's own `complex_eigenvalues` does not return on a zero matrix.)
        let z = spectrum(&SMatrix::<f64, 5, 5>::zeros()).unwrap();
        assert!(z.as_slice().iter().all(|c| c.norm() == 0.0));
        check(&SMatrix::<f64, 5, 5>::from_fn(|i, j| {
            if j >= i {
                1.0 + i as f64
            } else {
                0.0
            }
        }));
        // Non-finite input is an error, not a hang.
        let mut bad = SMatrix::<f64, 3, 3>::identity();
        bad[(1, 2)] = f64::NAN;
        assert!(spectrum(&bad).is_err());
    }
}
