//! The integrators on the paper's closed loops: default runs and the limit cycle of Systems alpha
//! and beta against a tight run of the other method and against SciPy (tests/data, made by
//! make_reference.py from the paper's equations), and the stiff bristle case.

use motion_stage::model::params::Params;
use motion_stage::model::stage::{Alpha, Beta, Stage, StageModel};
use motion_stage::ode::OdeSystem;
use motion_stage::solver::{Integrator, Method, Settings, Stats};
use nalgebra::SVector;

const T_END: f64 = 2.0;
const SAMPLES: usize = 2000;

fn limit_cycle() -> Params {
    Params {
        k_p: 6.5e5,
        k_i: 1e6,
        k_d: 20.0,
        ..Params::default()
    }
}

fn stiff() -> Params {
    Params {
        sigma_0: 2.2e8,
        sigma_1: 2370.0,
        ..Params::default()
    }
}

fn stage<const N: usize>(p: Params) -> Stage<N> {
    Stage::new(p, Default::default())
}

/// An integrator at rtol 1e-6 (the FMU's default) from rest at the origin.
fn at_rest<const N: usize>(sys: &Stage<N>, method: Method) -> Integrator<N>
where
    Stage<N>: StageModel<N>,
{
    let s = Settings::with_nominals(method, 1e-6, &sys.state_nominals());
    Integrator::new(s, 0.0, SVector::zeros())
}

/// States at `t = i * 1 ms`, `i = 0..=SAMPLES`, from rest at the origin, one call per sample.
fn run<const N: usize>(
    sys: &Stage<N>,
    method: Method,
    rtol: f64,
    invalidate_every: usize,
) -> (Vec<SVector<f64, N>>, Stats)
where
    Stage<N>: StageModel<N>,
{
    let s = Settings::with_nominals(method, rtol, &sys.state_nominals());
    let mut ig = Integrator::new(s, 0.0, SVector::zeros());
    let mut out = vec![ig.state()];
    for i in 1..=SAMPLES {
        ig.integrate_to(sys, T_END * i as f64 / SAMPLES as f64)
            .unwrap();
        out.push(ig.state());
        if invalidate_every > 0 && i % invalidate_every == 0 {
            ig.invalidate();
        }
    }
    (out, ig.stats())
}

/// The SciPy reference: rows `t, x_0 .. x_{N-1}` every 1 ms.
fn scipy<const N: usize>(name: &str) -> Vec<SVector<f64, N>> {
    let path = format!("{}/tests/data/scipy_{name}.csv", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let rows: Vec<SVector<f64, N>> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('t'))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            assert_eq!(v.len(), N + 1);
            SVector::from_fn(|i, _| v[i + 1])
        })
        .collect();
    assert_eq!(rows.len(), SAMPLES + 1);
    rows
}

/// Largest deviation over all samples and components, each component relative to the range of
/// its reference signal.
fn deviation<const N: usize>(a: &[SVector<f64, N>], reference: &[SVector<f64, N>]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..N {
        let lo = reference.iter().map(|x| x[i]).fold(f64::INFINITY, f64::min);
        let hi = reference
            .iter()
            .map(|x| x[i])
            .fold(f64::NEG_INFINITY, f64::max);
        let range = hi - lo;
        assert!(range > 0.0);
        for (x, r) in a.iter().zip(reference) {
            worst = worst.max((x[i] - r[i]).abs() / range);
        }
    }
    worst
}

