//! Shared pieces of the Rust benchmark runners: the scenarios of `benchmarks/scenarios.json`,
//! the output grid, repeated timing, and the result records read by `benchmarks/python/report.py`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use motion_stage::model::params::{Options, Params};
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::solver::{Integrator, Settings, Stats};
use serde::{Deserialize, Serialize};

/// One scenario: a system, parameter overrides (FMU names) and a stop time.
#[derive(Clone, Debug, Deserialize)]
pub struct Scenario {
    pub name: String,
    pub system: String,
    pub t_end: f64,
    #[serde(default)]
    pub params: std::collections::BTreeMap<String, f64>,
    /// Part of the default run (otherwise only with `BENCH_FULL=1` or by name).
    #[serde(default = "yes")]
    pub default: bool,
}

fn yes() -> bool {
    true
}

#[derive(Clone, Debug, Deserialize)]
pub struct Config {
    pub output_step: f64,
    pub rtols: Vec<f64>,
    /// Tolerances of the diffsol runs; `rtols` if empty.
    #[serde(default)]
    pub diffsol_rtols: Vec<f64>,
    /// Seconds of untimed runs before the timed runs of a served request ([`time_k`]).
    pub serve_warm_up_s: f64,
    pub scenarios: Vec<Scenario>,
}

impl Config {
    /// diffsol runs on a ladder of tolerances, so that the comparison at equal or smaller
    /// error finds a run close to ours.
    pub fn diffsol_rtols(&self) -> &[f64] {
        if self.diffsol_rtols.is_empty() {
            &self.rtols
        } else {
            &self.diffsol_rtols
        }
    }
}

impl Scenario {
    /// The model parameters: the paper's defaults with this scenario's overrides.
    pub fn params(&self) -> Params {
        let mut p = Params::default();
        for (k, v) in &self.params {
            p.set(k, *v).expect("scenario names a known parameter");
        }
        p.validate().expect("scenario parameters are valid");
        p
    }

    pub fn stage<const N: usize>(&self) -> Stage<N> {
        Stage::new(self.params(), Options::default())
    }

    /// Number of output intervals of length `h` (the grid is `k h`, `k = 0..=n`).
    pub fn n_intervals(&self, h: f64) -> usize {
        (self.t_end / h).round() as usize
    }
}

/// Repository root (the parent of this crate).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("benchmarks/ has a parent")
        .to_path_buf()
}

/// Output directory: `$BENCH_OUT` or `target/bench`.
pub fn out_dir() -> PathBuf {
    std::env::var_os("BENCH_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target").join("bench"))
}

/// Every scenario of `benchmarks/scenarios.json`.
pub fn load_all() -> Config {
    let path = root().join("benchmarks").join("scenarios.json");
    let text = std::fs::read_to_string(&path).expect("read benchmarks/scenarios.json");
    serde_json::from_str(&text).expect("parse scenarios.json")
}

/// The scenarios, filtered by `$BENCH_SCENARIOS` (comma-separated names) when set.
pub fn load_config() -> Config {
    let mut cfg = load_all();
    if let Ok(only) = std::env::var("BENCH_SCENARIOS") {
        let keep: Vec<&str> = only.split(',').collect();
        cfg.scenarios.retain(|s| keep.contains(&s.name.as_str()));
    } else if std::env::var("BENCH_FULL").as_deref() != Ok("1") {
        cfg.scenarios.retain(|s| s.default);
    }
    cfg
}

