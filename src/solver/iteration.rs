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
/// singular or not finite. `unit_rows` are rows of `J` that are unit vectors `e_j` (`j` not the
/// row, no cycles: [`OdeSystem::UNIT_ROWS`](crate::ode::OdeSystem::UNIT_ROWS)): while
/// `1/(gamma h)` is the largest element of such a row of the matrix, it is taken as a pivot
/// first, without a search, which reduces the system to the remaining unknowns (a second-order
/// system to its velocities: `I/(gamma h) - J_vv - gamma h J_vq`); the other pivots are searched
/// (partial pivoting). The inverse does not depend on the hint being right, only the choice of
/// pivots does.
///
/// In-place Gauss-Jordan elimination (`N^3` multiply-adds), once per step: cheaper than an LU
/// followed by `N` solves for the columns of the inverse. It runs on the rows of `M^T` (the
/// columns of `M` in nalgebra's column-major storage), which gives `(M^T)^-1 = (M^-1)^T` row by
/// row, that is `M^-1` in the same storage: no transposition either way. The pivot rows are not
/// swapped but recorded: after the pivot at row `p`, column `c`, row `p` stands for unknown `c`
/// and column `c` for equation `p`, so the inverse is read off at the end with both
/// permutations (none when every pivot was on the diagonal).
pub(super) fn factor<const N: usize>(
    jac: &SMatrix<f64, N, N>,
    h: f64,
    gamma: f64,
    unit_rows: &[usize],
) -> Option<Solver<N>> {
    let d = 1.0 / (gamma * h);
    let mut a = (SMatrix::<f64, N, N>::from_diagonal_element(d) - jac)
        .data
        .0;
    // `row_of[c]`: the pivot row of column `c`; `col_of[p]`: the pivot column of row `p`.
    let mut row_of = [usize::MAX; N];
    let mut col_of = [usize::MAX; N];
    // 1 for a column without a pivot yet, 0 after: the search below without a branch.
    let mut open = [1.0; N];
    for &i in unit_rows {
        if i >= N || row_of[i] != usize::MAX {
            continue;
        }
        debug_assert!(
            (0..N).all(|j| jac[(i, j)] == 0.0 || (j != i && jac[(i, j)] == 1.0)),
            "row {i} of the Jacobian is not a unit vector"
        );
        // Row `i` of `M` (column `i` of `M^T`) must have its diagonal as its largest element
        // (`1/(gamma h) >= 1` for a unit row), which bounds the growth of the elements the
        // pivot changes by a factor 2; a longer step searches this pivot too.
        let largest = a.iter().fold(0.0, |m: f64, col| m.max(col[i].abs()));
        if largest <= a[i][i].abs() {
            pivot(&mut a, i, i);
            (row_of[i], col_of[i], open[i]) = (i, i, 0.0);
        }
    }
    // Each remaining row of `M^T` (column of `M`) takes the largest open element as its
    // pivot: partial pivoting of `M`.
    for p in 0..N {
        if col_of[p] != usize::MAX {
            continue;
        }
        let (mut c, mut best) = (usize::MAX, 0.0);
        for (j, (v, o)) in a[p].iter().zip(open).enumerate() {
            let v = v.abs() * o;
            if v > best {
                (c, best) = (j, v);
            }
        }
        if c == usize::MAX || !best.is_finite() {
            return None;
        }
        pivot(&mut a, p, c);
        (row_of[c], col_of[p], open[c]) = (p, c, 0.0);
    }
    let diagonal = row_of.iter().enumerate().all(|(c, &p)| p == c);
    let inv = if diagonal {
        SMatrix::from_data(nalgebra::ArrayStorage(a))
    } else {
        SMatrix::<f64, N, N>::from_fn(|i, j| a[row_of[j]][col_of[i]])
    };
    if super::finite_m(&inv) {
        Some(Solver { inv })
    } else {
        None
    }
}

