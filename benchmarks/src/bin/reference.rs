//! The tight reference of every scenario: our implicit method at rtol 1e-11
//! (atol = 1e-11 * nominal), sampled on the 1 ms output grid, written to
//! `target/bench/reference/<scenario>.f64` with its statistics in `results/reference.json`.

use benchmarks::{load_config, out_dir, Record, Scenario};
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::solver::{Integrator, Method, Settings};
use std::time::Instant;

const RTOL: f64 = 1e-11;

fn reference<const N: usize>(sc: &Scenario, h: f64) -> Record
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let mut settings = Settings::with_nominals(Method::Implicit, RTOL, &stage.state_nominals());
    settings.max_steps = u64::MAX;
    let mut integ = Integrator::new(settings, 0.0, nalgebra::SVector::zeros());
    let n = sc.n_intervals(h);
    let mut out: Vec<f64> = integ.state().as_slice().to_vec();
    let sys = stage.prepared();
    let t0 = Instant::now();
    for k in 1..=n {
        let t = if k == n { sc.t_end } else { k as f64 * h };
        integ
            .integrate_to(&sys, t)
            .unwrap_or_else(|e| panic!("reference {} failed: {e}", sc.name));
        out.extend_from_slice(integ.state().as_slice());
    }
    let secs = t0.elapsed().as_secs_f64();
    let dir = out_dir().join("reference");
    std::fs::create_dir_all(&dir).expect("reference dir");
    let path = dir.join(format!("{}.f64", sc.name));
    let bytes: Vec<u8> = out.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&path, bytes).expect("write reference");
    let st = integ.stats();
    eprintln!("  reference {}: {} steps, {:.2} s", sc.name, st.steps, secs);
    Record {
        group: "ref".into(),
        runner: format!("Rust API {} rtol {RTOL:e}", Method::Implicit.name()),
        scenario: sc.name.clone(),
        rtol: RTOL,
        h_out: h,
        times: vec![secs],
        median_s: secs,
        traj: Some(path.to_string_lossy().into_owned()),
        n_out: n + 1,
        n_states: N,
        steps: Some(st.steps),
        rhs_evals: Some(st.rhs_evals),
        jac_evals: Some(st.jacobian_evals),
        note: String::new(),
        end_interleaved_s: None,
    }
}

fn main() {
    let cfg = load_config();
    let recs: Vec<Record> = cfg
        .scenarios
        .iter()
        .map(|sc| match sc.system.as_str() {
            "alpha" => reference::<4>(sc, cfg.output_step),
            _ => reference::<6>(sc, cfg.output_step),
        })
        .collect();
    benchmarks::write_results("reference", &recs);
}
