//! Native numerical-validation sweep: simulate every cell of a 2-D grid until the transients have
//! died out and write `<a>,<b>,amplitude,lambda_max` (amplitude = peak-to-peak of `e` in m over
//! the final window).
//!
//! ```text
//! cargo run --release -p study --example sweep -- --system beta \
//!     --map k_i:1e4:1e7:40:log --map k_p:1e3:1e6:40:log --set k_d=200 \
//!     --t-end 4 --window 0.5 --threads 2 --out map.csv
//! cargo run --release -p study --example sweep -- --system beta --set k_p=6.5e5 --set k_d=20 --measure
//! cargo run --release -p study --example sweep -- --scaling 100   # 100x100 beta map on 1 and 2 threads
//! cargo run --release -p study --example sweep -- --system beta --until-certain \
//!     --map k_i:1e4:1e7:200:log --map k_p:1e3:1e6:200:log --set k_d=200 --out verdicts.csv
//! cargo run --release -p study --example sweep -- --verdict-bench 200   # that map timed on 2 threads
//! ```
//!
//! `--until-certain` runs each cell until its verdict is certain (`sweep::decide`, no fixed
//! horizon) and writes `sweep::write_verdict_csv`'s columns. `--sample-dt`, `--rtol`,
//! `--max-step` and `--method` apply to both modes; each mode has its own defaults
//! (`SimSettings::default()`, `VerdictSettings::default()`).

use motion_stage::analysis::linear_stability;
use motion_stage::model::{Params, System};
use motion_stage::solver::Method;
use std::process::exit;
use std::time::Instant;
use study::sweep::{
    agreement, measure, sweep, sweep_verdicts, write_csv, write_verdict_csv, Axis, SimSettings,
    Verdict, VerdictSettings,
};

fn fail(msg: &str) -> ! {
    eprintln!("sweep: {msg}");
    exit(2)
}

/// An axis with log spacing; the bounds are the example's own, so an error is a bug here.
fn log_axis(name: &str, lo: f64, hi: f64, n: usize) -> Axis {
    Axis::log(name, lo, hi, n).unwrap_or_else(|e| fail(&e.to_string()))
}

fn num(flag: &str, v: Option<String>) -> f64 {
    let v = v.unwrap_or_else(|| fail(&format!("{flag} needs a value")));
    v.parse()
        .unwrap_or_else(|_| fail(&format!("{flag}: '{v}' is not a number")))
}

/// What the command line asks for.
struct Args {
    system: System,
    params: Params,
    axes: Vec<Axis>,
    s: SimSettings,
    vs: VerdictSettings,
    threads: usize,
    out: Option<String>,
    single: bool,
    scaling: Option<usize>,
    until_certain: bool,
    verdict_bench: Option<usize>,
}

/// The flags of the solver settings and of the verdict rule; `false` if `flag` is none of them.
fn settings_flag(
    flag: &str,
    args: &mut impl Iterator<Item = String>,
    s: &mut SimSettings,
    vs: &mut VerdictSettings,
) -> bool {
    match flag {
        "--t-end" => s.t_end = num("--t-end", args.next()),
        "--window" => s.window = num("--window", args.next()),
        "--sample-dt" => {
            s.sample_dt = num("--sample-dt", args.next());
            vs.sample_dt = s.sample_dt;
        }
        "--rtol" => {
            s.rtol = num("--rtol", args.next());
            vs.rtol = s.rtol;
        }
        "--max-step" => {
            s.max_step = num("--max-step", args.next());
            vs.max_step = s.max_step;
        }
        "--method" => {
            let m = args.next().unwrap_or_default();
            s.method = Method::ALL
                .into_iter()
                .find(|x| x.name() == m)
                .unwrap_or_else(|| fail(&format!("--method auto|dopri5|implicit, got '{m}'")));
            vs.method = s.method;
        }
        "--settle-ratio" => {
            vs.settle_ratio = num("--settle-ratio", args.next());
            vs.t_max = vs.horizon();
        }
        "--verdict-window" => vs.window = num("--verdict-window", args.next()),
        "--span" => vs.span = num("--span", args.next()),
        "--t-ref" => {
            vs.t_ref = num("--t-ref", args.next());
            vs.t_max = vs.horizon();
        }
        "--t-sustain" => vs.t_sustain = num("--t-sustain", args.next()),
        "--sustain-rate" => {
            vs.sustain_rate = num("--sustain-rate", args.next());
            vs.t_max = vs.horizon();
        }
        _ => return false,
    }
    true
}

