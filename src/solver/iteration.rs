//! The iteration matrix of the Rosenbrock methods (Rodas5P, Rodas3): `I/(gamma h) - J`, inverted.

use nalgebra::{SMatrix, SVector};

/// The inverse of the iteration matrix `I/(gamma h) - J`. A Rodas5P step solves with it eight
/// times (nine at a kink), a Rodas3 step four times; for a handful of states a product with the explicit inverse
/// (independent dot products) is cheaper than two triangular solves (a chain of dependent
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

/// `I/(gamma h) - J` of a method with diagonal coefficient `gamma`, inverted; `None` if
/// singular or not finite.
///
/// In-place Gauss-Jordan elimination with partial pivoting (`N^3` multiply-adds), once per
/// step: cheaper than an LU followed by `N` solves for the columns of the inverse. The pivot rows
/// are not swapped but recorded: after step `k` with pivot row `p_k`, row `p_k` stands for
/// unknown `k` and column `k` for equation `p_k`, so the inverse is read off at the end with
/// both permutations.
pub(super) fn factor<const N: usize>(
    jac: &SMatrix<f64, N, N>,
    h: f64,
    gamma: f64,
) -> Option<Solver<N>> {
    let d = 1.0 / (gamma * h);
    let mut a = [[0.0; N]; N];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = -jac[(i, j)];
        }
        row[i] += d;
    }
    let mut perm = [0usize; N];
    let mut free = [true; N];
    for k in 0..N {
        let (mut p, mut best) = (0, -1.0);
        for (i, row) in a.iter().enumerate() {
            let v = if free[i] { row[k].abs() } else { -1.0 };
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return None;
        }
        free[p] = false;
        perm[k] = p;
        let inv = 1.0 / a[p][k];
        let mut pr = a[p];
        for v in pr.iter_mut() {
            *v *= inv;
        }
        // The single elements of a row (its pivot column) are written after the row's vector
        // update, not before: a scalar store followed by a vector load of the same row stalls
        // store forwarding. `pr[k]` is not used by the update (`row[k]` is overwritten).
        for (i, row) in a.iter_mut().enumerate() {
            if i != p {
                let f = row[k];
                for (v, q) in row.iter_mut().zip(pr.iter()) {
                    *v -= f * q;
                }
                row[k] = -f * inv;
            }
        }
        pr[k] = inv;
        a[p] = pr;
    }
    let mut step_of = [0usize; N];
    for (k, &p) in perm.iter().enumerate() {
        step_of[p] = k;
    }
    let inv = SMatrix::<f64, N, N>::from_fn(|i, j| a[perm[i]][step_of[j]]);
    if super::finite_m(&inv) {
        Some(Solver { inv })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M * inv(M) = I` for `M = I/(gamma h) - J`, including pivots that must be swapped.
    fn check<const N: usize>(jac: SMatrix<f64, N, N>, h: f64, gamma: f64) {
        let mut m = -jac;
        for i in 0..N {
            m[(i, i)] += 1.0 / (gamma * h);
        }
        let inv = factor(&jac, h, gamma).expect("regular").inv;
        let err = (m * inv - SMatrix::<f64, N, N>::identity()).abs().max();
        assert!(err < 1e-12, "{err:e}");
    }

    #[test]
    fn inverse_of_the_iteration_matrix() {
        let (h, gamma) = (0.25, 0.211_937_563_194_290_14);
        let d = 1.0 / (gamma * h);
        // d = 1/(gamma h) on the diagonal: J[0][0] = d leaves a zero pivot, J[1][1] = d too.
        #[rustfmt::skip]
        let j = SMatrix::<f64, 4, 4>::from_row_slice(&[
            d, 3.0, -1.0, 0.5,
            2.0, d, 4.0, -2.0,
            -7.0, 1.0, 2.0, 9.0,
            0.1, -5.0, 3.0, 1.0,
        ]);
        check(j, h, gamma);
        let j6 = SMatrix::<f64, 6, 6>::from_fn(|i, k| {
            ((i * 7 + k * 3) % 11) as f64 - 5.0 + if i == k { d } else { 0.0 }
        });
        check(j6, h, gamma);
        check(j6, h, 0.5);
        check(SMatrix::<f64, 1, 1>::new(-3.0), 1e-3, gamma);
    }

    #[test]
    fn singular_or_non_finite_iteration_matrix_is_refused() {
        // J = I/(gamma h): the iteration matrix is zero.
        let h = 0.25;
        let j = SMatrix::<f64, 2, 2>::identity() * (1.0 / (0.5 * h));
        assert!(factor(&j, h, 0.5).is_none());
        let mut j = SMatrix::<f64, 2, 2>::zeros();
        j[(0, 1)] = f64::NAN;
        assert!(factor(&j, 0.25, 0.5).is_none());
    }
}
