//! The non-dimensional Jacobians (Omega matrices): eigenvalues are the dimensional ones divided
//! by omega_n, and the scaled entries take the paper's dimensionless values.

mod common;

use common::{parameter_sets, spectrum_distance};
use motion_stage::analysis::eigen::spectrum;
use motion_stage::analysis::{linear_stability, nondimensional_jacobian, omega_n};
use motion_stage::model::{Params, System};
use nalgebra::SMatrix;

#[test]
fn omega_n_is_the_principal_natural_frequency() {
    let p = Params::default();
    assert!((omega_n(System::Alpha, &p) - (2e4f64 / 1.5).sqrt()).abs() < 1e-12);
    assert!((omega_n(System::Beta, &p) - (2e4f64 / 1.0).sqrt()).abs() < 1e-12);
}

#[test]
fn eigenvalues_scale_by_omega_n() {
    for p in parameter_sets() {
        for system in [System::Alpha, System::Beta] {
            let w = omega_n(system, &p);
            let dim: Vec<_> = linear_stability(system, &p)
                .unwrap()
                .eigenvalues
                .iter()
                .map(|c| c / w)
                .collect();
            let an = nondimensional_jacobian(system, &p).unwrap();
            // Balanced eigenvalues: the scaled matrix holds k_i next to entries ~1e-9, which
            // the unbalanced QR resolves only to ~1e-9 of the spectral radius.
            let nd: Vec<_> = match an.nrows() {
                3 => spectrum(&SMatrix::<f64, 3, 3>::from_iterator(an.iter().copied())),
                4 => spectrum(&SMatrix::<f64, 4, 4>::from_iterator(an.iter().copied())),
                5 => spectrum(&SMatrix::<f64, 5, 5>::from_iterator(an.iter().copied())),
                _ => spectrum(&SMatrix::<f64, 6, 6>::from_iterator(an.iter().copied())),
            }
            .unwrap()
            .as_slice()
            .to_vec();
            let scale = dim.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let d = spectrum_distance(&nd, &dim, scale);
            assert!(d <= 1e-11, "{system:?}: {d}");
        }
    }
}

#[test]
fn scaled_entries_are_dimensionless_ratios() {
    for p in parameter_sets() {
        let off = usize::from(p.k_i != 0.0);
        // alpha: e' row reads 1 (kinematics), e'' from e is -k_p/m_alpha / omega^2 = -1.
        let a = nondimensional_jacobian(System::Alpha, &p).unwrap();
        assert!((a[(off, off + 1)] - 1.0).abs() < 1e-14);
        assert!((a[(off + 1, off)] + 1.0).abs() < 1e-14);
        // beta: e_t'' from e_t is -(k_FI + k_p)/m_t / omega^2 = -(k_FI + k_p)/k_p.
        let b = nondimensional_jacobian(System::Beta, &p).unwrap();
        let want = -(p.k_fi + p.k_p) / p.k_p;
        assert!((b[(off + 2, off)] - want).abs() < 1e-13 * want.abs());
        assert!((b[(off, off + 2)] - 1.0).abs() < 1e-14);
        if off == 1 {
            // epsilon_i' = k_i e becomes k_i / (omega^2 ... ) scaled by Omega_1[0] Omega_2[1] = 1.
            let w = omega_n(System::Alpha, &p);
            assert!((a[(0, 1)] - p.k_i).abs() < 1e-12 * p.k_i);
            assert!(
                (a[(2, 0)] + 1.0 / (p.m_alpha() * w.powi(3))).abs()
                    < 1e-12 / (p.m_alpha() * w.powi(3))
            );
        }
    }
}

#[test]
fn needs_stiffness() {
    let p = Params {
        k_p: 0.0,
        ..Params::default()
    };
    assert!(nondimensional_jacobian(System::Beta, &p).is_err());
}