/// One Gauss-Jordan step on the pivot `a[p][c]`: column `c` eliminated from every other row,
/// row `p` divided by the pivot, and column `c` replaced by the inverse's entries.
#[inline(always)]
fn pivot<const N: usize>(a: &mut [[f64; N]; N], p: usize, c: usize) {
    let inv = 1.0 / a[p][c];
    let mut pr = a[p];
    for v in pr.iter_mut() {
        *v *= inv;
    }
    // The single elements of a row (its pivot column) are written after the row's vector
    // update, not before: a scalar store followed by a vector load of the same row stalls
    // store forwarding. `pr[c]` is not used by the update (`row[c]` is overwritten).
    // Rows without an element in the pivot column are left as they are: after a unit row's
    // pivot (a column of `M^T` with two elements), all but one.
    for (i, row) in a.iter_mut().enumerate() {
        let f = row[c];
        if i != p && f != 0.0 {
            for (v, q) in row.iter_mut().zip(pr.iter()) {
                *v -= f * q;
            }
            row[c] = -f * inv;
        }
    }
    pr[c] = inv;
    a[p] = pr;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M * inv(M) = I` for `M = I/(gamma h) - J`, including pivots that must be swapped.
    fn check<const N: usize>(jac: SMatrix<f64, N, N>, h: f64, gamma: f64) {
        let err = residual(&jac, h, gamma, &[]);
        assert!(err < 1e-15, "{err:e}");
    }

    /// `max |M X - I| / (max |M| max |X|)` for `M = I/(gamma h) - J` and its computed inverse
    /// `X` with the hint `unit_rows`: the backward error, a few units of roundoff for a stable
    /// elimination whatever the condition of `M`.
    fn residual<const N: usize>(
        jac: &SMatrix<f64, N, N>,
        h: f64,
        gamma: f64,
        unit_rows: &[usize],
    ) -> f64 {
        let mut m = -jac;
        for i in 0..N {
            m[(i, i)] += 1.0 / (gamma * h);
        }
        let inv = factor(jac, h, gamma, unit_rows).expect("regular").inv;
        (m * inv - SMatrix::<f64, N, N>::identity()).abs().max() / (m.abs().max() * inv.abs().max())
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

    /// The Jacobian patterns of both systems (alpha `[q_t, v_t, z, e_int]`, unit rows 0 and 3;
    /// beta `[q_t, q_b, v_t, v_b, z, e_int]`, unit rows 0, 1, 5) with stiff entries as large as
    /// the scenarios' (`k_FI / m_b = 8e4`, `sigma_0 / m_b` up to `4.4e8`, a sticking bearing:
    /// `dz'/dz = 0`) and sliding ones: with the unit rows first the inverse has the backward
    /// error of the one that searches every pivot, from steps far below the stiff time scales
    /// to the 2e4 s a steady state reaches (where `1/(gamma h) < 1` leaves the hint unused).
    #[test]
    fn unit_rows_first_is_as_accurate_as_searching_every_pivot() {
        fn check_all<const N: usize>(j: &SMatrix<f64, N, N>, unit_rows: &[usize]) {
            for h in [1e-7, 1e-5, 1e-3, 1e-1, 10.0, 1e3, 2e4] {
                for gamma in [0.5, 0.211_937_563_194_290_14] {
                    let searched = residual(j, h, gamma, &[]);
                    let hinted = residual(j, h, gamma, unit_rows);
                    assert!(
                        hinted < 1e-15 && searched < 1e-15,
                        "h {h}: {hinted:e} against {searched:e}"
                    );
                }
            }
        }
        let beta = |kf: f64, s0: f64, dzz: f64, kp: f64| {
            let (mt, mb, c) = (1.0, 0.5, 2.0);
            #[rustfmt::skip]
            let j = SMatrix::<f64, 6, 6>::from_row_slice(&[
                0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
                0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                (-kp - kf) / mt, kf / mt, (-200.0 - c) / mt, c / mt, 0.0, -1e6 / mt,
                kf / mb, -kf / mb, c / mb, (-c - 237.0) / mb, -s0 / mb, 0.0,
                0.0, 0.0, 0.0, 0.3, dzz, 0.0,
                1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            ]);
            j
        };
        for j in [
            beta(4e4, 2.2e8, 0.0, 0.0),
            beta(4e4, 2.2e8, -3e4, 2e4),
            beta(4e4, 2.2e6, -1e3, 2e4),
            beta(1.0, 1.0, 0.0, 0.0),
        ] {
            check_all(&j, &[0, 1, 5]);
        }
        // Alpha at rest under the internal controller (`k_p / m`, `k_i / m` on row 1).
        #[rustfmt::skip]
        let alpha = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 1.0, 0.0, 0.0,
            -1.333e4, -124.6, -8.948e5, -6.667e5,
            0.0, -0.1154, -3619.5, 0.0,
            1.0, 0.0, 0.0, 0.0,
        ]);
        check_all(&alpha, &[0, 3]);
    }

    #[test]
    fn singular_or_non_finite_iteration_matrix_is_refused() {
        // J = I/(gamma h): the iteration matrix is zero.
        let h = 0.25;
        let j = SMatrix::<f64, 2, 2>::identity() * (1.0 / (0.5 * h));
        assert!(factor(&j, h, 0.5, &[]).is_none());
        let mut j = SMatrix::<f64, 2, 2>::zeros();
        j[(0, 1)] = f64::NAN;
        assert!(factor(&j, 0.25, 0.5, &[]).is_none());
    }
}
