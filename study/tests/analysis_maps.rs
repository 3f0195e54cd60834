//! Stability maps and root loci: axes, orientation, scaling factors, NaN cells, against the
//! paper's closed-form matrices.

#[path = "../../tests/common/mod.rs"]
mod common;

use common::{paper_matrix, reference_eigenvalues};
use motion_stage::analysis::linear_stability;
use motion_stage::model::{Params, System};
use study::maps::{
    lambda_max_or_nan, root_locus, stability_map, Axis, AxisError, MapError, ParamName, Spacing,
};

#[test]
fn axis_values_linear_and_log() {
    let a = Axis::new("k_p", 1e3, 1e7, 5, Spacing::Log).unwrap();
    let v = a.values();
    assert_eq!(v.first(), Some(&1e3));
    assert_eq!(v.last(), Some(&1e7));
    for (i, x) in v.iter().enumerate() {
        let want = 10f64.powi(3 + i as i32);
        assert!((x - want).abs() <= 1e-13 * want, "{x} vs {want}");
    }
    let l = Axis::new("k_d", 0.0, 100.0, 11, Spacing::Linear).unwrap();
    for (i, x) in l.values().iter().enumerate() {
        assert!((x - 10.0 * i as f64).abs() < 1e-12);
    }
    assert_eq!(
        Axis::new("k_d", 3.0, 9.0, 1, Spacing::Linear)
            .unwrap()
            .values(),
        vec![3.0]
    );
}

#[test]
fn axis_errors() {
    assert!(matches!(
        Axis::new("k_x", 1.0, 2.0, 3, Spacing::Linear),
        Err(AxisError::UnknownParam(n)) if n == "k_x"
    ));
    assert!(Axis::new("k_p", 0.0, 1.0, 3, Spacing::Log).is_err());
    assert!(Axis::new("k_p", 1.0, 2.0, 0, Spacing::Linear).is_err());
    assert!(Axis::new("k_p", f64::NAN, 2.0, 3, Spacing::Linear).is_err());
    let e = AxisError::UnknownParam("k_x".into()).to_string();
    assert!(e.contains("k_x") && e.contains("mu_k"));
}

#[test]
fn map_cells_match_the_papers_matrices() {
    for system in [System::Alpha, System::Beta] {
        for k_i in [0.0, 1e6] {
            let base = Params {
                k_i,
                ..Params::default()
            };
            let x = Axis::new("k_p", 1e3, 1e6, 7, Spacing::Log).unwrap();
            let y = Axis::new("k_d", 1.0, 2e3, 5, Spacing::Log).unwrap();
            let m = stability_map(system, &base, &x, &y);
            assert_eq!(m.lambda_max.len(), 35);
            for (ix, k_p) in x.values().into_iter().enumerate() {
                for (iy, k_d) in y.values().into_iter().enumerate() {
                    let p = Params { k_p, k_d, ..base };
                    let ev = reference_eigenvalues(&paper_matrix(system == System::Beta, &p));
                    let radius = ev.iter().map(|c| c.norm()).fold(0.0, f64::max);
                    let got = m.get(ix, iy);
                    assert!(
                        (got - ev[0].re).abs() <= 1e-10 * radius,
                        "{system:?} k_p={k_p} k_d={k_d}: {got} vs {}",
                        ev[0].re
                    );
                }
            }
        }
    }
}

#[test]
fn scaling_factor_axes_scale_the_base_values() {
    let base = Params {
        k_fi: 1e5,
        ..Params::default()
    };
    let mu = Axis::new("mu_k", 0.5, 4.0, 4, Spacing::Log).unwrap();
    let k = Axis::new("k_FI", 0.5e5, 4e5, 4, Spacing::Log).unwrap();
    let c = Axis::new("c_FI", 2.0, 2.0, 1, Spacing::Linear).unwrap();
    let a = stability_map(System::Beta, &base, &mu, &c);
    let b = stability_map(System::Beta, &base, &k, &c);
    for i in 0..4 {
        let (x, y) = (a.get(i, 0), b.get(i, 0));
        assert!((x - y).abs() <= 1e-9 * x.abs(), "{x} vs {y}");
    }
    // Each factor targets its parameter.
    let mut p = base;
    for (name, target, v) in [
        ("mu_k", "k_FI", 1e5 * 2.0),
        ("mu_c", "c_FI", 2.0 * 2.0),
        ("mu_t", "m_t", 1.0 * 2.0),
        ("mu_b", "m_b", 0.5 * 2.0),
    ] {
        ParamName::parse(name).unwrap().apply(&mut p, &base, 2.0);
        assert_eq!(p.get(target), Some(v));
    }
}

#[test]
fn invalid_cells_are_nan() {
    // f_C beyond f_S = 6.5 and sigma_1 < 0 are invalid; those cells are NaN, others finite.
    let x = Axis::new("f_C", 5.0, 8.0, 4, Spacing::Linear).unwrap();
    let y = Axis::new("sigma_1", -100.0, 200.0, 4, Spacing::Linear).unwrap();
    let m = stability_map(System::Alpha, &Params::default(), &x, &y);
    for (ix, f_c) in m.xs.iter().enumerate() {
        for (iy, s1) in m.ys.iter().enumerate() {
            let valid = *f_c <= 6.5 && *s1 >= 0.0;
            assert_eq!(m.get(ix, iy).is_finite(), valid, "f_C={f_c} sigma_1={s1}");
        }
    }
    assert!(lambda_max_or_nan(
        System::Beta,
        &Params {
            v_r: 0.0,
            ..Params::default()
        }
    )
    .is_nan());
}

