//! (f) diffsol on the same equations: the model's `rhs` and analytic `jacobian` handed to
//! diffsol's closure API (`rhs_implicit` takes the Jacobian-vector product `J(x) v`), with dense
//! nalgebra matrices and LU. Solvers: BDF, ESDIRK34, TR-BDF2 (implicit) and Tsit45 (explicit).
//!
//! Run: `cargo run --release -p benchmarks --example diffsol_runs`.

use std::cell::Cell;

use benchmarks::{fmt_g, load_config, median, min_reps, save_traj, slug, time_runs, write_results};
use benchmarks::{Record, Scenario};
use diffsol::{
    DenseMatrix, MatrixCommon, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::ode::OdeSystem;
use nalgebra::SVector;

type M = NalgebraMat<f64>;
type LS = NalgebraLU<f64>;

const SOLVERS: [&str; 4] = ["bdf", "esdirk34", "tr_bdf2", "tsit45"];

struct Outcome {
    steps: u64,
    rhs: u64,
    jac_setups: u64,
    y: Vec<f64>,
}

/// Integrates with `solver`; `t_eval` empty means "to t_end only".
fn solve<const N: usize>(
    stage: &Stage<N>,
    solver: &str,
    rtol: f64,
    t_end: f64,
    t_eval: &[f64],
) -> Result<Outcome, String>
where
    Stage<N>: StageModel<N>,
{
    let rhs_calls = Cell::new(0u64);
    let atol: Vec<f64> = (stage.state_nominals() * rtol).iter().copied().collect();
    let mut problem = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol(atol)
        .h0(1e-6)
        .rhs_implicit(
            |x, _p, t, y| {
                rhs_calls.set(rhs_calls.get() + 1);
                let xs = SVector::<f64, N>::from_column_slice(x);
                y.copy_from_slice(stage.rhs(t, &xs).as_slice());
            },
            |x, _p, t, v, y| {
                let xs = SVector::<f64, N>::from_column_slice(x);
                let vs = SVector::<f64, N>::from_column_slice(v);
                y.copy_from_slice((stage.jacobian(t, &xs) * vs).as_slice());
            },
        )
        .init(|_p, _t, y| y.fill(0.0), N)
        .build()
        .expect("build diffsol problem");
    problem.ode_options.max_number_timesteps = 100_000_000;
    macro_rules! drive {
        ($s:expr) => {{
            let mut s = $s;
            let y: Vec<f64> = if t_eval.is_empty() {
                s.set_stop_time(t_end).map_err(|e| e.to_string())?;
                loop {
                    match s.step().map_err(|e| e.to_string())? {
                        OdeSolverStopReason::TstopReached => break,
                        _ => continue,
                    }
                }
                s.state().y.clone_as_vec()
            } else {
                let (ys, _) = s.solve_dense(t_eval).map_err(|e| e.to_string())?;
                let (nr, nc) = (ys.nrows(), ys.ncols());
                let mut out = Vec::with_capacity(nr * nc);
                for j in 0..nc {
                    for i in 0..nr {
                        out.push(ys.get_index(i, j));
                    }
                }
                out
            };
            let st = s.get_statistics();
            Ok(Outcome {
                steps: st.number_of_steps as u64,
                rhs: rhs_calls.get(),
                jac_setups: st.number_of_linear_solver_setups as u64,
                y,
            })
        }};
    }
    match solver {
        "bdf" => drive!(problem.bdf::<LS>().expect("bdf")),
        "esdirk34" => drive!(problem.esdirk34::<LS>().expect("esdirk34")),
        "tr_bdf2" => drive!(problem.tr_bdf2::<LS>().expect("tr_bdf2")),
        "tsit45" => drive!(problem.tsit45().expect("tsit45")),
        other => panic!("unknown solver {other}"),
    }
}

fn bench<const N: usize>(sc: &Scenario, rtols: &[f64], h_out: f64, records: &mut Vec<Record>)
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let n = sc.n_intervals(h_out);
    let t_eval: Vec<f64> = (0..=n)
        .map(|k| if k == n { sc.t_end } else { k as f64 * h_out })
        .collect();
    let only: Option<Vec<String>> = std::env::var("DIFFSOL_SOLVERS")
        .ok()
        .map(|s| s.split(',').map(String::from).collect());
    for &rtol in rtols {
        for solver in SOLVERS {
            if let Some(o) = &only {
                if !o.iter().any(|x| x == solver) {
                    continue;
                }
            }
            for (h, te) in [(0.0, &[][..]), (h_out, &t_eval[..])] {
                if let Err(e) = solve(&stage, solver, rtol, sc.t_end, te) {
                    eprintln!("  f {:18} {solver:8} rtol {rtol:e}: failed: {e}", sc.name);
                    continue;
                }
                let (times, out) =
                    time_runs(min_reps(), || solve(&stage, solver, rtol, sc.t_end, te));
                let out = out.expect("a second run succeeds like the first");
                let id = slug(&["f", &sc.name, solver, &fmt_g(rtol), &fmt_g(h)]);
                let n_out = out.y.len() / N;
                let rec = Record {
                    group: "f".into(),
                    runner: format!("diffsol {solver}"),
                    scenario: sc.name.clone(),
                    rtol,
                    h_out: h,
                    median_s: median(&times),
                    times,
                    traj: Some(save_traj(&id, &out.y)),
                    n_out,
                    n_states: N,
                    steps: Some(out.steps),
                    rhs_evals: Some(out.rhs),
                    jac_evals: Some(out.jac_setups),
                    note: "jac_evals = linear solver setups (Jacobian + LU)".into(),
                    end_interleaved_s: None,
                };
                eprintln!(
                    "  f {:18} {:8} rtol {:e} h {:e}: {:9.3} ms, {} steps, {} rhs",
                    sc.name,
                    solver,
                    rtol,
                    h,
                    rec.median_s * 1e3,
                    out.steps,
                    out.rhs
                );
                records.push(rec);
            }
        }
    }
}

fn main() {
    let cfg = load_config();
    let mut records = Vec::new();
    for sc in &cfg.scenarios {
        match sc.system.as_str() {
            "alpha" => bench::<4>(sc, cfg.diffsol_rtols(), cfg.output_step, &mut records),
            "beta" => bench::<6>(sc, cfg.diffsol_rtols(), cfg.output_step, &mut records),
            other => panic!("unknown system {other}"),
        }
    }
    write_results("f_diffsol", &records);
}
