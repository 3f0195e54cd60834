//! The analytic Jacobian at the slipping equilibrium against the paper's closed forms
//! (A_alpha, A_beta, A_{alpha,i}, A_{beta,i}), and rho_f, da_z/dv against theirs.

mod common;

use common::*;
use motion_stage::analysis::{equilibrium_jacobian, linear_stability, paper_jacobian};
use motion_stage::model::{LuGre, Params, System};
use nalgebra::DMatrix;

/// `|ours - paper| <= tol * max(|ours|, |paper|, terms)` per entry, `terms` being the magnitude
/// of the summands (see `term_magnitudes`); `None` compares relative to the entries alone.
fn assert_entrywise_terms(
    ours: &DMatrix<f64>,
    paper: &DMatrix<f64>,
    terms: Option<&DMatrix<f64>>,
    tol: f64,
    what: &str,
) {
    assert_eq!(ours.shape(), paper.shape(), "{what}: shape");
    for r in 0..ours.nrows() {
        for c in 0..ours.ncols() {
            let (a, b) = (ours[(r, c)], paper[(r, c)]);
            let t = terms.map_or(0.0, |t| t[(r, c)]);
            let scale = a.abs().max(b.abs()).max(t);
            assert!(
                (a - b).abs() <= tol * scale,
                "{what}: entry ({r},{c}) ours {a} vs paper {b}"
            );
        }
    }
}

fn assert_entrywise(ours: &DMatrix<f64>, paper: &DMatrix<f64>, tol: f64, what: &str) {
    assert_entrywise_terms(ours, paper, None, tol, what);
}

/// Our state `[.., e_int]` to the paper's `[epsilon_i = k_i e_int, ..]`: `T J T^-1`, written out
/// here with an explicit permutation matrix, independent of `paper_jacobian`.
fn to_paper_ordering(j: &DMatrix<f64>, k_i: f64) -> DMatrix<f64> {
    let n = j.nrows();
    let mut t = DMatrix::<f64>::zeros(n, n);
    t[(0, n - 1)] = k_i;
    for i in 1..n {
        t[(i, i - 1)] = 1.0;
    }
    let t_inv = t.clone().try_inverse().unwrap();
    &t * j * t_inv
}

#[test]
fn simplified_and_unsimplified_a_alpha_agree() {
    // Checks the paper's simplification step itself (rho_f form vs z da_z/dv form).
    for p in parameter_sets() {
        let terms = term_magnitudes(false, &Params { k_i: 0.0, ..p });
        let (a, b) = (a_alpha(&p), a_alpha_unsimplified(&p));
        assert_entrywise_terms(&a, &b, Some(&terms), 1e-12, "A_alpha forms");
    }
}

#[test]
fn jacobian_at_equilibrium_equals_the_papers_matrices() {
    for p in parameter_sets() {
        for (system, beta) in [(System::Alpha, false), (System::Beta, true)] {
            let j = equilibrium_jacobian(system, &p).unwrap();
            let paper = paper_matrix(beta, &p);
            let ours = if p.k_i == 0.0 {
                j.clone()
            } else {
                to_paper_ordering(&j, p.k_i)
            };
            let what = format!("{system:?} k_i={} v_r={}", p.k_i, p.v_r);
            let terms = term_magnitudes(beta, &p);
            assert_entrywise_terms(&ours, &paper, Some(&terms), 1e-12, &what);
            let pj = paper_jacobian(system, &p).unwrap();
            assert_entrywise_terms(&pj, &paper, Some(&terms), 1e-12, &what);
        }
    }
}