#[test]
fn root_locus_along_a_two_parameter_path() {
    let base = Params::default();
    let kp = Axis::new("k_p", 1e4, 1e5, 6, Spacing::Log).unwrap();
    let kd = Axis::new("k_d", 100.0, 1000.0, 6, Spacing::Linear).unwrap();
    let pts = root_locus(System::Beta, &base, &[kp.clone(), kd.clone()]).unwrap();
    assert_eq!(pts.len(), 6);
    for (i, pt) in pts.iter().enumerate() {
        assert_eq!(pt.values, vec![kp.value(i), kd.value(i)]);
        let p = Params {
            k_p: kp.value(i),
            k_d: kd.value(i),
            ..base
        };
        let want = reference_eigenvalues(&paper_matrix(true, &p));
        let got = pt.eigenvalues();
        assert_eq!(got.len(), 6);
        let scale = want.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(common::spectrum_distance(got, &want, scale) < 1e-10);
        assert_eq!(pt.stability, linear_stability(System::Beta, &p));
    }
    let short = Axis::new("k_d", 1.0, 2.0, 3, Spacing::Linear).unwrap();
    assert_eq!(
        root_locus(System::Beta, &base, &[kp, short]),
        Err(MapError::LengthMismatch)
    );
    // A locus through v_r = 0 has an empty point there.
    let v = Axis::new("v_r", -0.01, 0.01, 3, Spacing::Linear).unwrap();
    let pts = root_locus(System::Alpha, &base, &[v]).unwrap();
    assert!(pts[1].eigenvalues().is_empty() && pts[1].stability.is_err());
    assert_eq!(pts[0].eigenvalues().len(), 4);
}

#[test]
fn paper_default_map_has_both_regions() {
    // Fig. stabilityAreaPD2D-like: a PD k_p-k_d map of beta contains stable and unstable cells.
    let x = Axis::new("k_p", 1e3, 1e7, 30, Spacing::Log).unwrap();
    let y = Axis::new("k_d", 1.0, 1e4, 30, Spacing::Log).unwrap();
    let pd = Params {
        k_i: 0.0,
        ..Params::default()
    };
    let m = stability_map(System::Beta, &pd, &x, &y);
    let stable = m.lambda_max.iter().filter(|l| **l < 0.0).count();
    let unstable = m.lambda_max.iter().filter(|l| **l > 0.0).count();
    assert!(stable > 5 && unstable > 100, "{stable} {unstable}");
    assert!(m.lambda_max.iter().all(|l| l.is_finite()));
    // "A decrease in the stable gain region occurs when FI is applied."
    let a = stability_map(System::Alpha, &pd, &x, &y);
    let stable_alpha = a.lambda_max.iter().filter(|l| **l < 0.0).count();
    assert!(stable_alpha > 2 * stable, "{stable_alpha} vs {stable}");
}

#[test]
fn decoupled_friction_gives_the_rigid_body_pid_criterion() {
    // |v_r| >> v_s: rho_f -> 0, and alpha under PID is stable iff k_p (k_d + sigma_2) > k_i m.
    let base = Params {
        v_r: 20.0 * 0.0167,
        ..Params::default()
    };
    let x = Axis::new("k_i", 1e4, 1e8, 25, Spacing::Log).unwrap();
    let y = Axis::new("k_d", 1.0, 1e3, 25, Spacing::Log).unwrap();
    let m = stability_map(System::Alpha, &base, &x, &y);
    let mut checked = 0;
    for (ix, k_i) in m.xs.iter().enumerate() {
        for (iy, k_d) in m.ys.iter().enumerate() {
            let q = base.k_p * (k_d + base.sigma_2) / (k_i * base.m_alpha());
            if (q - 1.0).abs() < 0.05 {
                continue;
            }
            assert_eq!(m.get(ix, iy) < 0.0, q > 1.0, "k_i={k_i} k_d={k_d}");
            checked += 1;
        }
    }
    assert!(checked > 500);
}

#[test]
fn fast_eigenvalue_path_converges_over_the_gain_map() {
    // The eigenvalues-only QR iteration should not need its Schur fallback on the paper's maps.
    use motion_stage::analysis::{beta_equilibrium, eigen::hessenberg_qr};
    use motion_stage::model::{Beta, Options};
    use motion_stage::ode::OdeSystem;
    let x = Axis::new("k_p", 1e2, 1e8, 60, Spacing::Log).unwrap();
    let y = Axis::new("k_d", 0.1, 1e5, 60, Spacing::Log).unwrap();
    for k_i in [1e6, 1e8] {
        for k_p in x.values() {
            for k_d in y.values() {
                let p = Params {
                    k_p,
                    k_d,
                    k_i,
                    ..Params::default()
                };
                let j =
                    Beta::new(p, Options::default()).jacobian(0.0, &beta_equilibrium(&p).unwrap());
                let mut b = j;
                motion_stage::analysis::eigen::balance(&mut b);
                assert!(hessenberg_qr(&b).is_some(), "k_p={k_p} k_d={k_d} k_i={k_i}");
            }
        }
    }
}
