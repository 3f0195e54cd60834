//! The iteration matrix of the Rosenbrock methods (Rodas5P, ROS34PW2): `I/(gamma h) - J`, inverted.

use nalgebra::{SMatrix, SVector};

/// The inverse of the iteration matrix `I/(gamma h) - J`. A Rodas5P step solves with it eight
/// times (nine at a kink), a ROS34PW2 step four times; for a handful of states a product with the explicit inverse
/// (independent dot products) is cheaper than two triangular solves (a chain of dependent
/// operations), and as accurate for these well-conditioned matrices (the diagonal dominates as
/// `h` shrinks).
#[derive(Clone, Copy, Debug)]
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
/// singular or not finite. `unit_rows` are the rows `i` of `J` that are unit vectors `e_j`, as
/// pairs `(i, j)` ([`OdeSystem::UNIT_ROWS`](crate::ode::OdeSystem::UNIT_ROWS)). While
/// `gamma h <= 1` they are eliminated first ([`reduced`]); a longer step, or a system without
/// them, takes Gauss-Jordan elimination with partial pivoting ([`searched`]).
pub(super) fn factor<const N: usize>(
    jac: &SMatrix<f64, N, N>,
    h: f64,
    gamma: f64,
    unit_rows: &[(usize, usize)],
) -> Option<Solver<N>> {
    let gh = gamma * h;
    let inv = match reduced(jac, gh, unit_rows) {
        Some(inv) => inv,
        None => searched(jac, 1.0 / gh)?,
    };
    super::finite_m(&inv).then_some(Solver { inv })
}

/// The inverse with the unit rows eliminated first: row `i` reads `x_i / (gamma h) - x_j = b_i`,
/// so `x_i = gamma h (b_i + x_j)`, and along a chain of unit rows (`e_int -> q_t -> v_t`)
/// `x_i = y_i . b + c_i x_e` with `e` not a unit row. Substituted into the other rows, that
/// leaves `S x_R = T b` for the other unknowns `R` (for a second-order system its velocities
/// and friction states: 2 unknowns of alpha's 4, 3 of beta's 6), solved with the checked
/// closed-form inverse of `S` ([`inverse3`]); the unit rows' rows of the inverse follow from
/// `R`'s. These are the pivots the full elimination would take first (`1/(gamma h) >= 1` is
/// then the largest element of a unit row, which bounds the growth of the other elements),
/// without the `N^3` work on the whole matrix. `None` (take [`searched`]) for `gamma h > 1`, no
/// unit rows, more than 3 other unknowns, an `S` that fails the check, or a row listed before
/// the unit row its column names.
#[inline(always)]
fn reduced<const N: usize>(
    jac: &SMatrix<f64, N, N>,
    gh: f64,
    unit_rows: &[(usize, usize)],
) -> Option<SMatrix<f64, N, N>> {
    // A NaN step goes to the general path, which refuses it.
    let nu = unit_rows.len();
    if nu == 0 || nu >= N || gh.is_nan() || gh > 1.0 {
        return None;
    }
    let d = 1.0 / gh;
    // `unit[i]`: the place of row `i` in `unit_rows`, or `NONE`; `rs`: the other unknowns.
    const NONE: usize = usize::MAX;
    let mut unit = [NONE; N];
    for (a, &(i, j)) in unit_rows.iter().enumerate() {
        if i >= N || j >= N || i == j || unit[i] != NONE {
            return None;
        }
        debug_assert!(
            (0..N).all(|k| jac[(i, k)] == if k == j { 1.0 } else { 0.0 }),
            "row {i} of the Jacobian is not e_{j}"
        );
        unit[i] = a;
    }
    let mut rs = [0usize; N];
    let mut place = [0usize; N];
    let mut nr = 0;
    for r in 0..N {
        if unit[r] == NONE {
            (rs[nr], place[r]) = (r, nr);
            nr += 1;
        }
    }
    // Unit row `a` (row `i`): `x_i = y_a . b_U + c_a x_e`, `e = rs[end[a]]`, `y_a` over the
    // unit rows' places.
    let mut end = [0usize; N];
    let mut c = [0.0; N];
    let mut y = [[0.0; N]; N];
    for (a, &(_, j)) in unit_rows.iter().enumerate() {
        match unit[j] {
            NONE => (end[a], c[a]) = (place[j], gh),
            // A chain that ends in a row listed later: out of order.
            b if b >= a => return None,
            b => {
                (end[a], c[a]) = (end[b], gh * c[b]);
                let yb = y[b];
                for (v, w) in y[a].iter_mut().zip(yb).take(nu) {
                    *v = gh * w;
                }
            }
        }
        y[a][a] += gh;
    }
    // Row `p` of `[S | T]` for unknown `rs[p]`: `sum_s M_rs x_s + sum_a M_ri (y_a . b_U +
    // c_a x_e) = b_r`, with `M = I/(gamma h) - J`; `S` over the places of `rs`, `T` over `b`.
    let mut s = [[0.0; N]; N];
    let mut t = [[0.0; N]; N];
    for p in 0..nr {
        let r = rs[p];
        for q in 0..nr {
            s[p][q] = -jac[(r, rs[q])];
        }
        s[p][p] += d;
        t[p][r] = 1.0;
        for (a, &(i, _)) in unit_rows.iter().enumerate() {
            let m = -jac[(r, i)];
            s[p][end[a]] += m * c[a];
            for (k, &(ik, _)) in unit_rows.iter().enumerate() {
                t[p][ik] -= m * y[a][k];
            }
        }
    }
    // `S` inverted in closed form (`nr <= 3`, padded with the identity), then `x_R = S^-1 T b`.
    let si = inverse3(&s, nr)?;
    let mut xr = [[0.0; N]; N];
    for p in 0..nr {
        for q in 0..nr {
            for (v, w) in xr[p].iter_mut().zip(t[q]) {
                *v += si[p][q] * w;
            }
        }
    }
    // The rows of the inverse: `R`'s from `x_R`, a unit row's from the end of its chain.
    Some(SMatrix::from_fn(|r, k| match unit[r] {
        NONE => xr[place[r]][k],
        a => y_b(&y[a], unit_rows, k) + c[a] * xr[end[a]][k],
    }))
}