#[test]
fn eigenvalues_equal_those_of_the_papers_matrices() {
    for p in parameter_sets() {
        for (system, beta) in [(System::Alpha, false), (System::Beta, true)] {
            let ours = linear_stability(system, &p).unwrap();
            let paper = reference_eigenvalues(&paper_matrix(beta, &p));
            let scale = paper.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let d = spectrum_distance(&ours.eigenvalues, &paper, scale);
            assert!(d <= 1e-10, "{system:?} {p:?}: distance {d}");
            // Sorted by real part, descending, and lambda_max is the first.
            for w in ours.eigenvalues.windows(2) {
                assert!(w[0].re >= w[1].re);
            }
            assert_eq!(ours.lambda_max, ours.eigenvalues[0].re);
            let n = if beta { 6 } else { 4 } - usize::from(p.k_i == 0.0);
            assert_eq!(ours.eigenvalues.len(), n);
        }
    }
}

#[test]
fn symmetric_in_the_sign_of_v_r() {
    // "The sign of v does not affect the values of state Jacobian matrices."
    let p = Params::default();
    let q = Params { v_r: -p.v_r, ..p };
    for system in [System::Alpha, System::Beta] {
        let a = equilibrium_jacobian(system, &p).unwrap();
        let b = equilibrium_jacobian(system, &q).unwrap();
        assert_entrywise(&a, &b, 1e-14, "sign of v_r");
    }
}

#[test]
fn rho_f_matches_eq_coupling_term_and_its_bounds() {
    for p in parameter_sets() {
        let l = LuGre::from(&p);
        let upper = 2.0 * (p.f_s - p.f_c) / p.f_s;
        for v in [1e-5, 1e-3, p.v_s / 2f64.sqrt(), p.v_r, 0.05, -0.02] {
            // Eq. (23), rewritten as 2 (f_S - f_C) e / (f_C + (f_S - f_C) e).
            let e = (-(v / p.v_s) * (v / p.v_s)).exp();
            let closed = 2.0 * (p.f_s - p.f_c) * e / (p.f_c + (p.f_s - p.f_c) * e);
            let ours = l.rho_f(v);
            // Eq. (23) as printed subtracts two numbers near 2: rounding ~ eps * 2.
            let tol = 1e-13 * closed + 8.0 * f64::EPSILON;
            assert!((ours - closed).abs() <= tol, "v={v}: {ours} vs {closed}");
            assert!(ours > 0.0 && ours <= upper * (1.0 + 1e-15), "bounds, v={v}");
        }
        // Tends to its upper bound at v -> 0 and to 0 at |v| >> v_s.
        assert!((l.rho_f(1e-9) - upper).abs() <= 1e-12 * upper);
        assert!(l.rho_f(20.0 * p.v_s) < 1e-100);
    }
}

#[test]
fn da_z_dv_at_the_slipping_equilibrium() {
    for p in parameter_sets() {
        let l = LuGre::from(&p);
        let v = p.v_r;
        let f = friction(&p, v);
        // The paper's general formula.
        let ours = l.da_z_dv(v);
        assert!((ours - f.da_z_dv).abs() <= 1e-13 * f.da_z_dv.abs());
        // The simplification: 1 - h(v) da_z/dv = -rho_f v^2/v_s^2.
        // The left side cancels when |v| >> v_s, so rounding is relative to 1 + |h da_z/dv|.
        let lhs = 1.0 - l.h(v) * ours;
        let tol = 1e-12 * f.w.max(1.0 + (l.h(v) * ours).abs());
        assert!((lhs + f.w).abs() <= tol, "v={v}: {lhs} vs {}", -f.w);
        // Central finite difference of a_z (smooth away from v = 0).
        let h = 1e-4 * v.abs();
        let fd = (l.a_z(v + h) - l.a_z(v - h)) / (2.0 * h);
        assert!((fd - ours).abs() <= 1e-6 * ours.abs(), "FD {fd} vs {ours}");
        // h(v) is the bristle's fixed point, a_z = |v|/g.
        assert!((l.h(v) - f.h).abs() <= 1e-15 * f.h.abs());
        assert!((l.a_z(v) - f.a_z).abs() <= 1e-13 * f.a_z);
    }
}