fn parse_args() -> Args {
    let mut system = System::Beta;
    let mut params = Params::default();
    let mut axes: Vec<Axis> = Vec::new();
    let mut s = SimSettings::default();
    let mut threads = 0usize;
    let mut out: Option<String> = None;
    let mut single = false;
    let mut scaling: Option<usize> = None;
    let mut until_certain = false;
    let mut verdict_bench: Option<usize> = None;
    let mut vs = VerdictSettings::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--system" => {
                system = match args.next().as_deref() {
                    Some("alpha") => System::Alpha,
                    Some("beta") => System::Beta,
                    other => fail(&format!("--system alpha|beta, got {other:?}")),
                }
            }
            "--set" => {
                let kv = args
                    .next()
                    .unwrap_or_else(|| fail("--set needs name=value"));
                let (k, v) = kv
                    .split_once('=')
                    .unwrap_or_else(|| fail(&format!("--set '{kv}' is not name=value")));
                let v: f64 = v
                    .parse()
                    .unwrap_or_else(|_| fail(&format!("--set {k}: '{v}' is not a number")));
                params.set(k, v).unwrap_or_else(|e| fail(&e.to_string()));
            }
            "--map" => {
                let spec = args.next().unwrap_or_else(|| fail("--map needs a spec"));
                axes.push(Axis::parse(&spec).unwrap_or_else(|e| fail(&e.to_string())));
            }
            "--threads" => threads = num("--threads", args.next()) as usize,
            "--out" => out = args.next(),
            "--measure" => single = true,
            "--scaling" => scaling = Some(num("--scaling", args.next()) as usize),
            "--until-certain" => until_certain = true,
            "--verdict-bench" => verdict_bench = Some(num("--verdict-bench", args.next()) as usize),
            flag if settings_flag(flag, &mut args, &mut s, &mut vs) => {}
            other => fail(&format!("unknown argument '{other}'")),
        }
    }
    params.validate().unwrap_or_else(|e| fail(&e.to_string()));
    Args {
        system,
        params,
        axes,
        s,
        vs,
        threads,
        out,
        single,
        scaling,
        until_certain,
        verdict_bench,
    }
}

fn main() {
    let args = parse_args();
    if args.single {
        measure_one(&args);
    } else if let Some(n) = args.scaling {
        scaling_bench(&args, n);
    } else if let Some(n) = args.verdict_bench {
        verdict_bench(&args, n);
    } else {
        map(&args);
    }
}

/// `--measure`: one run, one JSON line.
fn measure_one(args: &Args) {
    let Args {
        system, params, s, ..
    } = args;
    let system = *system;
    let m = measure(system, params, s).unwrap_or_else(|e| fail(&e.to_string()));
    let lm = linear_stability(system, params).map_or(f64::NAN, |st| st.lambda_max);
    println!(
        "{{\"system\":\"{}\",\"lambda_max\":{},\"amplitude\":{},\"previous_amplitude\":{},\"velocity_amplitude\":{},\"verdict\":\"{}\"}}",
        system.name(),
        json(lm),
        json(m.amplitude),
        json(m.previous_amplitude),
        json(m.velocity_amplitude),
        m.verdict.name()
    );
}

/// `--scaling N`: the N x N beta map on 1 and 2 threads.
fn scaling_bench(args: &Args, n: usize) {
    let Args { params, s, .. } = args;
    // The issue's benchmark: beta, k_i-k_p grid, each cell run until transients die out.
    let a = log_axis("k_i", 1e4, 1e7, n);
    let b = log_axis("k_p", 1e3, 1e6, n);
    let mut times = Vec::new();
    for nt in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(nt)
            .build()
            .unwrap_or_else(|e| fail(&e.to_string()));
        let t0 = Instant::now();
        let c0 = cpu_seconds();
        let cells = pool.install(|| sweep(System::Beta, params, &a, &b, s));
        let dt = t0.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c0;
        let per_cell = dt / cells.len() as f64;
        println!(
            "{n}x{n} beta map, {nt} thread(s): {dt:.2} s wall, {:.3} ms wall per cell, \
             {:.3} ms CPU per cell, CPU/wall {:.2}, t_end = {} s",
            per_cell * 1e3,
            cpu / cells.len() as f64 * 1e3,
            cpu / dt,
            s.t_end
        );
        times.push(dt);
    }
    println!("speed-up 1 -> 2 threads: {:.2}x", times[0] / times[1]);
}

