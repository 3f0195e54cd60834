//! (a) Our integrator through the Rust API: `Integrator::integrate_to` on `Stage::prepared`, as
//! the FMU integrates.
//!
//! Per scenario, tolerance and method: one call to `t_end` (no output), and calls at every
//! output point of the 1 ms and 0.1 ms grids, copying the state out each time.
//!
//! `--serve`: reads lines `SCENARIO K [RTOL]` from stdin and answers each with the wall times
//! of `K` runs of auto to t_end only (at RTOL, default the first rtol), one line of seconds (an
//! empty line, and a message on stderr, for a request it cannot serve). The SciPy and CVODE
//! runners alternate these with their own runs, so that the ratio of the two is measured at
//! the same moments of a machine whose speed drifts.

use benchmarks::{
    fmt_g, load_config, min_reps, save_traj, slug, time_pairs, time_runs, write_results, Record,
};
use benchmarks::{median, run_grid, Scenario};
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::solver::{Integrator, Method, Settings, Stats};

type EndResult<const N: usize> = Result<(Stats, [f64; N]), String>;

fn run_end<const N: usize>(stage: &Stage<N>, settings: Settings<N>, t_end: f64) -> EndResult<N>
where
    Stage<N>: StageModel<N>,
{
    let mut integ = Integrator::new(settings, 0.0, nalgebra::SVector::zeros());
    integ
        .integrate_to(&stage.prepared(), t_end)
        .map_err(|e| e.to_string())?;
    let mut x = [0.0; N];
    x.copy_from_slice(integ.state().as_slice());
    Ok((integ.stats(), x))
}

/// A record for a run that failed: no time, the error in the note.
fn failed(mut r: Record, err: &str) -> Record {
    r.median_s = f64::NAN;
    r.times.clear();
    r.traj = None;
    r.note = format!("failed: {err}");
    r
}

fn bench<const N: usize>(sc: &Scenario, rtols: &[f64], h_out: f64, records: &mut Vec<Record>)
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let reps = min_reps();
    for &rtol in rtols {
        for method in Method::ALL {
            let settings = Settings::with_nominals(method, rtol, &stage.state_nominals());
            let base =
                |h: f64, times: Vec<f64>, stats: Stats, traj: Option<String>, n_out| Record {
                    group: "a".into(),
                    runner: format!("Rust API {}", method.name()),
                    scenario: sc.name.clone(),
                    rtol,
                    h_out: h,
                    median_s: median(&times),
                    times,
                    traj,
                    n_out,
                    n_states: N,
                    steps: Some(stats.steps),
                    rhs_evals: Some(stats.rhs_evals),
                    jac_evals: Some(stats.jacobian_evals),
                    note: format!(
                        "rejected {}, LU {}, switches {}, served from dense output {}",
                        stats.rejected_steps,
                        stats.lu_decompositions,
                        stats.method_switches,
                        stats.served_from_dense_output
                    ),
                    end_interleaved_s: None,
                };
            if let Err(e) = run_end(&stage, settings, sc.t_end) {
                eprintln!("  a {} {} rtol {rtol:e}: {e}", sc.name, method.name());
                for h in [0.0, h_out, h_out / 10.0] {
                    records.push(failed(base(h, vec![], Stats::default(), None, 0), &e));
                }
                continue;
            }
            let (times, res) = time_runs(reps, || run_end(&stage, settings, sc.t_end));
            let (stats, x_end) = res.expect("second run succeeds like the first");
            let id = slug(&["a", &sc.name, method.name(), &fmt_g(rtol), "end"]);
            let traj = save_traj(&id, &x_end);
            records.push(base(0.0, times, stats, Some(traj), 1));
            for h in [h_out, h_out / 10.0] {
                let n = sc.n_intervals(h);
                let mut buf = Vec::with_capacity((n + 1) * N);
                // Alternating with runs to t_end only: the difference of the two medians, the
                // cost of the output points, is then not the drift of the machine's speed.
                let mut res = Err(String::from("not run"));
                let (times, end_times) = time_pairs(
                    reps,
                    || res = run_grid(&stage, settings, sc.t_end, n, &mut buf),
                    || {
                        std::hint::black_box(run_end(&stage, settings, sc.t_end)).ok();
                    },
                );
                let id = slug(&["a", &sc.name, method.name(), &fmt_g(rtol), &fmt_g(h)]);
                match res {
                    Ok(stats) => {
                        let traj = save_traj(&id, &buf);
                        let mut r = base(h, times, stats, Some(traj), n + 1);
                        r.end_interleaved_s = Some(median(&end_times));
                        records.push(r);
                    }
                    Err(e) => records.push(failed(base(h, times, Stats::default(), None, 0), &e)),
                }
            }
            let r = &records[records.len() - 3..];
            eprintln!(
                "  a {:18} {:8} rtol {:e}: end {:8.3} ms, 1 ms grid {:8.3} ms, 0.1 ms grid {:8.3} ms, {} steps",
                sc.name,
                method.name(),
                rtol,
                r[0].median_s * 1e3,
                r[1].median_s * 1e3,
                r[2].median_s * 1e3,
                r[0].steps.unwrap_or(0)
            );
        }
    }
}