fn check_case<const N: usize>(name: &str, p: Params, factor: f64)
where
    Stage<N>: StageModel<N>,
{
    let sys = stage::<N>(p);
    let sp = scipy::<N>(name);
    let (ref_explicit, _) = run(&sys, Method::Explicit, 1e-11, 0);
    let (ref_implicit, _) = run(&sys, Method::Implicit, 1e-11, 0);
    // The two tight references and SciPy agree far below the smallest bound tested.
    let ref_bound = factor * 1e-8 / 5.0;
    let d = deviation(&ref_explicit, &sp);
    assert!(d < ref_bound, "{name}: dopri5 1e-11 vs scipy {d:e}");
    let d = deviation(&ref_implicit, &sp);
    assert!(d < ref_bound, "{name}: rodas5p 1e-11 vs scipy {d:e}");
    let mut failures = Vec::new();
    for rtol in [1e-6, 1e-8] {
        let bound = factor * rtol;
        for method in [Method::Auto, Method::Explicit, Method::Implicit] {
            let (xs, st) = run(&sys, method, rtol, 0);
            let others: &[(&str, &[SVector<f64, N>])] = match method {
                Method::Explicit => &[("rodas5p 1e-11", &ref_implicit)],
                Method::Implicit => &[("dopri5 1e-11", &ref_explicit)],
                Method::Auto => &[
                    ("dopri5 1e-11", &ref_explicit),
                    ("rodas5p 1e-11", &ref_implicit),
                ],
            };
            for (what, r) in others.iter().chain([("scipy", &sp[..])].iter()) {
                let d = deviation(&xs, r);
                eprintln!(
                    "{name} {method:?} rtol {rtol:e} vs {what}: {:.2} x rtol",
                    d / rtol
                );
                if d >= bound {
                    failures.push(format!(
                        "{method:?} rtol {rtol:e} vs {what}: {:.2} x rtol",
                        d / rtol
                    ));
                }
            }
            eprintln!("  {st:?}");
        }
        // A run restarted every 10 ms from a served point (as after input changes).
        let (xs, _) = run(&sys, Method::Auto, rtol, 10);
        let d = deviation(&xs, &sp);
        eprintln!(
            "{name} Auto invalidated every 10 ms, rtol {rtol:e} vs scipy: {:.2} x rtol",
            d / rtol
        );
        if d >= bound {
            failures.push(format!(
                "Auto invalidated rtol {rtol:e}: {:.2} x rtol",
                d / rtol
            ));
        }
    }
    assert!(failures.is_empty(), "{name}: {failures:#?}");
}

#[test]
fn alpha_default() {
    check_case::<4>("alpha_default", Params::default(), 10.0);
}

#[test]
fn beta_default() {
    check_case::<6>("beta_default", Params::default(), 10.0);
}

#[test]
fn alpha_limit_cycle() {
    check_case::<4>("alpha_limit_cycle", limit_cycle(), 100.0);
}

/// Rodas5P alone is the weak run here: its phase error after 2 s is 80 to 106 x rtol at rtol
/// 1e-6 (over rtol changed by 0.1 % steps, and for each rounding of its controller), which the
/// bound must cover; DOPRI5 and auto stay below 6 x rtol.
#[test]
fn beta_limit_cycle() {
    check_case::<6>("beta_limit_cycle", limit_cycle(), 120.0);
}

fn run_stiff(method: Method) -> (SVector<f64, 6>, Stats) {
    let sys: Beta = stage(stiff());
    let mut ig = at_rest(&sys, method);
    ig.integrate_to(&sys, 0.5).unwrap();
    (ig.state(), ig.stats())
}

#[test]
fn stiff_bristles() {
    let sys: Beta = stage(stiff());
    let nominal = sys.state_nominals();
    let (x_auto, st_auto) = run_stiff(Method::Auto);
    let (x_impl, st_impl) = run_stiff(Method::Implicit);
    let (x_expl, st_expl) = run_stiff(Method::Explicit);
    eprintln!("auto {st_auto:?}\nimplicit {st_impl:?}\nexplicit {st_expl:?}");
    assert!(st_auto.steps <= 3000, "{st_auto:?}");
    assert!(st_impl.steps <= 3000, "{st_impl:?}");
    assert!(st_expl.steps >= 20_000, "{st_expl:?}");
    assert!(st_auto.method_switches >= 1 && st_auto.implicit_steps > st_auto.steps / 2);
    // All three agree within a few tolerances of the nominal magnitudes.
    for (a, b) in [(&x_auto, &x_impl), (&x_auto, &x_expl)] {
        let d = (a - b).component_div(&nominal).amax();
        assert!(d < 1e-4, "{d:e}: {a} vs {b}");
    }
}