/// `--verdict-bench N`: the N x N beta verdict map, timed.
fn verdict_bench(args: &Args, n: usize) {
    let Args {
        params,
        vs,
        threads,
        ..
    } = args;
    let threads = *threads;
    let a = log_axis("k_i", 1e4, 1e7, n);
    let b = log_axis("k_p", 1e3, 1e6, n);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(if threads == 0 { 2 } else { threads })
        .build()
        .unwrap_or_else(|e| fail(&e.to_string()));
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let cells = pool
        .install(|| sweep_verdicts(System::Beta, params, &a, &b, vs))
        .unwrap_or_else(|e| fail(&e.to_string()));
    let dt = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let decided: Vec<_> = cells.iter().filter_map(|c| c.decision).collect();
    let sim: f64 = decided.iter().map(|d| d.t_decided).sum();
    let count = |v: Verdict| decided.iter().filter(|d| d.verdict == v).count();
    let (share, compared) = agreement(&cells, n);
    println!(
        "{n}x{n} beta verdict map (k_i-k_p, k_d = {}), {} thread(s): {dt:.1} s wall, \
         {:.2} ms wall and {:.2} ms CPU per cell, CPU/wall {:.2}; simulated {:.2} s per cell \
         on average (longest {:.1} s); decays {}, persists {}, grows {}, uncertain {}; \
         agreement {:.2} % of {compared} cells outside the one-cell band",
        params.k_d,
        pool.current_num_threads(),
        dt * 1e3 / cells.len() as f64,
        cpu * 1e3 / cells.len() as f64,
        cpu / dt,
        sim / decided.len() as f64,
        decided.iter().fold(0.0f64, |m, d| m.max(d.t_decided)),
        count(Verdict::Decays),
        count(Verdict::Persists),
        count(Verdict::Grows),
        decided.iter().filter(|d| !d.certain).count(),
        share * 100.0
    );
}

/// Two `--map` axes: the simulated map (`--until-certain`: the verdict map) as CSV.
fn map(args: &Args) {
    let Args {
        system,
        params,
        axes,
        s,
        vs,
        threads,
        out,
        until_certain,
        ..
    } = args;
    let (system, threads) = (*system, *threads);
    if axes.len() != 2 {
        fail("give two --map axes (or --measure, or --scaling N)");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap_or_else(|e| fail(&e.to_string()));
    let t0 = Instant::now();
    if *until_certain {
        let cells = pool
            .install(|| sweep_verdicts(system, params, &axes[0], &axes[1], vs))
            .unwrap_or_else(|e| fail(&e.to_string()));
        eprintln!(
            "sweep: {} cells until certain in {:.2} s; agreement with lambda_max {:.2} % \
             outside the one-cell band",
            cells.len(),
            t0.elapsed().as_secs_f64(),
            agreement(&cells, axes[1].n).0 * 100.0
        );
        let res = match &out {
            Some(path) => std::fs::File::create(path).and_then(|f| {
                write_verdict_csv(std::io::BufWriter::new(f), &axes[0], &axes[1], &cells)
            }),
            None => write_verdict_csv(std::io::stdout().lock(), &axes[0], &axes[1], &cells),
        };
        res.unwrap_or_else(|e| fail(&format!("cannot write output: {e}")));
        return;
    }
    let cells = pool.install(|| sweep(system, params, &axes[0], &axes[1], s));
    eprintln!(
        "sweep: {} cells in {:.2} s ({:.2} ms per cell)",
        cells.len(),
        t0.elapsed().as_secs_f64(),
        t0.elapsed().as_secs_f64() * 1e3 / cells.len() as f64
    );
    let res = match &out {
        Some(path) => std::fs::File::create(path)
            .and_then(|f| write_csv(std::io::BufWriter::new(f), &axes[0], &axes[1], &cells)),
        None => write_csv(std::io::stdout().lock(), &axes[0], &axes[1], &cells),
    };
    res.unwrap_or_else(|e| fail(&format!("cannot write output: {e}")));
}

fn json(x: f64) -> String {
    if x.is_finite() {
        format!("{x:e}")
    } else {
        "null".to_string()
    }
}

/// User + system CPU time of this process [s] (all threads), from /proc/self/stat (Linux, clock
/// ticks of 10 ms), to read the benchmark on a busy machine where wall time also counts other
/// processes. NaN where /proc is not available.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(11) + ticks(12)) / 100.0
}