/// The runners of the records with the cost of one right-hand side evaluation: evaluations
/// that are independent of each other (the processor overlaps them, so this is their
/// throughput), and evaluations each at a state that depends on the one before (their latency,
/// as an integrator's stages pay it).
const RHS_ALONE: &str = "Rust API rhs alone";
const RHS_CHAINED: &str = "Rust API rhs chained";

/// The wall time of one `Stage::rhs` call, evaluated at the states of the default run (auto,
/// `rtol`) on the 1 ms grid, each batch sweeping them all a few times: the cost the solver's
/// own work per evaluation is set against. Two records, `median_s` per evaluation: the calls
/// independent ([`RHS_ALONE`]), and each call's state `x_k + 0 f_(k-1)` ([`RHS_CHAINED`]), the
/// zero hidden from the compiler, so that a call starts only when the one before has ended,
/// as a stage starts only when the slope before it is known.
fn rhs_cost<const N: usize>(sc: &Scenario, rtol: f64, h_out: f64, records: &mut Vec<Record>)
where
    Stage<N>: StageModel<N>,
{
    use motion_stage::ode::OdeSystem;
    use nalgebra::SVector;
    let stage: Stage<N> = sc.stage();
    let settings = Settings::with_nominals(Method::Auto, rtol, &stage.state_nominals());
    let n = sc.n_intervals(h_out);
    let mut buf = Vec::with_capacity((n + 1) * N);
    if run_grid(&stage, settings, sc.t_end, n, &mut buf).is_err() {
        return;
    }
    let points: Vec<(f64, SVector<f64, N>)> = buf
        .chunks_exact(N)
        .enumerate()
        .map(|(k, x)| {
            (
                k as f64 * (sc.t_end / n as f64),
                SVector::from_column_slice(x),
            )
        })
        .collect();
    let sweeps = (100_000 / points.len()).max(1);
    let calls = (sweeps * points.len()) as f64;
    let alone = || {
        let mut acc = 0.0;
        for _ in 0..sweeps {
            for (t, x) in &points {
                acc += std::hint::black_box(&stage).rhs(*t, std::hint::black_box(x))[N - 1];
            }
        }
        std::hint::black_box(acc);
    };
    let chained = || {
        let zero = std::hint::black_box(0.0);
        let mut f = SVector::<f64, N>::zeros();
        for _ in 0..sweeps {
            for (t, x) in &points {
                f = stage.rhs(*t, &(x + f * zero));
            }
        }
        std::hint::black_box(f);
    };
    for (runner, batch, how) in [
        (RHS_ALONE, &alone as &dyn Fn(), "independent"),
        (RHS_CHAINED, &chained, "chained (each at x_k + 0 f_(k-1))"),
    ] {
        batch();
        let times: Vec<f64> = (0..min_reps().max(5))
            .map(|_| {
                let t0 = std::time::Instant::now();
                batch();
                t0.elapsed().as_secs_f64() / calls
            })
            .collect();
        eprintln!(
            "  a {:18} one rhs evaluation, {how}: {:.1} ns",
            sc.name,
            median(&times) * 1e9
        );
        records.push(Record {
            group: "a".into(),
            runner: runner.into(),
            scenario: sc.name.clone(),
            rtol,
            h_out: 0.0,
            median_s: median(&times),
            times,
            traj: None,
            n_out: points.len(),
            n_states: N,
            steps: None,
            rhs_evals: Some(calls as u64),
            jac_evals: None,
            note: format!(
                "one Stage::rhs per call, {how}, at the {} states of the auto run on the {} ms grid",
                points.len(),
                h_out * 1e3
            ),
            end_interleaved_s: None,
        });
    }
}

/// Wall times of `k` default runs of `sc` (after `warm_up_s` of untimed runs).
fn default_times<const N: usize>(sc: &Scenario, rtol: f64, k: usize, warm_up_s: f64) -> Vec<f64>
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let settings = Settings::with_nominals(Method::Auto, rtol, &stage.state_nominals());
    benchmarks::time_k(k, warm_up_s, || {
        std::hint::black_box(
            run_end(&stage, settings, sc.t_end).expect("the default run succeeds"),
        );
    })
}

fn serve() {
    benchmarks::serve("rust_api --serve: SCENARIO K [RTOL]", |cfg, sc, words| {
        let k = words.first()?.parse().ok()?;
        let rtol = match words.get(1) {
            Some(r) => r.parse().ok()?,
            None => cfg.rtols[0],
        };
        match sc.system.as_str() {
            "alpha" => Some(default_times::<4>(sc, rtol, k, cfg.serve_warm_up_s)),
            "beta" => Some(default_times::<6>(sc, rtol, k, cfg.serve_warm_up_s)),
            _ => None,
        }
    });
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("--serve") {
        serve();
        return;
    }
    let cfg = load_config();
    let mut records = Vec::new();
    for sc in &cfg.scenarios {
        match sc.system.as_str() {
            "alpha" => {
                bench::<4>(sc, &cfg.rtols, cfg.output_step, &mut records);
                rhs_cost::<4>(sc, cfg.rtols[0], cfg.output_step, &mut records);
            }
            "beta" => {
                bench::<6>(sc, &cfg.rtols, cfg.output_step, &mut records);
                rhs_cost::<6>(sc, cfg.rtols[0], cfg.output_step, &mut records);
            }
            other => panic!("unknown system {other}"),
        }
    }
    write_results("a_rust_api", &records);
}
