//! Degenerate physics through the model, the analysis and the integrator: velocity exactly zero
//! and crossing zero, `v_r = 0` (pure sticking), `k_i = 0`, `c_FI = 0`, and huge and tiny
//! parameter values inside the allowed ranges. The property everywhere: finite numbers, or a
//! clean error; never NaN reported as a success.

mod hard_common;

use hard_common::Rng;
use motion_stage::analysis::{self, AnalysisError};
use motion_stage::model::{
    Alpha, Beta, InputSignal, Inputs, Options, Params, ReferenceSource, StageModel, System,
};
use motion_stage::ode::OdeSystem;
use motion_stage::solver::{Integrator, Method, Settings, SolverError};
use nalgebra::{Complex, SVector};

fn finite<const N: usize>(x: &SVector<f64, N>) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// `g(v)` written again from the paper (Modeling section), independent of `model::lugre`.
fn g_ref(p: &Params, v: f64) -> f64 {
    (p.f_c + (p.f_s - p.f_c) * (-(v / p.v_s).powi(2)).exp()) / p.sigma_0
}

/// Alpha's state derivative at `(q_t, v_t, z, e_int)` for the internal ramp, from Eq. (8)
/// with correction 1 of docs/MODEL.md and Eq. (14), independent of `model::stage`.
fn alpha_rhs_ref(p: &Params, t: f64, x: [f64; 4]) -> [f64; 4] {
    let [q, v, z, ei] = x;
    let a_z = v.abs() / g_ref(p, v);
    let z_dot = v - a_z * z;
    let f_f = p.sigma_0 * z + p.sigma_1 * z_dot + p.sigma_2 * v;
    let r = p.v_r * t;
    let u = -p.k_i * ei - p.k_p * (q - r) - p.k_d * (v - p.v_r);
    [v, (u - f_f) / (p.m_t + p.m_b), z_dot, q - r]
}

fn settings<const N: usize>(method: Method, nominals: &SVector<f64, N>) -> Settings<N> {
    let mut s = Settings::with_nominals(method, 1e-6, nominals);
    s.max_steps = 2_000_000;
    s
}

/// Integrates to `t_end` in communication steps of `h`. Every step either succeeds with a finite
/// state and finite outputs, or fails; a failure ends the run. Returns the final time reached and
/// the error, if any.
fn run<const N: usize, S: StageModel<N>>(
    sys: &S,
    x0: SVector<f64, N>,
    method: Method,
    t_end: f64,
    h: f64,
    what: &str,
) -> (Integrator<N>, Option<SolverError>) {
    let mut it = Integrator::new(settings(method, &sys.state_nominals()), 0.0, x0);
    let n = (t_end / h).round() as u64;
    for k in 1..=n {
        let t = k as f64 * h;
        match it.integrate_to(sys, t) {
            Ok(()) => {
                let x = it.state();
                assert!(
                    finite(&x),
                    "{what}: Ok with non-finite state {x:?} at t = {t}"
                );
                assert_eq!(it.t(), t, "{what}: integrate_to did not land on t_end");
                let o = sys.outputs(t, &x);
                for (name, v) in [
                    ("r_ref", o.r_ref),
                    ("e", o.e),
                    ("e_dot", o.e_dot),
                    ("e_b", o.e_b),
                    ("F_friction", o.f_friction),
                    ("F_FI", o.f_fi),
                    ("F_control", o.f_control),
                ] {
                    assert!(v.is_finite(), "{what}: output {name} = {v} at t = {t}");
                }
            }
            Err(e) => {
                assert!(
                    finite(&it.state()),
                    "{what}: error {e} left a non-finite state"
                );
                return (it, Some(e));
            }
        }
    }
    (it, None)
}

fn alpha(p: Params) -> Alpha {
    Alpha::new(p, Options::default())
}

fn beta(p: Params) -> Beta {
    Beta::new(p, Options::default())
}

// ---------------------------------------------------------------- velocity exactly zero

