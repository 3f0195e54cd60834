//! The verdicts that the paper's text states (docs/MODEL.md, "Verdicts the paper states"; v_r = 10 mm/s), the rigid-isolator
//! limit, parameter validation, and the missing equilibrium at v_r = 0.

#[path = "../../tests/common/mod.rs"]
mod common;

use common::spectrum_distance;
use motion_stage::analysis::{
    alpha_equilibrium, beta_equilibrium, equilibrium_jacobian, linear_stability, AnalysisError,
};
use motion_stage::model::{Params, System};
use nalgebra::Complex;
use study::maps::{stability_map, Axis, Spacing};

fn with(changes: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    let d = Params::default();
    for (name, v) in changes {
        match *name {
            "mu_k" => p.k_fi = v * d.k_fi,
            "mu_c" => p.c_fi = v * d.c_fi,
            "mu_t" => p.m_t = v * d.m_t,
            "mu_b" => p.m_b = v * d.m_b,
            n => p.set(n, *v).unwrap(),
        }
    }
    p
}

fn stable(system: System, changes: &[(&str, f64)]) -> bool {
    let s = linear_stability(system, &with(changes)).unwrap();
    assert!(s.lambda_max.is_finite());
    s.stable
}

#[test]
fn default_gains_both_stable() {
    assert!(stable(System::Alpha, &[]));
    assert!(stable(System::Beta, &[]));
}

#[test]
fn large_integral_gain_both_unstable() {
    assert!(!stable(System::Alpha, &[("k_i", 4.5e6)]));
    assert!(!stable(System::Beta, &[("k_i", 4.5e6)]));
}

#[test]
fn small_integral_and_derivative_gain_both_unstable() {
    assert!(!stable(System::Alpha, &[("k_i", 1e5), ("k_d", 20.0)]));
    assert!(!stable(System::Beta, &[("k_i", 1e5), ("k_d", 20.0)]));
}

#[test]
fn large_derivative_gain_destabilizes_only_beta() {
    assert!(stable(System::Alpha, &[("k_d", 1e3)]));
    assert!(!stable(System::Beta, &[("k_d", 1e3)]));
}

#[test]
fn stiffer_less_damped_isolator_destabilizes_beta() {
    assert!(!stable(System::Beta, &[("mu_k", 3.0), ("mu_c", 0.25)]));
    // alpha has no isolator: unchanged.
    assert!(stable(System::Alpha, &[("mu_k", 3.0), ("mu_c", 0.25)]));
}

#[test]
fn only_the_lighter_table_is_stable() {
    assert!(stable(System::Beta, &[("mu_t", 0.5)]));
    assert!(!stable(System::Beta, &[("mu_b", 2.0)]));
    assert!(!stable(System::Beta, &[("mu_t", 2.0)]));
    assert!(!stable(System::Beta, &[("mu_b", 0.5)]));
}

#[test]
fn limit_cycle_case_both_unstable() {
    let c = [("k_p", 6.5e5), ("k_i", 1e6), ("k_d", 20.0)];
    assert!(!stable(System::Alpha, &c));
    assert!(!stable(System::Beta, &c));
}

#[test]
fn chaotic_case_beta_unstable() {
    assert!(!stable(System::Beta, &[("k_i", 8e6)]));
}

#[test]
fn scaling_factors_as_map_axes_reproduce_the_mass_verdicts() {
    let p = Params::default();
    let x = Axis::new("mu_t", 0.5, 2.0, 4, Spacing::Log).unwrap(); // 0.5, 0.79, 1.26, 2
    let y = Axis::new("mu_b", 0.5, 2.0, 3, Spacing::Log).unwrap(); // 0.5, 1, 2
    let m = stability_map(System::Beta, &p, &x, &y);
    assert!(m.get(0, 1) < 0.0); // mu_t = 0.5
    assert!(m.get(3, 1) > 0.0); // mu_t = 2
    let only_b = Axis::new("mu_b", 0.5, 2.0, 3, Spacing::Log).unwrap();
    let one = Axis::new("mu_t", 1.0, 1.0, 1, Spacing::Linear).unwrap();
    let mb = stability_map(System::Beta, &p, &one, &only_b);
    assert!(mb.get(0, 0) > 0.0 && mb.get(0, 1) < 0.0 && mb.get(0, 2) > 0.0);
}

/// The `k` eigenvalues of smallest modulus, sorted by real part.
fn slowest(mut e: Vec<Complex<f64>>, k: usize) -> Vec<Complex<f64>> {
    e.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    e.truncate(k);
    e
}