/// The inverse of the leading `nr x nr` block of `s` (`nr <= 3`), padded with the identity to
/// 3 x 3, from its adjugate: every entry at once and one division, a short chain next to
/// elimination's dependent pivots. It is checked, not trusted: `None` (and [`searched`] takes
/// the matrix) unless every entry of `block * inverse - I` is within `RESIDUAL_MAX` of the
/// sum of its terms' sizes, which a singular, non-finite or badly conditioned block fails.
#[inline(always)]
fn inverse3<const N: usize>(s: &[[f64; N]; N], nr: usize) -> Option<[[f64; 3]; 3]> {
    const RESIDUAL_MAX: f64 = 1e-12;
    if nr > 3 {
        return None;
    }
    let m: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| match (i < nr && j < nr, i == j) {
            (true, _) => s[i][j],
            (false, true) => 1.0,
            (false, false) => 0.0,
        })
    });
    // Cyclic indices give the signed cofactors directly.
    let cof: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        std::array::from_fn(|j| {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]
        })
    });
    let det = m[0][0] * cof[0][0] + m[0][1] * cof[0][1] + m[0][2] * cof[0][2];
    let inv = 1.0 / det;
    let x: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| cof[j][i] * inv));
    // Every entry of `m x - I` against the sum of its terms' sizes: the componentwise backward
    // error, whatever the scaling of the rows.
    let ok = (0..9).all(|n| {
        let (i, j) = (n / 3, n % 3);
        let terms = [0, 1, 2].map(|k| m[i][k] * x[k][j]);
        let size: f64 = terms.iter().map(|v| v.abs()).sum();
        let e = terms[0] + terms[1] + terms[2] - if i == j { 1.0 } else { 0.0 };
        e.abs() <= RESIDUAL_MAX * size
    });
    (ok && super::finite_m(&SMatrix::from(x))).then_some(x)
}

/// Column `k` of `y` over `b`: its entry at the place of unit row `k`, else 0.
#[inline(always)]
fn y_b<const N: usize>(y: &[f64; N], unit_rows: &[(usize, usize)], k: usize) -> f64 {
    unit_rows
        .iter()
        .zip(y)
        .find_map(|(&(i, _), &v)| (i == k).then_some(v))
        .unwrap_or(0.0)
}