/// Least number of timed runs (`$BENCH_REPS`, default 5).
pub fn min_reps() -> usize {
    std::env::var("BENCH_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5usize)
        .max(1)
}

/// Times `f` after one warm-up call: at least `min_reps` runs and, for fast cases, more until
/// 0.3 s have been spent (at most 1000 runs), which steadies the median on a busy machine.
pub fn time_runs<R>(min_reps: usize, mut f: impl FnMut() -> R) -> (Vec<f64>, R) {
    let mut last = f();
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < min_reps || (start.elapsed().as_secs_f64() < 0.3 && times.len() < 1000) {
        let t0 = Instant::now();
        last = f();
        times.push(t0.elapsed().as_secs_f64());
    }
    (times, last)
}

/// Answers timing requests from a runner that alternates them with its own runs (so that a
/// ratio compares runs made at the same moments of a machine whose speed drifts): reads lines
/// from stdin whose first word names a scenario (any of scenarios.json), passes it and the
/// other words to `answer` and writes the times it returns (seconds, one line); an empty line,
/// and `usage` on stderr, for a request it cannot serve.
pub fn serve(usage: &str, mut answer: impl FnMut(&Config, &Scenario, &[&str]) -> Option<Vec<f64>>) {
    use std::io::{BufRead, Write};
    let cfg = load_all();
    let stdout = std::io::stdout();
    for line in std::io::stdin().lock().lines() {
        let line = line.expect("read stdin");
        let words: Vec<&str> = line.split_whitespace().collect();
        let times = words
            .split_first()
            .and_then(|(name, rest)| {
                let sc = cfg.scenarios.iter().find(|s| s.name == *name)?;
                answer(&cfg, sc, rest)
            })
            .unwrap_or_else(|| {
                eprintln!("cannot serve '{line}' ({usage})");
                Vec::new()
            });
        let text: Vec<String> = times.iter().map(|t| format!("{t:e}")).collect();
        writeln!(stdout.lock(), "{}", text.join(" ")).expect("write stdout");
    }
}

/// Untimed calls of `f` for `warm_up_s` seconds (one at least), then the wall times of `k`
/// calls. A served request follows another process's runs and a pause: after a single warm-up
/// call some of its runs met a machine state up to twice as slow (BENCHMARKS.md).
pub fn time_k(k: usize, warm_up_s: f64, mut f: impl FnMut()) -> Vec<f64> {
    let start = Instant::now();
    f();
    while start.elapsed().as_secs_f64() < warm_up_s {
        f();
    }
    (0..k)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect()
}

/// Times `fa` and `fb` alternately, after one warm-up call of each: at least `min_reps` pairs
/// and, for fast cases, more until 0.6 s have been spent (at most 1000 pairs). A machine whose
/// speed drifts during the run (a shared host) then slows both alike, so their ratio holds.
pub fn time_pairs(
    min_reps: usize,
    mut fa: impl FnMut(),
    mut fb: impl FnMut(),
) -> (Vec<f64>, Vec<f64>) {
    fa();
    fb();
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while ta.len() < min_reps || (start.elapsed().as_secs_f64() < 0.6 && ta.len() < 1000) {
        let t0 = Instant::now();
        fa();
        ta.push(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        fb();
        tb.push(t0.elapsed().as_secs_f64());
    }
    (ta, tb)
}

/// Our integrator from rest to `t_end` with one `integrate_to` call per point of an `n`-interval
/// grid, the states of every point (the start included) into `out`.
pub fn run_grid<const N: usize>(
    stage: &Stage<N>,
    settings: Settings<N>,
    t_end: f64,
    n: usize,
    out: &mut Vec<f64>,
) -> Result<Stats, String>
where
    Stage<N>: StageModel<N>,
{
    let mut integ = Integrator::new(settings, 0.0, nalgebra::SVector::zeros());
    let sys = stage.prepared();
    out.clear();
    out.extend_from_slice(integ.state().as_slice());
    for k in 1..=n {
        let t = if k == n {
            t_end
        } else {
            k as f64 * (t_end / n as f64)
        };
        integ.integrate_to(&sys, t).map_err(|e| e.to_string())?;
        out.extend_from_slice(integ.state().as_slice());
    }
    Ok(integ.stats())
}

pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One row of results, as `report.py` reads it.
#[derive(Clone, Debug, Serialize)]
pub struct Record {
    pub group: String,
    pub runner: String,
    pub scenario: String,
    pub rtol: f64,
    /// Output step of the trajectory in `traj` (s); 0 for a run that only reaches `t_end`.
    pub h_out: f64,
    pub times: Vec<f64>,
    pub median_s: f64,
    pub traj: Option<String>,
    pub n_out: usize,
    pub n_states: usize,
    pub steps: Option<u64>,
    pub rhs_evals: Option<u64>,
    pub jac_evals: Option<u64>,
    pub note: String,
    /// For a run on an output grid: the median of runs to `t_end` only that alternated with its
    /// runs, so that the cost per output point is a difference of times taken at the same moments.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_interleaved_s: Option<f64>,
}

/// Writes an `(n_out, n_states)` row-major trajectory as raw little-endian f64.
pub fn save_traj(name: &str, data: &[f64]) -> String {
    let dir = out_dir().join("traj");
    std::fs::create_dir_all(&dir).expect("create traj dir");
    let path = dir.join(format!("{name}.f64"));
    let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&path, bytes).expect("write trajectory");
    path.to_string_lossy().into_owned()
}

pub fn write_results(name: &str, records: &[Record]) {
    let dir = out_dir().join("results");
    std::fs::create_dir_all(&dir).expect("create results dir");
    let text = serde_json::to_string_pretty(records).expect("serialize records");
    std::fs::write(dir.join(format!("{name}.json")), text).expect("write results");
}

/// A file-name-safe id such as `a_beta_default_auto_1e-6_0.001`.
pub fn slug(parts: &[&str]) -> String {
    parts.join("_").replace(['.', ' '], "p").replace('-', "m")
}

pub fn fmt_g(x: f64) -> String {
    format!("{x:e}")
}

/// An FMU's shared library and its functions, for the benchmarks that call the C interface.
pub mod dl {
    use std::ffi::{c_void, CString};
    use std::path::Path;

    /// A handle of `dlopen`.
    pub type Library = *mut c_void;

    /// Loads `so`; it stays loaded for the process lifetime.
    pub fn open(so: &Path) -> Library {
        let path = CString::new(so.to_string_lossy().as_bytes()).expect("path without NUL");
        // SAFETY: dlopen of an FMU's shared library.
        let h = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!h.is_null(), "dlopen {} failed", so.display());
        h
    }

    /// The function `name` of `lib` as the function pointer type `F`.
    ///
    /// # Safety
    /// The symbol must be a function with the signature `F`.
    pub unsafe fn sym<F: Copy>(lib: Library, name: &str) -> F {
        let c = CString::new(name).expect("symbol name");
        // SAFETY: looking up an exported function by name in a loaded library.
        let p = unsafe { libc::dlsym(lib, c.as_ptr()) };
        assert!(!p.is_null(), "missing symbol {name}");
        assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
        // SAFETY: same size; the caller guarantees the signature.
        unsafe { std::mem::transmute_copy(&p) }
    }
}
