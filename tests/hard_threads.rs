//! 64 Co-Simulation instances, alpha and beta mixed, with different gains and inputs, stepped by
//! 16 threads at once (each thread interleaving its 4 instances), against the same 64 runs done
//! one after the other on one thread: every output at every communication point must be
//! bit-identical. Instances share nothing, so any difference is shared mutable state.
//!
//! `cargo test --test hard_threads -- --nocapture`; `THREAD_STEPS` sets the steps per run.

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;
use std::sync::{Arc, Barrier};

use motion_stage as _;

const INSTANCES: usize = 64;
const THREADS: usize = 16;
const H: f64 = 1e-3;

struct Job {
    beta: bool,
    k_p: f64,
    k_d: f64,
    /// Plant-only runs are driven by an external force that changes every step.
    external_force: bool,
}

fn job(k: usize) -> Job {
    Job {
        beta: k % 2 == 1,
        k_p: 2e4 * (1.0 + 0.05 * (k / 2) as f64),
        k_d: 200.0 - 3.0 * (k % 7) as f64,
        external_force: k.is_multiple_of(5),
    }
}

/// Names of the outputs recorded at every step (present in both models).
const OUTS: [&str; 7] = ["q_t", "v_t", "z", "e_int", "e", "F_friction", "F_control"];

struct Run<'a> {
    md: &'a ModelDescription,
    fmu: Fmu,
    vrs: Vec<u32>,
    f_ext: u32,
    job: Job,
    t: f64,
    trace: Vec<u64>,
}

impl<'a> Run<'a> {
    fn new(models: &'a [ModelDescription; 2], k: usize) -> Self {
        let job = job(k);
        let md = &models[job.beta as usize];
        let fmu = Fmu::instantiate(md, CO_SIMULATION, &format!("run{k}"), false);
        assert_eq!(fmu.setup(None), OK);
        assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, OK);
        assert_eq!(
            fmu.set_real(&[md.vr("k_p"), md.vr("k_d")], &[job.k_p, job.k_d]),
            OK
        );
        if job.external_force {
            let b = [0];
            let vr = [md.vr("use_internal_controller")];
            assert_eq!(
                unsafe { fmi2SetBoolean(fmu.c, vr.as_ptr(), 1, b.as_ptr()) },
                OK
            );
        }
        assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, OK);
        let vrs = OUTS.iter().map(|n| md.vr(n)).collect();
        Run {
            md,
            f_ext: md.vr("F_ext"),
            fmu,
            vrs,
            job,
            t: 0.0,
            trace: Vec::new(),
        }
    }

    fn step(&mut self, k: usize) {
        if self.job.external_force {
            let f = 8.0 * (k as f64 * 0.05).sin();
            assert_eq!(self.fmu.set_real(&[self.f_ext], &[f]), OK);
        }
        assert_eq!(
            self.fmu.do_step(self.t, H),
            OK,
            "{} at t = {}",
            self.md.model_identifier,
            self.t
        );
        self.t = (k + 1) as f64 * H;
        let (s, v) = self.fmu.get_real(&self.vrs);
        assert_eq!(s, OK);
        self.trace.extend(v.iter().map(|x| x.to_bits()));
    }
}

#[test]
fn concurrent_instances_match_serial_runs_bit_for_bit() {
    let steps = hard_common::env_u64("THREAD_STEPS", 100) as usize;
    let models = [
        ModelDescription::load("MotionStageAlpha"),
        ModelDescription::load("MotionStageBeta"),
    ];

    // Serial reference: one run after the other.
    let serial: Vec<Vec<u64>> = (0..INSTANCES)
        .map(|k| {
            let mut r = Run::new(&models, k);
            for s in 0..steps {
                r.step(s);
            }
            r.trace
        })
        .collect();

    // Concurrent: 16 threads, 4 instances each, interleaved step by step, started together.
    let barrier = Arc::new(Barrier::new(THREADS));
    let per = INSTANCES / THREADS;
    let mut concurrent: Vec<Vec<u64>> = vec![Vec::new(); INSTANCES];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|th| {
                let barrier = barrier.clone();
                let models = &models;
                scope.spawn(move || {
                    // Instances are created inside the thread, alpha and beta mixed in each.
                    let ks: Vec<usize> = (0..per).map(|j| th + j * THREADS).collect();
                    let mut runs: Vec<Run> = ks.iter().map(|&k| Run::new(models, k)).collect();
                    barrier.wait();
                    for s in 0..steps {
                        for r in runs.iter_mut() {
                            r.step(s);
                        }
                    }
                    ks.into_iter()
                        .zip(runs.into_iter().map(|r| r.trace))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, tr) in h.join().expect("a worker thread panicked") {
                concurrent[k] = tr;
            }
        }
    });

    let mut values = 0usize;
    for k in 0..INSTANCES {
        assert_eq!(serial[k].len(), steps * OUTS.len());
        assert!(
            serial[k] == concurrent[k],
            "instance {k}: concurrent run differs from serial"
        );
        values += serial[k].len();
    }
    // The runs differ from each other (else the comparison would prove little).
    assert!(serial[0] != serial[2] && serial[0] != serial[1]);
    println!(
        "threads: {INSTANCES} instances ({} alpha, {} beta) on {THREADS} threads, {steps} steps \
         each, {values} output values compared bit for bit: all identical",
        INSTANCES / 2,
        INSTANCES / 2
    );
}