/// The same stiff case for System alpha and at the defaults: auto spends most steps implicit
/// once the stage slips steadily.
#[test]
fn auto_goes_implicit_in_steady_slip() {
    let sys: Alpha = stage(Params::default());
    let mut ig = at_rest(&sys, Method::Auto);
    ig.integrate_to(&sys, 10.0).unwrap();
    let st = ig.stats();
    eprintln!("alpha 10 s auto: {st:?}");
    assert_eq!(ig.active_method(), Method::Implicit);
    let mut one = at_rest(&sys, Method::Auto);
    for i in 1..=10_000u32 {
        one.integrate_to(&sys, f64::from(i) * 1e-3).unwrap();
    }
    let st1 = one.stats();
    eprintln!("alpha 10 s auto at 1 kHz: {st1:?}");
    assert!(st1.served_from_dense_output > 9_000);
    assert!(st1.rhs_evals <= st.rhs_evals + 100, "{st1:?} vs {st:?}");
    let d = (ig.state() - one.state())
        .component_div(&sys.state_nominals())
        .amax();
    assert!(d < 1e-5, "{d:e}");
}

/// System alpha at the defaults: from about 0.15 s on DOPRI5's step sits at its stability limit
/// (the bristle eigenvalue, h of about 0.9 ms); the stiffness test must see that and switch
/// soon (at 0.235 s). With the threshold at 3.25 (Hairer's), its estimates of 2.9 to 3.3 held
/// the explicit method until 0.30 s, some 100 steps longer.
#[test]
fn auto_leaves_the_stability_limited_explicit_phase_soon() {
    let sys: Alpha = stage(Params::default());
    let mut ig = at_rest(&sys, Method::Auto);
    ig.integrate_to(&sys, 0.1).unwrap();
    assert_eq!(ig.active_method(), Method::Explicit, "{:?}", ig.stats());
    ig.integrate_to(&sys, 0.25).unwrap();
    assert_eq!(ig.active_method(), Method::Implicit, "{:?}", ig.stats());
    assert_eq!(ig.stats().method_switches, 1);
}

/// The first 5 ms of the stiff alpha case: the bristles ring at some 12,000 rad/s and `v_t`
/// crosses zero every 0.27 ms, each crossing a kink of LuGre's `|v|`. Shrinking a rejected
/// crossing for an error of order h^2 retries it about once; shrinking as for order 5 took up
/// to five retries (76 rejected against 189 accepted steps).
#[test]
fn kink_crossings_are_retried_about_once() {
    let sys: Alpha = stage(stiff());
    let mut ig = at_rest(&sys, Method::Explicit);
    ig.integrate_to(&sys, 0.005).unwrap();
    let st = ig.stats();
    eprintln!("alpha stiff, 5 ms: {st:?}");
    assert!(st.steps > 150, "{st:?}");
    assert!(10 * st.rejected_steps <= 3 * st.steps, "{st:?}");
}

/// Inputs as FMI's first-order input interpolation would set them: at every 1 ms point the
/// reference becomes a new polynomial in t (`r = r_k + v_r (t - t_k)`) and the integrator is
/// invalidated. The run must match the internal ramp, which is the same reference in closed form.
#[test]
fn external_polynomial_inputs_match_the_internal_ramp() {
    use motion_stage::model::params::{Options, ReferenceSource};
    use motion_stage::model::stage::{InputSignal, Inputs};
    let p = Params::default();
    let internal: Beta = stage(p);
    let mut external: Beta = Stage::new(
        p,
        Options {
            reference_source: ReferenceSource::External,
            ..Options::default()
        },
    );
    let rtol = 1e-8;
    let s = Settings::with_nominals(Method::Auto, rtol, &internal.state_nominals());
    let mut a = Integrator::new(s, 0.0, SVector::zeros());
    let mut b = Integrator::new(s, 0.0, SVector::zeros());
    let mut worst: f64 = 0.0;
    for i in 1..=500u32 {
        let (t0, t1) = (f64::from(i - 1) * 1e-3, f64::from(i) * 1e-3);
        external.input = InputSignal {
            t0,
            value: Inputs {
                r: p.v_r * t0,
                r_dot: p.v_r,
                r_ddot: 0.0,
                f_ext: 0.0,
            },
            slope: Inputs {
                r: p.v_r,
                ..Inputs::default()
            },
        };
        b.invalidate();
        a.integrate_to(&internal, t1).unwrap();
        b.integrate_to(&external, t1).unwrap();
        let d = (a.state() - b.state())
            .component_div(&internal.state_nominals())
            .amax();
        worst = worst.max(d);
    }
    assert!(worst < 20.0 * rtol, "{worst:e}");
    // The invalidated run stepped to every point.
    assert_eq!(b.stats().served_from_dense_output, 0);
    assert!(b.stats().steps >= 500);
}