#[test]
fn rhs_and_jacobian_are_finite_and_continuous_at_zero_velocity() {
    let p = Params::default();
    let a = alpha(p);
    let b = beta(p);
    let zmax = p.f_s / p.sigma_0;
    for z in [0.0, -0.0, zmax, -zmax, 0.3 * zmax, 1e-300] {
        for v in [0.0, -0.0] {
            let xa = SVector::<f64, 4>::new(1e-4, v, z, -2e-6);
            let fa = a.rhs(0.1, &xa);
            assert!(finite(&fa) && a.jacobian(0.1, &xa).iter().all(|e| e.is_finite()));
            // At v = 0 exactly, a_z(0) = 0, so z' = 0 and f_f = sigma_0 z (paper's definitions).
            assert_eq!(fa[2], 0.0, "z' at v = {v}, z = {z}");
            let want = alpha_rhs_ref(&p, 0.1, [1e-4, v, z, -2e-6]);
            for k in 0..4 {
                let tol = 1e-12 * want[k].abs().max(1e-300);
                assert!((fa[k] - want[k]).abs() <= tol, "alpha rhs[{k}] at v = {v}");
            }
            let xb = SVector::<f64, 6>::from([1e-4, 1.1e-4, 1e-3, v, z, -2e-6]);
            assert!(finite(&b.rhs(0.1, &xb)) && b.jacobian(0.1, &xb).iter().all(|e| e.is_finite()));
            // Continuity: the right-hand side at +-tiny velocities tends to the value at zero.
            for tiny in [f64::MIN_POSITIVE / 16.0, 1e-300, 1e-200, 1e-100] {
                for s in [1.0, -1.0] {
                    let xt = SVector::<f64, 4>::new(1e-4, s * tiny, z, -2e-6);
                    let ft = a.rhs(0.1, &xt);
                    for k in 0..4 {
                        let d = (ft[k] - fa[k]).abs();
                        assert!(
                            d <= 1e-9 * (1.0 + fa[k].abs()),
                            "rhs[{k}] jumps by {d} between v = 0 and v = {}",
                            s * tiny
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn velocity_crossing_zero_stays_finite_and_bristle_stays_bounded() {
    // The stage moves forward at 10 mm/s while the ramp runs backwards at 10 mm/s: the velocity
    // must cross zero (and the controller reverses the stage). LuGre invariant (Modeling section):
    // if |z(0)| <= f_S/sigma_0 then |z(t)| <= max g = f_S/sigma_0 for all t.
    for &method in &Method::ALL {
        let p = Params {
            v_r: -0.01,
            ..Params::default()
        };
        let a = alpha(p);
        let x0 = SVector::<f64, 4>::new(0.0, 0.01, 0.0, 0.0);
        let mut it = Integrator::new(settings(method, &a.state_nominals()), 0.0, x0);
        let zmax = p.f_s / p.sigma_0;
        let (mut crossed, mut v_prev) = (false, x0[1]);
        for k in 1..=300 {
            let t = k as f64 * 1e-3;
            it.integrate_to(&a, t).unwrap();
            let x = it.state();
            assert!(finite(&x), "{method:?}: {x:?}");
            assert!(
                x[2].abs() <= zmax * (1.0 + 1e-6),
                "{method:?}: z = {}",
                x[2]
            );
            crossed |= v_prev > 0.0 && x[1] <= 0.0;
            v_prev = x[1];
        }
        assert!(crossed, "{method:?}: the velocity never crossed zero");
        assert!(it.state()[1] < 0.0, "{method:?}: the stage did not reverse");

        // Plant only, no force: friction stops the body; velocity decays through zero.
        let plant = Alpha::new(
            p,
            Options {
                use_internal_controller: false,
                ..Options::default()
            },
        );
        let (it, err) = run(&plant, x0, method, 0.2, 1e-3, "plant coasting to rest");
        assert!(err.is_none(), "{method:?}: {err:?}");
        let x = it.state();
        assert!(x[2].abs() <= zmax * (1.0 + 1e-6));
        // Energy: the body cannot end faster than it started (friction is dissipative).
        assert!(x[1].abs() < 0.01, "{method:?}: v = {}", x[1]);
    }
}

// ---------------------------------------------------------------- v_r = 0, pure sticking

#[test]
fn zero_ramp_velocity_has_no_slipping_equilibrium() {
    for v_r in [0.0, -0.0] {
        let p = Params {
            v_r,
            ..Params::default()
        };
        for sys in [System::Alpha, System::Beta] {
            let err = analysis::linear_stability(sys, &p).unwrap_err();
            assert!(
                matches!(err, AnalysisError::NoSlippingEquilibrium { .. }),
                "{sys:?}: {err:?}"
            );
            assert!(!err.to_string().is_empty());
            assert!(analysis::equilibrium_jacobian(sys, &p).is_err());
        }
        assert!(analysis::alpha_equilibrium(&p).is_err());
        assert!(analysis::beta_equilibrium(&p).is_err());
        // The steady friction of a sticking stage is zero, not NaN: h(0) = sgn(0) g(0) = 0.
        assert_eq!(analysis::steady_friction(&p), 0.0);
    }
}

#[test]
fn zero_ramp_velocity_keeps_the_stage_exactly_at_rest() {
    // x = 0 is a fixed point of both systems when r = 0: every term of the right-hand side is zero.
    let p = Params {
        v_r: 0.0,
        ..Params::default()
    };
    for &method in &Method::ALL {
        let (it, err) = run(
            &alpha(p),
            SVector::zeros(),
            method,
            0.5,
            1e-3,
            "alpha v_r=0",
        );
        assert!(err.is_none());
        assert_eq!(it.state(), SVector::<f64, 4>::zeros(), "{method:?}");
        let (it, err) = run(&beta(p), SVector::zeros(), method, 0.5, 1e-3, "beta v_r=0");
        assert!(err.is_none());
        assert_eq!(it.state(), SVector::<f64, 6>::zeros(), "{method:?}");
    }
}

#[test]
fn tiny_and_negative_ramp_velocities_are_finite_and_mirror_symmetric() {
    // The equations are odd in (q, v, z, e_int): the Jacobian at the -v_r equilibrium equals the
    // one at +v_r, so the eigenvalues are identical.
    for v_r in [1e-300, 1e-12, 1e-6, 0.01, 0.3, 10.0] {
        for sys in [System::Alpha, System::Beta] {
            let p = Params {
                v_r,
                ..Params::default()
            };
            let m = Params { v_r: -v_r, ..p };
            let sp = analysis::linear_stability(sys, &p).unwrap();
            let sm = analysis::linear_stability(sys, &m).unwrap();
            assert!(sp.lambda_max.is_finite(), "{sys:?} v_r = {v_r}");
            assert!(sp
                .eigenvalues
                .iter()
                .all(|c| c.re.is_finite() && c.im.is_finite()));
            assert_eq!(sp.stable, sm.stable, "{sys:?} v_r = {v_r}");
            let scale = sp.eigenvalues.iter().map(|c| c.norm()).fold(1.0, f64::max);
            for (a, b) in sp.eigenvalues.iter().zip(&sm.eigenvalues) {
                assert!(
                    (a - b).norm() <= 1e-9 * scale,
                    "{sys:?} v_r = {v_r}: {a} vs {b}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- k_i = 0, c_FI = 0

/// Characteristic cubic of alpha under PD control at the slipping equilibrium, written from the
/// paper's linearization with the LuGre partial derivatives taken by hand (not from the crate).
fn alpha_pd_cubic(p: &Params) -> [f64; 3] {
    let v = p.v_r;
    let g = g_ref(p, v);
    let a = v.abs() / g; // -dz'/dz
    let e = (-(v / p.v_s).powi(2)).exp();
    let dg_dv = -2.0 * v / (p.v_s * p.v_s) * (p.f_s - p.f_c) * e / p.sigma_0;
    let da_dv = v.signum() / g - v.abs() * dg_dv / (g * g);
    let z = v.signum() * g; // h(v_r)
    let b = 1.0 - z * da_dv; // dz'/dv
    let f_v = p.sigma_1 * b + p.sigma_2;
    let f_z = p.sigma_0 - p.sigma_1 * a;
    let m = p.m_t + p.m_b;
    let d = (p.k_d + f_v) / m;
    [d + a, d * a + b * f_z / m + p.k_p / m, p.k_p * a / m]
}

#[test]
fn pd_control_reduces_alpha_to_the_routh_hurwitz_cubic() {
    let mut rng = Rng::new(hard_common::seed());
    let mut verdicts = [0usize; 2];
    for _ in 0..300 {
        let p = Params {
            k_i: 0.0,
            k_p: rng.log_uniform(1e2, 1e6),
            k_d: rng.log_uniform(1e-1, 1e4),
            v_r: rng.log_uniform(1e-4, 0.1) * if rng.chance(0.5) { 1.0 } else { -1.0 },
            sigma_1: rng.uniform(0.0, 500.0),
            ..Params::default()
        };
        let s = analysis::linear_stability(System::Alpha, &p).unwrap();
        assert_eq!(
            s.eigenvalues.len(),
            3,
            "k_i = 0 leaves the integral state out"
        );
        let [b1, b2, b3] = alpha_pd_cubic(&p);
        for l in &s.eigenvalues {
            let r: Complex<f64> = l * l * l + l * l * b1 + l * b2 + b3;
            let scale = l.norm().powi(3) + b1 * l.norm_sqr() + b2.abs() * l.norm() + b3.abs();
            assert!(r.norm() <= 1e-8 * scale, "{p:?}: residual {r} at {l}");
        }
        let routh = b1 > 0.0 && b3 > 0.0 && b1 * b2 > b3;
        // Away from the boundary the numerical verdict must agree with Routh-Hurwitz.
        if (b1 * b2 - b3).abs() > 1e-6 * (b1 * b2).abs() {
            assert_eq!(s.stable, routh, "{p:?}");
        }
        verdicts[routh as usize] += 1;
    }
    assert!(
        verdicts[0] > 0 && verdicts[1] > 0,
        "both verdicts sampled: {verdicts:?}"
    );
}

#[test]
fn pd_control_settles_at_the_closed_form_tracking_error() {
    // PD only: at the slipping equilibrium the controller carries the steady friction,
    // k_p e = -f_f0 with f_f0 = f_C + (f_S - f_C) exp(-(v_r/v_s)^2) + sigma_2 v_r.
    let p = Params {
        k_i: 0.0,
        ..Params::default()
    };
    assert!(
        analysis::linear_stability(System::Alpha, &p)
            .unwrap()
            .stable
    );
    let f0 = p.f_c + (p.f_s - p.f_c) * (-(p.v_r / p.v_s).powi(2)).exp() + p.sigma_2 * p.v_r;
    let e_star = -f0 / p.k_p;
    let a = alpha(p);
    let (it, err) = run(&a, SVector::zeros(), Method::Auto, 1.0, 1e-2, "PD alpha");
    assert!(err.is_none(), "{err:?}");
    let x = it.state();
    let e = a.outputs(it.t(), &x).e;
    assert!(
        (e - e_star).abs() <= 1e-3 * e_star.abs(),
        "e = {e}, want {e_star}"
    );
    // The integral state still integrates e (it is a state of the model), but has no effect.
    assert!(x[3].is_finite());

    // k_p = 0 as well: nothing balances friction; the analysis says so instead of dividing by 0.
    let q = Params { k_p: 0.0, ..p };
    for sys in [System::Alpha, System::Beta] {
        assert_eq!(
            analysis::linear_stability(sys, &q).unwrap_err(),
            AnalysisError::NoEquilibriumWithoutStiffness
        );
    }
}

#[test]
fn undamped_isolator_is_finite_and_stiff_isolator_approaches_alpha() {
    for k_i in [0.0, 1e6] {
        let p = Params {
            c_fi: 0.0,
            k_i,
            ..Params::default()
        };
        let s = analysis::linear_stability(System::Beta, &p).unwrap();
        assert!(s.lambda_max.is_finite());
        assert!(s
            .eigenvalues
            .iter()
            .all(|c| c.re.is_finite() && c.im.is_finite()));
        let (_, err) = run(
            &beta(p),
            SVector::zeros(),
            Method::Auto,
            0.2,
            1e-3,
            "c_FI = 0",
        );
        assert!(err.is_none(), "{err:?}");
    }
    // Limit check (docs/MODEL.md): as k_FI and c_FI grow together, beta's slow eigenvalues approach
    // alpha's. The distance of alpha's dominant eigenvalue to beta's nearest must shrink.
    let p = Params::default();
    let la = analysis::linear_stability(System::Alpha, &p)
        .unwrap()
        .eigenvalues[0];
    let mut last = f64::INFINITY;
    for mu in [1.0, 1e2, 1e4, 1e6] {
        let q = Params {
            k_fi: p.k_fi * mu,
            c_fi: p.c_fi * mu,
            ..p
        };
        let sb = analysis::linear_stability(System::Beta, &q).unwrap();
        let d = sb
            .eigenvalues
            .iter()
            .map(|l| (l - la).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d < last,
            "mu = {mu}: distance {d} did not shrink from {last}"
        );
        last = d;
    }
    assert!(
        last <= 1e-2 * la.norm(),
        "distance {last} vs |lambda| {}",
        la.norm()
    );
}

// ---------------------------------------------------------------- extreme parameter values

/// Parameter sets at the edges of the allowed ranges (Params::validate accepts each).
fn extreme_sets() -> Vec<(&'static str, Params)> {
    let d = Params::default();
    vec![
        ("sigma_0 = 1e9", Params { sigma_0: 1e9, ..d }),
        ("sigma_0 = 1e2", Params { sigma_0: 1e2, ..d }),
        (
            "masses 1e-3",
            Params {
                m_t: 1e-3,
                m_b: 1e-3,
                ..d
            },
        ),
        (
            "masses 1e3",
            Params {
                m_t: 1e3,
                m_b: 1e3,
                ..d
            },
        ),
        (
            "m_t 1e-3, m_b 1e3",
            Params {
                m_t: 1e-3,
                m_b: 1e3,
                ..d
            },
        ),
        ("v_s = 1e-6", Params { v_s: 1e-6, ..d }),
        ("v_s = 1e3", Params { v_s: 1e3, ..d }),
        ("v_s = 1e-200", Params { v_s: 1e-200, ..d }),
        ("f_S = f_C", Params { f_s: 5.1, ..d }),
        (
            "tiny friction",
            Params {
                f_s: 1e-9,
                f_c: 1e-9,
                ..d
            },
        ),
        (
            "huge friction",
            Params {
                f_s: 1e6,
                f_c: 1e5,
                ..d
            },
        ),
        (
            "sigma_1 = sigma_2 = 0",
            Params {
                sigma_1: 0.0,
                sigma_2: 0.0,
                ..d
            },
        ),
        ("sigma_1 = 1e5", Params { sigma_1: 1e5, ..d }),
        (
            "all gains 0",
            Params {
                k_p: 0.0,
                k_i: 0.0,
                k_d: 0.0,
                ..d
            },
        ),
        (
            "huge gains",
            Params {
                k_p: 1e9,
                k_i: 1e12,
                k_d: 1e6,
                ..d
            },
        ),
        ("k_FI = 1e-6", Params { k_fi: 1e-6, ..d }),
        (
            "k_FI = 1e9, c_FI = 1e5",
            Params {
                k_fi: 1e9,
                c_fi: 1e5,
                ..d
            },
        ),
        ("v_r = 1e3", Params { v_r: 1e3, ..d }),
    ]
}

#[test]
fn extreme_parameters_give_finite_model_values() {
    let mut rng = Rng::new(hard_common::seed() ^ 1);
    for (name, p) in extreme_sets() {
        p.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let (a, b) = (alpha(p), beta(p));
        let zmax = p.f_s / p.sigma_0;
        for _ in 0..200 {
            let v = match rng.below(4) {
                0 => 0.0,
                1 => rng.uniform(-1.0, 1.0) * p.v_s,
                2 => rng.uniform(-1.0, 1.0) * 10.0 * p.v_r.abs(),
                _ => rng.uniform(-1.0, 1.0),
            };
            let z = rng.uniform(-1.0, 1.0) * zmax;
            let xa =
                SVector::<f64, 4>::new(rng.uniform(-1e-3, 1e-3), v, z, rng.uniform(-1e-3, 1e-3));
            let xb = SVector::<f64, 6>::from([xa[0], xa[0] * 1.01, 0.5 * v, v, z, xa[3]]);
            let t = rng.uniform(0.0, 2.0);
            assert!(finite(&a.rhs(t, &xa)), "{name}: alpha rhs at {xa:?}");
            assert!(finite(&b.rhs(t, &xb)), "{name}: beta rhs at {xb:?}");
            assert!(
                a.jacobian(t, &xa).iter().all(|e| e.is_finite()),
                "{name}: alpha J at {xa:?}"
            );
            assert!(
                b.jacobian(t, &xb).iter().all(|e| e.is_finite()),
                "{name}: beta J at {xb:?}"
            );
        }
        for sys in [System::Alpha, System::Beta] {
            match analysis::linear_stability(sys, &p) {
                Ok(s) => {
                    assert!(s.lambda_max.is_finite(), "{name} {sys:?}: {s:?}");
                    assert_eq!(s.stable, s.lambda_max < 0.0);
                }
                Err(e) => assert!(
                    matches!(
                        e,
                        AnalysisError::NoEquilibriumWithoutStiffness
                            | AnalysisError::NumericalFailure { .. }
                    ),
                    "{name} {sys:?}: unexpected {e:?}"
                ),
            }
        }
    }
}

#[test]
fn extreme_parameters_simulate_or_fail_cleanly() {
    let mut failures = Vec::new();
    for (name, p) in extreme_sets() {
        for &method in &[Method::Auto, Method::Implicit] {
            let (ita, ea) = run(&alpha(p), SVector::zeros(), method, 0.05, 1e-3, name);
            let (itb, eb) = run(&beta(p), SVector::zeros(), method, 0.05, 1e-3, name);
            for (sys, it, e) in [("alpha", ita.t(), ea), ("beta", itb.t(), eb)] {
                if let Some(e) = e {
                    failures.push(format!(
                        "{name} / {sys} / {method:?}: {e} (reached t = {it})"
                    ));
                }
            }
        }
    }
    // Failing is allowed (a clean error); which cases fail is printed for the reliability report.
    println!(
        "extreme parameter runs that stopped with an error: {}",
        failures.len()
    );
    for f in &failures {
        println!("  {f}");
    }
}

#[test]
fn external_reference_with_exactly_zero_and_infinite_inputs_is_handled() {
    // Inputs at the edge: a held zero reference (the stage sticks), then an infinite input must
    // give an error from the integrator, not an Ok with NaN.
    let opts = Options {
        reference_source: ReferenceSource::External,
        ..Options::default()
    };
    let mut a = Alpha::new(Params::default(), opts);
    a.input = InputSignal::constant(Inputs::default());
    let (it, err) = run(
        &a,
        SVector::zeros(),
        Method::Auto,
        0.1,
        1e-3,
        "zero reference",
    );
    assert!(err.is_none());
    assert_eq!(it.state(), SVector::<f64, 4>::zeros());
    for bad in [f64::INFINITY, f64::NAN, f64::MAX] {
        a.input = InputSignal::constant(Inputs {
            f_ext: bad,
            ..Inputs::default()
        });
        let mut it = Integrator::new(
            settings(Method::Auto, &a.state_nominals()),
            0.0,
            SVector::zeros(),
        );
        match it.integrate_to(&a, 1e-3) {
            Ok(()) => assert!(
                finite(&it.state()),
                "F_ext = {bad}: Ok with {:?}",
                it.state()
            ),
            Err(_) => assert!(finite(&it.state())),
        }
    }
}

#[test]
fn analysis_of_overflowing_parameters_ends_with_a_verdict_or_an_error() {
    // Valid (finite, in range) but extreme values used to make the eigenvalue iteration loop
    // forever or return NaN. Each call must end within seconds with finite numbers or an error.
    let d = Params::default();
    let sub = f64::MIN_POSITIVE / 8.0;
    let mut cases = vec![];
    for name in motion_stage::model::PARAMS.map(|s| s.name) {
        for x in [sub, 1e-150, 1e150, 1e300, f64::MAX] {
            let mut p = d;
            p.set(name, x).unwrap();
            if p.validate().is_ok() {
                cases.push((name, x, p));
            }
        }
    }
    let n = cases.len();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for (name, x, p) in cases {
            for sys in [System::Alpha, System::Beta] {
                let r = analysis::linear_stability(sys, &p);
                tx.send((name, x, sys, r.map(|s| s.lambda_max))).unwrap();
            }
        }
    });
    let mut errors = 0;
    for _ in 0..2 * n {
        let (name, x, sys, r) = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("linear_stability did not return within 20 s");
        match r {
            Ok(l) => assert!(l.is_finite(), "{name} = {x:e} {sys:?}: lambda_max {l}"),
            Err(_) => errors += 1,
        }
    }
    println!(
        "extreme analysis cases: {} runs, {errors} ended with an error",
        2 * n
    );
}
