//! Routh-Hurwitz coefficients of alpha under PD (Eq. (32)) and the sigma_0 -> infinity
//! condition (Eq. (33)), against the Jacobian and its eigenvalues.

mod common;

use common::{a_alpha, parameter_sets};
use motion_stage::analysis::{
    equilibrium_jacobian, extreme_sigma_margin, linear_stability, routh_coefficients, AnalysisError,
};
use motion_stage::model::{Params, System};
use nalgebra::Complex;

fn pd(p: Params) -> Params {
    Params { k_i: 0.0, ..p }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn coefficients_are_those_of_the_characteristic_polynomial() {
    for p in parameter_sets().into_iter().map(pd) {
        let b = routh_coefficients(&p).unwrap();
        // det(sI - A) = s^3 - tr(A) s^2 + (sum of principal 2x2 minors) s - det(A).
        let a = equilibrium_jacobian(System::Alpha, &p).unwrap();
        let minor = |i: usize, j: usize| a[(i, i)] * a[(j, j)] - a[(i, j)] * a[(j, i)];
        let tr = a.trace();
        let m2 = minor(0, 1) + minor(0, 2) + minor(1, 2);
        let det = a.determinant();
        assert!(rel(b.b1, -tr) < 1e-12, "b1 {} vs {}", b.b1, -tr);
        // b2 carries the cancellation k_d a_z + sigma_2 a_z - sigma_0 rho_f v^2/v_s^2.
        let scale2 = (p.k_p + (p.k_d + p.sigma_2) * p.sigma_0) / p.m_alpha();
        assert!((b.b2 - m2).abs() < 1e-10 * scale2, "b2 {} vs {m2}", b.b2);
        assert!(rel(b.b3, -det) < 1e-12, "b3 {} vs {}", b.b3, -det);
        // And with the paper's own matrix: Vieta on its eigenvalues.
        let ev: Vec<Complex<f64>> = a_alpha(&p).complex_eigenvalues().iter().copied().collect();
        let s1 = -(ev[0] + ev[1] + ev[2]);
        let s2 = ev[0] * ev[1] + ev[0] * ev[2] + ev[1] * ev[2];
        let s3 = -(ev[0] * ev[1] * ev[2]);
        assert!(rel(b.b1, s1.re) < 1e-9 && s1.im.abs() < 1e-9 * s1.norm());
        assert!((b.b2 - s2.re).abs() < 1e-8 * scale2);
        assert!(rel(b.b3, s3.re) < 1e-8);
    }
}

#[test]
fn routh_verdict_equals_eigenvalue_verdict_over_a_gain_grid() {
    let base = pd(Params::default());
    let (mut stable, mut unstable, mut skipped) = (0, 0, 0);
    for i in 0..40 {
        let k_p = 10f64.powf(2.0 + 5.0 * i as f64 / 39.0);
        for j in 0..40 {
            let k_d = if j == 0 {
                0.0
            } else {
                10f64.powf(-1.0 + 5.0 * j as f64 / 39.0)
            };
            let p = Params { k_p, k_d, ..base };
            let eig = linear_stability(System::Alpha, &p).unwrap();
            let radius = eig.eigenvalues.iter().map(|c| c.norm()).fold(0.0, f64::max);
            if eig.lambda_max.abs() < 1e-9 * radius {
                skipped += 1; // on the boundary: the verdict is decided by rounding
                continue;
            }
            let routh = routh_coefficients(&p).unwrap().stable();
            assert_eq!(routh, eig.stable, "k_p={k_p} k_d={k_d}: {eig:?}");
            if eig.stable {
                stable += 1;
            } else {
                unstable += 1;
            }
        }
    }
    assert!(stable > 100 && unstable > 100, "{stable} {unstable}");
    assert!(skipped < 5);
}

fn printed_extreme_sigma(p: &Params) -> f64 {
    // Eq. (33) as printed.
    let v = p.v_r;
    let a_z = common::friction(p, v).a_z;
    let e = (-(v / p.v_s).powi(2)).exp();
    a_z * a_z / p.m_alpha().powi(2)
        * (p.k_d + p.sigma_2 - v.abs() * (p.f_s - p.f_c) * e / p.v_s.powi(2))
}

#[test]
fn extreme_sigma_agrees_with_eigenvalues_for_large_sigma_0() {
    let mut checked = 0;
    for v_r in [0.002, 0.01, 0.0167 / 2f64.sqrt(), 0.03] {
        for k_p in [1e3, 2e4, 1e6] {
            for j in 0..60 {
                let k_d = j as f64 * 2.5;
                let p = Params {
                    sigma_0: 2.2e9,
                    k_p,
                    k_d,
                    v_r,
                    ..pd(Params::default())
                };
                let ev = (-(v_r / p.v_s).powi(2)).exp();
                let boundary = 2.0 * v_r * (p.f_s - p.f_c) * ev / p.v_s.powi(2) - p.sigma_2;
                if (k_d - boundary).abs() < 3.0 {
                    continue; // near the boundary the neglected terms decide
                }
                let margin = extreme_sigma_margin(&p).unwrap();
                let eig = linear_stability(System::Alpha, &p).unwrap();
                assert_eq!(margin > 0.0, eig.stable, "v_r={v_r} k_p={k_p} k_d={k_d}");
                checked += 1;
            }
        }
    }
    assert!(checked > 600);
}

#[test]
fn extreme_sigma_is_the_leading_term_of_b1_b2_minus_b3() {
    for sigma_0 in [2.2e8, 2.2e9, 2.2e10] {
        let p = Params {
            sigma_0,
            ..pd(Params::default())
        };
        let b = routh_coefficients(&p).unwrap();
        let m = extreme_sigma_margin(&p).unwrap();
        let exact = b.b1 * b.b2 - b.b3;
        // Relative error of the leading term shrinks like 1/a_z ~ 1/sigma_0.
        assert!(
            rel(m, exact) < 1e-3 * 2.2e8 / sigma_0 * 10.0,
            "{m} vs {exact}"
        );
    }
}

#[test]
fn printed_extreme_sigma_misses_a_factor_two() {
    // Between the printed boundary (k_d ~ 20.9) and the derived one (k_d ~ 55.9) the printed
    // Eq. (33) says stable, the eigenvalues say unstable.
    let p = Params {
        sigma_0: 2.2e9,
        k_d: 40.0,
        ..pd(Params::default())
    };
    assert!(printed_extreme_sigma(&p) > 0.0);
    assert!(extreme_sigma_margin(&p).unwrap() < 0.0);
    assert!(!linear_stability(System::Alpha, &p).unwrap().stable);
}

#[test]
fn rejects_v_r_zero_and_invalid_parameters() {
    let p = Params {
        v_r: 0.0,
        ..Params::default()
    };
    assert_eq!(
        routh_coefficients(&p),
        Err(AnalysisError::NoSlippingEquilibrium { v_r: 0.0 })
    );
    assert!(extreme_sigma_margin(&Params {
        sigma_0: -1.0,
        ..Params::default()
    })
    .is_err());
}
