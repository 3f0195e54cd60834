//! Test references written directly from the paper's closed forms (Linear Stability Analysis
//! section), independent of the model code: only the fields of `Params` are read.
#![allow(dead_code)]

use motion_stage::model::Params;
use nalgebra::{Complex, DMatrix};

/// The friction quantities at `v` and the slipping equilibrium `z = h(v)`.
pub struct Friction {
    /// `exp(-(v/v_s)^2)`.
    pub stribeck: f64,
    pub g: f64,
    pub a_z: f64,
    pub h: f64,
    /// Eq. (couplingTerm).
    pub rho_f: f64,
    /// `rho_f v^2 / v_s^2`.
    pub w: f64,
    /// The paper's `d a_z / d v` (general form, below Eq. Jacobian_elements_PD).
    pub da_z_dv: f64,
}

pub fn friction(p: &Params, v: f64) -> Friction {
    let stribeck = (-(v / p.v_s) * (v / p.v_s)).exp();
    let g = (p.f_c + (p.f_s - p.f_c) * stribeck) / p.sigma_0;
    let sgn = if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    };
    let a_z = v.abs() / g;
    let rho_f = 2.0 - 2.0 * p.f_c / (p.f_c + (p.f_s - p.f_c) * stribeck);
    let da_z_dv =
        sgn * (g * p.v_s * p.v_s + 2.0 * v * v * (g - p.f_c / p.sigma_0)) / (g * g * p.v_s * p.v_s);
    Friction {
        stribeck,
        g,
        a_z,
        h: sgn * g,
        rho_f,
        w: rho_f * v * v / (p.v_s * p.v_s),
        da_z_dv,
    }
}

/// `A_alpha` (PD, 3x3, states `[e, e', z]`), simplified form with NOTES slip 2 (divided by
/// `m_alpha`).
pub fn a_alpha(p: &Params) -> DMatrix<f64> {
    let f = friction(p, p.v_r);
    let m = p.m_t + p.m_b;
    DMatrix::from_row_slice(
        3,
        3,
        &[
            0.0,
            1.0,
            0.0,
            -p.k_p / m,
            -(p.k_d + p.sigma_2 - p.sigma_1 * f.w) / m,
            -(p.sigma_0 - p.sigma_1 * f.a_z) / m,
            0.0,
            -f.w,
            -f.a_z,
        ],
    )
}

/// `A_alpha` from the unsimplified Eq. (Jacobian_elements_PD) at `z = h(v_r)`.
pub fn a_alpha_unsimplified(p: &Params) -> DMatrix<f64> {
    let f = friction(p, p.v_r);
    let m = p.m_t + p.m_b;
    let z = f.h;
    DMatrix::from_row_slice(
        3,
        3,
        &[
            0.0,
            1.0,
            0.0,
            -p.k_p / m,
            -(p.k_d + p.sigma_1 + p.sigma_2 - p.sigma_1 * z * f.da_z_dv) / m,
            -(p.sigma_0 - p.sigma_1 * f.a_z) / m,
            0.0,
            1.0 - z * f.da_z_dv,
            -f.a_z,
        ],
    )
}

/// `A_beta` (PD, 5x5, states `[e, e_b, e', e_b', z]`).
pub fn a_beta(p: &Params) -> DMatrix<f64> {
    let f = friction(p, p.v_r);
    let (mt, mb, k, c) = (p.m_t, p.m_b, p.k_fi, p.c_fi);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(5, 5, &[
        0.0, 0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0, 0.0,
        -(k + p.k_p) / mt, k / mt, -(c + p.k_d) / mt, c / mt, 0.0,
        k / mb, -k / mb, c / mb, -(c + p.sigma_2 - p.sigma_1 * f.w) / mb,
        -(p.sigma_0 - p.sigma_1 * f.a_z) / mb,
        0.0, 0.0, 0.0, -f.w, -f.a_z,
    ]);
    a
}