#[test]
fn rigid_isolator_limit_beta_approaches_alpha() {
    for base in [
        Params::default(),
        Params {
            k_i: 0.0,
            ..Params::default()
        },
        Params {
            k_d: 1e3,
            ..Params::default()
        },
    ] {
        let p = Params {
            k_fi: base.k_fi * 1e4,
            c_fi: base.c_fi * 1e4,
            ..base
        };
        let a = linear_stability(System::Alpha, &p).unwrap().eigenvalues;
        let b = linear_stability(System::Beta, &p).unwrap().eigenvalues;
        let n = a.len();
        assert_eq!(b.len(), n + 2);
        let slow = slowest(b, n);
        for x in &a {
            let nearest = slow
                .iter()
                .map(|y| (x - y).norm() / x.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest <= 1e-3,
                "alpha eigenvalue {x}: nearest beta rel {nearest}"
            );
        }
        // One-to-one as well: the matching uses each beta eigenvalue once.
        let scale = a.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(spectrum_distance(&a, &slow, scale) <= 1e-3);
        // And at the default isolator the two differ (the limit is not trivial).
        let b0 = linear_stability(System::Beta, &base).unwrap().eigenvalues;
        let a0 = linear_stability(System::Alpha, &base).unwrap().eigenvalues;
        let worst = a0
            .iter()
            .map(|x| {
                slowest(b0.clone(), n)
                    .iter()
                    .map(|y| (x - y).norm() / x.norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(worst > 1e-2, "{worst}");
    }
}

#[test]
fn validation_rejects_each_invalid_parameter_by_name() {
    let cases: &[(&str, f64)] = &[
        ("m_t", 0.0),
        ("m_t", -1.0),
        ("m_b", 0.0),
        ("m_b", -0.5),
        ("f_S", 5.0), // < f_C = 5.1
        ("f_C", 0.0),
        ("f_C", -1.0),
        ("v_s", 0.0),
        ("v_s", -0.01),
        ("sigma_0", 0.0),
        ("sigma_0", -2.2e6),
        ("sigma_1", -1.0),
        ("sigma_2", -1.0),
        ("k_FI", 0.0),
        ("k_FI", -4e4),
        ("c_FI", -2.0),
        ("k_p", -1.0),
        ("k_i", -1.0),
        ("k_d", -1.0),
    ];
    let mut all: Vec<(&str, f64)> = cases.to_vec();
    for name in motion_stage::model::PARAMS.map(|s| s.name) {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            all.push((name, bad));
        }
    }
    for (name, value) in all {
        let mut p = Params::default();
        p.set(name, value).unwrap();
        let e = p.validate().expect_err(name);
        assert_eq!(e.name, name, "{name} = {value}");
        assert!(e.to_string().contains(name));
        for system in [System::Alpha, System::Beta] {
            match linear_stability(system, &p) {
                Err(AnalysisError::Params(pe)) => {
                    assert_eq!(pe.name, name);
                    assert!(AnalysisError::Params(pe).to_string().contains(name));
                }
                other => panic!("{name} = {value}: {other:?}"),
            }
        }
    }
    // The boundary values themselves are admitted.
    let edge = Params {
        f_s: 5.1,
        sigma_1: 0.0,
        sigma_2: 0.0,
        c_fi: 0.0,
        k_i: 0.0,
        ..Params::default()
    };
    edge.validate().unwrap();
    assert!(linear_stability(System::Beta, &edge).is_ok());
}

#[test]
fn v_r_zero_has_no_slipping_equilibrium() {
    let p = Params {
        v_r: 0.0,
        ..Params::default()
    };
    let want = Err(AnalysisError::NoSlippingEquilibrium { v_r: 0.0 });
    assert_eq!(linear_stability(System::Alpha, &p), want);
    assert_eq!(linear_stability(System::Beta, &p), want);
    assert!(alpha_equilibrium(&p).is_err() && beta_equilibrium(&p).is_err());
    assert!(equilibrium_jacobian(System::Beta, &p).is_err());
    let pd = Params { k_i: 0.0, ..p };
    assert_eq!(linear_stability(System::Beta, &pd), want);
    // A map over v_r through 0 marks that cell NaN and the others finite.
    let x = Axis::new("v_r", -0.01, 0.01, 3, Spacing::Linear).unwrap();
    let y = Axis::new("k_d", 200.0, 200.0, 1, Spacing::Linear).unwrap();
    let m = stability_map(System::Beta, &Params::default(), &x, &y);
    assert!(m.get(0, 0).is_finite() && m.get(1, 0).is_nan() && m.get(2, 0).is_finite());
}

#[test]
fn pd_without_stiffness_has_no_equilibrium() {
    let p = Params {
        k_p: 0.0,
        k_i: 0.0,
        ..Params::default()
    };
    assert_eq!(
        linear_stability(System::Alpha, &p),
        Err(AnalysisError::NoEquilibriumWithoutStiffness)
    );
}