/// An FMU state: the stage and the integrator serialized together in the middle of the stiff run
/// (implicit method active), restored, and continued bit for bit like the original.
#[test]
fn stiff_run_restored_from_json_continues_bit_for_bit() {
    let sys: Beta = stage(stiff());
    let mut a = at_rest(&sys, Method::Auto);
    for i in 1..=100u32 {
        a.integrate_to(&sys, f64::from(i) * 1e-3).unwrap();
    }
    assert_eq!(a.active_method(), Method::Implicit);
    let json = serde_json::to_string(&(&sys, &a)).unwrap();
    let (sys_b, mut b): (Beta, Integrator<6>) = serde_json::from_str(&json).unwrap();
    assert_eq!(sys_b, sys);
    for i in 101..=500u32 {
        let t = f64::from(i) * 1e-3;
        a.integrate_to(&sys, t).unwrap();
        b.integrate_to(&sys_b, t).unwrap();
        for (xa, xb) in a.state().iter().zip(b.state().iter()) {
            assert_eq!(xa.to_bits(), xb.to_bits(), "t = {t}");
        }
    }
    assert_eq!(a.stats(), b.stats());
    assert!(a.stats().method_switches >= 1);
}

/// The run of `run` with any system of the stage's size (the stage itself or its prepared form).
fn run_system<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    nominals: &SVector<f64, N>,
    method: Method,
) -> (Vec<SVector<f64, N>>, Stats) {
    let s = Settings::with_nominals(method, 1e-6, nominals);
    let mut ig = Integrator::new(s, 0.0, SVector::zeros());
    let mut out = vec![ig.state()];
    for i in 1..=SAMPLES / 4 {
        ig.integrate_to(sys, T_END * i as f64 / (SAMPLES / 4) as f64)
            .unwrap();
        out.push(ig.state());
    }
    (out, ig.stats())
}

fn same_bits<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(a, b)| a.to_bits() == b.to_bits())
}

/// `Stage::prepared` (the reciprocals of the right-hand side worked out once, what the FMU
/// integrates) is the stage bit for bit: the right-hand side at states on both sides of the
/// kink, with a subnormal `v_s` too (no finite reciprocal), and whole runs of every method.
fn check_prepared<const N: usize>()
where
    Stage<N>: StageModel<N>,
{
    let tiny_v_s = Params {
        v_s: 1e-310,
        ..Params::default()
    };
    for p in [Params::default(), limit_cycle(), stiff(), tiny_v_s] {
        let sys = stage::<N>(p);
        let prepared = sys.prepared();
        for k in 0..200 {
            let s = (k as f64 - 100.0) * 1e-3;
            let x =
                SVector::<f64, N>::from_fn(|i, _| s * (1.0 + i as f64) * 0.37f64.powi(i as i32));
            let t = k as f64 * 1e-2;
            let (a, b) = (sys.rhs(t, &x), prepared.rhs(t, &x));
            assert!(
                same_bits(&a, &b),
                "rhs at t = {t}, x = {x:?}: {a:?} from the stage, {b:?} prepared"
            );
        }
    }
    for p in [Params::default(), limit_cycle(), stiff()] {
        let sys = stage::<N>(p);
        let nominals = sys.state_nominals();
        for method in Method::ALL {
            let (xa, sa) = run_system(&sys, &nominals, method);
            let (xb, sb) = run_system(&sys.prepared(), &nominals, method);
            assert_eq!(sa, sb, "{method:?}: statistics");
            for (i, (a, b)) in xa.iter().zip(&xb).enumerate() {
                assert!(
                    same_bits(a, b),
                    "{method:?}, sample {i}: {a:?} from the stage, {b:?} prepared"
                );
            }
        }
    }
}

#[test]
fn prepared_alpha_is_the_stage_bit_for_bit() {
    check_prepared::<4>();
}

#[test]
fn prepared_beta_is_the_stage_bit_for_bit() {
    check_prepared::<6>();
}