/// `A_{alpha,i}`: `epsilon_i` first, `epsilon_i' = k_i e`, `e'' -= epsilon_i / m_alpha`.
pub fn a_alpha_i(p: &Params) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(4, 4);
    a.view_mut((1, 1), (3, 3)).copy_from(&a_alpha(p));
    a[(0, 1)] = p.k_i;
    a[(2, 0)] = -1.0 / (p.m_t + p.m_b);
    a
}

/// `A_{beta,i}`: `epsilon_i` first, `e_t'' -= epsilon_i / m_t`.
pub fn a_beta_i(p: &Params) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(6, 6);
    a.view_mut((1, 1), (5, 5)).copy_from(&a_beta(p));
    a[(0, 1)] = p.k_i;
    a[(3, 0)] = -1.0 / p.m_t;
    a
}

/// The paper's matrix for the case: PD forms when `k_i = 0`, PID forms otherwise.
pub fn paper_matrix(beta: bool, p: &Params) -> DMatrix<f64> {
    match (beta, p.k_i == 0.0) {
        (false, true) => a_alpha(p),
        (false, false) => a_alpha_i(p),
        (true, true) => a_beta(p),
        (true, false) => a_beta_i(p),
    }
}

/// Eigenvalues by nalgebra's general dynamic path (no balancing), sorted by real part desc.
pub fn reference_eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut e: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    e
}

/// Matches every eigenvalue of `a` to the nearest unused one of `b`; returns the largest
/// `|a_i - b_j| / scale`.
pub fn spectrum_distance(a: &[Complex<f64>], b: &[Complex<f64>], scale: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut used = vec![false; b.len()];
    let mut worst: f64 = 0.0;
    for x in a {
        let (j, d) = b
            .iter()
            .enumerate()
            .filter(|(j, _)| !used[*j])
            .map(|(j, y)| (j, (x - y).norm()))
            .min_by(|u, v| u.1.total_cmp(&v.1))
            .unwrap();
        used[j] = true;
        worst = worst.max(d / scale);
    }
    worst
}

/// Parameter sets spanning the paper's studies (gains, masses, isolator, friction, sign of v_r).
pub fn parameter_sets() -> Vec<Params> {
    let d = Params::default();
    vec![
        d,
        Params { k_i: 0.0, ..d },
        Params { k_i: 4.5e6, ..d },
        Params {
            k_i: 1e5,
            k_d: 20.0,
            ..d
        },
        Params {
            k_d: 1e3,
            k_i: 0.0,
            ..d
        },
        Params {
            k_fi: 3.0 * d.k_fi,
            c_fi: 0.25 * d.c_fi,
            ..d
        },
        Params { m_t: 0.5, ..d },
        Params {
            m_b: 1.0,
            k_i: 0.0,
            ..d
        },
        Params {
            k_p: 6.5e5,
            k_d: 20.0,
            ..d
        },
        Params { v_r: -0.01, ..d },
        Params {
            v_r: 0.05,
            sigma_1: 0.0,
            k_i: 0.0,
            ..d
        },
        Params {
            v_r: 0.003,
            sigma_0: 2.2e8,
            f_s: 8.0,
            ..d
        },
        Params {
            k_fi: 4e5,
            k_d: 1e3,
            c_fi: 50.0,
            ..d
        },
    ]
}

/// Entrywise magnitude of the terms that the unsimplified Eq. (Jacobian_elements_PD) adds up:
/// where `1 - z da_z/dv` cancels (|v| >> v_s or |v| << v_s), rounding is relative to this,
/// not to the small result.
pub fn term_magnitudes(beta: bool, p: &Params) -> DMatrix<f64> {
    let f = friction(p, p.v_r);
    let zda = (f.h * f.da_z_dv).abs();
    let mut t = paper_matrix(beta, p).abs();
    let off = usize::from(p.k_i != 0.0);
    let (vrow, zrow, mass) = if beta {
        (3 + off, 4 + off, p.m_b)
    } else {
        (1 + off, 2 + off, p.m_t + p.m_b)
    };
    let c = if beta { p.c_fi } else { p.k_d };
    t[(vrow, vrow)] = (c + p.sigma_1 + p.sigma_2 + p.sigma_1 * zda) / mass;
    t[(zrow, vrow)] = 1.0 + zda;
    t
}