/// In-place Gauss-Jordan elimination of `M = I d - J` (`N^3` multiply-adds) with partial
/// pivoting. It runs on the rows of `M^T` (the columns of `M` in nalgebra's column-major
/// storage), which gives `(M^T)^-1 = (M^-1)^T` row by row, that is `M^-1` in the same storage:
/// no transposition either way. The pivot rows are not swapped but recorded: after the pivot at
/// row `p`, column `c`, row `p` stands for unknown `c` and column `c` for equation `p`, so the
/// inverse is read off at the end with both permutations (none when every pivot was on the
/// diagonal).
fn searched<const N: usize>(jac: &SMatrix<f64, N, N>, d: f64) -> Option<SMatrix<f64, N, N>> {
    let mut a = (SMatrix::<f64, N, N>::from_diagonal_element(d) - jac)
        .data
        .0;
    // `row_of[c]`: the pivot row of column `c`; `col_of[p]`: the pivot column of row `p`.
    let mut row_of = [usize::MAX; N];
    let mut col_of = [usize::MAX; N];
    // 1 for a column without a pivot yet, 0 after: the search below without a branch.
    let mut open = [1.0; N];
    // Each row of `M^T` (column of `M`) takes the largest open element as its pivot: partial
    // pivoting of `M`.
    for p in 0..N {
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
    Some(if diagonal {
        SMatrix::from_data(nalgebra::ArrayStorage(a))
    } else {
        SMatrix::<f64, N, N>::from_fn(|i, j| a[row_of[j]][col_of[i]])
    })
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
    // Rows without an element in the pivot column are left as they are.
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
        unit_rows: &[(usize, usize)],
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

    /// The Jacobian patterns of both systems (alpha `[q_t, v_t, z, e_int]`, beta `[q_t, q_b,
    /// v_t, v_b, z, e_int]`, with their own unit rows) with stiff entries as large as the
    /// scenarios' (`k_FI / m_b = 8e4`, `sigma_0 / m_b` up to `4.4e8`, a sticking bearing:
    /// `dz'/dz = 0`) and sliding ones: with the unit rows eliminated first the inverse has the
    /// backward error of the one that searches every pivot, from steps far below the stiff time
    /// scales to the 2e4 s a steady state reaches (where `gamma h > 1` takes the general path).
    #[test]
    fn unit_rows_first_is_as_accurate_as_searching_every_pivot() {
        fn check_all<const N: usize>(j: &SMatrix<f64, N, N>, unit_rows: &[(usize, usize)]) {
            for h in [1e-7, 1e-5, 1e-3, 1e-1, 1.0, 10.0, 1e3, 2e4] {
                for gamma in [0.5, 0.211_937_563_194_290_14] {
                    assert_eq!(reduced(j, gamma * h, unit_rows).is_some(), gamma * h <= 1.0);
                    let searched = residual(j, h, gamma, &[]);
                    let hinted = residual(j, h, gamma, unit_rows);
                    assert!(
                        hinted < 1e-15 && searched < 1e-15,
                        "h {h}: {hinted:e} against {searched:e}"
                    );
                }
            }
        }
        let beta_rows = <crate::model::stage::Beta as crate::ode::OdeSystem<6>>::UNIT_ROWS;
        let alpha_rows = <crate::model::stage::Alpha as crate::ode::OdeSystem<4>>::UNIT_ROWS;
        assert_eq!(beta_rows, &[(0, 2), (1, 3), (5, 0)]);
        assert_eq!(alpha_rows, &[(0, 1), (3, 0)]);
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
            check_all(&j, beta_rows);
        }
        // Alpha at rest under the internal controller (`k_p / m`, `k_i / m` on row 1).
        #[rustfmt::skip]
        let alpha = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 1.0, 0.0, 0.0,
            -1.333e4, -124.6, -8.948e5, -6.667e5,
            0.0, -0.1154, -3619.5, 0.0,
            1.0, 0.0, 0.0, 0.0,
        ]);
        check_all(&alpha, alpha_rows);
        // A chain listed out of order (`e_int -> q_t` before `q_t -> v_t`), or a row that is
        // not a unit row's place, leaves the reduction to the general path, which is exact.
        for rows in [
            &[(3, 0), (0, 1)][..],
            &[(0, 1), (0, 2)],
            &[(4, 1)],
            &[(1, 1)],
        ] {
            assert!(reduced(&alpha, 1e-3, rows).is_none());
        }
        assert!(residual(&alpha, 1e-3, 0.5, &[(3, 0), (0, 1)]) < 1e-15);
    }

    /// The closed form returns the inverse of a regular block (padded for `nr < 3`) and refuses
    /// a singular or non-finite one, which then goes to [`searched`].
    #[test]
    fn closed_form_inverse_is_checked() {
        let block = |rows: [[f64; 3]; 3]| {
            let mut s = [[0.0; 4]; 4];
            for (r, row) in s.iter_mut().zip(rows) {
                r[..3].copy_from_slice(&row);
            }
            s
        };
        let s = block([[4.0, 1.0, -2.0], [0.5, 3.0, 1.0], [-1.0, 2.0, 5.0]]);
        let x = inverse3(&s, 3).expect("regular");
        for n in 0..9 {
            let (i, j) = (n / 3, n % 3);
            let e: f64 = (0..3).map(|k| s[i][k] * x[k][j]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((e - want).abs() < 1e-15, "{i} {j}: {e}");
        }
        // 2 x 2: [[2, 1], [1, 1]]^-1 = [[1, -1], [-1, 2]], the padding stays the identity.
        let x = inverse3(
            &block([[2.0, 1.0, 9.0], [1.0, 1.0, 9.0], [9.0, 9.0, 9.0]]),
            2,
        )
        .unwrap();
        assert_eq!(x, [[1.0, -1.0, 0.0], [-1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]);
        for rows in [
            [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [1.0, 0.0, 1.0]],
            [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]],
            [[1.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0], [0.0, 0.0, 1.0]],
        ] {
            assert!(inverse3(&block(rows), 3).is_none(), "{rows:?}");
        }
        assert!(
            inverse3(&[[1.0; 4]; 4], 4).is_none(),
            "more than 3 unknowns"
        );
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
