//! (b) Our FMU in Co-Simulation through a native loop over its exported C functions.
//!
//! Loads the shipped binary `binaries/linux64/<id>.so` of the extracted FMU (default
//! `target/bench/fmu/<id>`, made by `scripts/bench.sh` from `target/fmu/<id>.fmu`) with
//! `dlopen`, reads GUID and value references from its `modelDescription.xml`, and per run:
//! instantiate, set parameters and `rel_tol`, initialize, then at each communication point
//! `fmi2DoStep` + one `fmi2GetReal` of all states, then free. Its runs alternate with runs of
//! (a) on the same grid (the Rust API, `auto`), recorded as "Rust API auto (interleaved with b)":
//! the target "b within 1.2 a" compares the two, which a drifting machine speed slows alike.
//!
//! `--profile SCENARIO H [K]` runs one such loop K times (default 3) without timing (for
//! callgrind); `--profile-a SCENARIO H [K]` the loop of (a) it alternates with.
//! `--serve` reads lines `SCENARIO RTOL H K` from stdin and answers each with the wall times of
//! `K` such loops (one line of seconds), for the CVODE runner to alternate with its own runs.
//!
//! `--masters` times every scenario at 1 kHz through masters that set values before every
//! `fmi2DoStep` (as libcosim, OMSimulator and Simulink do for connected inputs): the plain loop,
//! the same with unchanged `F_ext = 0` or every input and gain set to its value, and plant-only
//! (`use_internal_controller = false`) with the PID in the master, whose `F_ext` changes at
//! every step; errors against the same loop at `rel_tol = 1e-12`. Writes `masters.md`.
//! `--masters K [SCENARIO]` runs the K-th master once on SCENARIO (default beta_default) without
//! timing (for callgrind).

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};

use benchmarks::{dl, time_pairs, write_results, Record, Scenario};
use benchmarks::{fmt_g, load_config, median, min_reps, out_dir, run_grid, save_traj, slug};
use motion_stage::model::stage::{Stage, StageModel};
use motion_stage::solver::{Method, Settings};

type Component = *mut c_void;
type Status = c_int;

/// The logger is variadic in C; it is declared here without the variadic tail, which the
/// x86-64 and AArch64 calling conventions allow (the extra arguments are ignored).
type Logger = extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char);

#[repr(C)]
struct Callbacks {
    logger: Logger,
    allocate_memory: extern "C" fn(usize, usize) -> *mut c_void,
    free_memory: extern "C" fn(*mut c_void),
    step_finished: Option<extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

extern "C" fn logger(
    _env: *mut c_void,
    name: *const c_char,
    status: Status,
    category: *const c_char,
    msg: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    eprintln!("[{}] {} {}: {}", s(name), status, s(category), s(msg));
}

extern "C" fn alloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain calloc.
    unsafe { libc::calloc(n, size) }
}

extern "C" fn free(p: *mut c_void) {
    // SAFETY: p came from calloc or is NULL.
    unsafe { libc::free(p) }
}

struct Api {
    instantiate: extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> Component,
    free_instance: extern "C" fn(Component),
    setup_experiment: extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status,
    enter_init: extern "C" fn(Component) -> Status,
    exit_init: extern "C" fn(Component) -> Status,
    set_real: extern "C" fn(Component, *const u32, usize, *const f64) -> Status,
    set_boolean: extern "C" fn(Component, *const u32, usize, *const c_int) -> Status,
    get_real: extern "C" fn(Component, *const u32, usize, *mut f64) -> Status,
    do_step: extern "C" fn(Component, f64, f64, c_int) -> Status,
    terminate: extern "C" fn(Component) -> Status,
}

fn load(so: &Path) -> Api {
    let h = dl::open(so);
    // SAFETY: each symbol is the FMI 2.0 function of that name with the standard signature.
    unsafe {
        Api {
            instantiate: dl::sym(h, "fmi2Instantiate"),
            free_instance: dl::sym(h, "fmi2FreeInstance"),
            setup_experiment: dl::sym(h, "fmi2SetupExperiment"),
            enter_init: dl::sym(h, "fmi2EnterInitializationMode"),
            exit_init: dl::sym(h, "fmi2ExitInitializationMode"),
            set_real: dl::sym(h, "fmi2SetReal"),
            set_boolean: dl::sym(h, "fmi2SetBoolean"),
            get_real: dl::sym(h, "fmi2GetReal"),
            do_step: dl::sym(h, "fmi2DoStep"),
            terminate: dl::sym(h, "fmi2Terminate"),
        }
    }
}

/// GUID and `name -> valueReference` of the variables, read from the XML text.
fn model_description(dir: &Path) -> (String, HashMap<String, u32>) {
    let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription");
    let attr = |tag: &str, key: &str| -> Option<String> {
        let pat = format!("{key}=\"");
        let i = tag.find(&pat)? + pat.len();
        let j = tag[i..].find('"')? + i;
        Some(tag[i..j].to_string())
    };
    let root_start = xml.find("<fmiModelDescription").expect("root element");
    let root_end = xml[root_start..].find('>').expect("root end") + root_start;
    let guid = attr(&xml[root_start..root_end], "guid").expect("guid");
    let mut vrs = HashMap::new();
    for chunk in xml.split("<ScalarVariable").skip(1) {
        let end = chunk.find("</ScalarVariable>").unwrap_or(chunk.len());
        let body = &chunk[..end];
        let open = &body[..body.find('>').unwrap_or(body.len())];
        if let (Some(n), Some(v)) = (attr(open, "name"), attr(open, "valueReference")) {
            vrs.insert(n, v.parse().expect("valueReference"));
        }
    }
    (guid, vrs)
}

struct Fmu {
    api: Api,
    guid: CString,
    resources: CString,
    vrs: HashMap<String, u32>,
    callbacks: Callbacks,
}

const STATES_ALPHA: [&str; 4] = ["q_t", "v_t", "z", "e_int"];
const STATES_BETA: [&str; 6] = ["q_t", "q_b", "v_t", "v_b", "z", "e_int"];

impl Fmu {
    fn open(dir: &Path, id: &str) -> Self {
        let (guid, vrs) = model_description(dir);
        let so = dir
            .join("binaries")
            .join("linux64")
            .join(format!("{id}.so"));
        let api = load(&so);
        let res = format!("file://{}", dir.join("resources").display());
        Fmu {
            api,
            guid: CString::new(guid).expect("guid"),
            resources: CString::new(res).expect("resources"),
            vrs,
            callbacks: Callbacks {
                logger,
                allocate_memory: alloc,
                free_memory: free,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
        }
    }

    fn vr(&self, name: &str) -> u32 {
        *self
            .vrs
            .get(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    }

    /// A Co-Simulation instance named `name` with the scenario's parameters and `rel_tol` set.
    fn instantiate_with(&self, name: &std::ffi::CStr, sc: &Scenario, rtol: f64) -> Component {
        let c = (self.api.instantiate)(
            name.as_ptr(),
            1,
            self.guid.as_ptr(),
            self.resources.as_ptr(),
            &self.callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate failed");
        let (pv, pr): (Vec<u32>, Vec<f64>) = sc
            .params
            .iter()
            .map(|(k, v)| (self.vr(k), *v))
            .chain(std::iter::once((self.vr("rel_tol"), rtol)))
            .unzip();
        let s = (self.api.set_real)(c, pv.as_ptr(), pv.len(), pr.as_ptr());
        assert!(s == 0, "fmi2SetReal returned {s}");
        c
    }

    /// One co-simulation run with communication step `t_end / n`; states into `out`.
    fn run(&self, sc: &Scenario, rtol: f64, n: usize, state_vrs: &[u32], out: &mut Vec<f64>) {
        let a = &self.api;
        let c = self.instantiate_with(c"bench", sc, rtol);
        let ok = |s: Status, what: &str| assert!(s == 0, "{what} returned {s}");
        ok(
            (a.setup_experiment)(c, 1, rtol, 0.0, 1, sc.t_end),
            "fmi2SetupExperiment",
        );
        ok((a.enter_init)(c), "fmi2EnterInitializationMode");
        ok((a.exit_init)(c), "fmi2ExitInitializationMode");
        let ns = state_vrs.len();
        let mut row = [0.0f64; 8];
        out.clear();
        ok(
            (a.get_real)(c, state_vrs.as_ptr(), ns, row.as_mut_ptr()),
            "fmi2GetReal",
        );
        out.extend_from_slice(&row[..ns]);
        let h = sc.t_end / n as f64;
        for k in 0..n {
            let t = k as f64 * h;
            let s = (a.do_step)(c, t, h, 1);
            if s != 0 {
                panic!("fmi2DoStep at t = {t} returned {s}");
            }
            (a.get_real)(c, state_vrs.as_ptr(), ns, row.as_mut_ptr());
            out.extend_from_slice(&row[..ns]);
        }
        ok((a.terminate)(c), "fmi2Terminate");
        (a.free_instance)(c);
    }
}

/// What a master of [`Fmu::master_run`] does before every `fmi2DoStep`.
#[derive(Clone, Copy, PartialEq)]
enum Master {
    /// Nothing (internal controller).
    Plain,
    /// `F_ext = 0`, the value it has.
    SetForce,
    /// `r`, `r_dot`, `r_ddot`, `F_ext`, `k_p`, `k_i`, `k_d`, each to the value it has.
    SetAll,
    /// Plant only; `F_ext = -(k_p e + k_i e_int + k_d e_dot)` from the outputs of the last
    /// communication point (the FMU's ramp reference, no feedforward needed).
    Pid,
}

impl Master {
    const ALL: [Master; 4] = [Master::Plain, Master::SetForce, Master::SetAll, Master::Pid];

    fn label(self) -> &'static str {
        match self {
            Master::Plain => "internal controller, no sets",
            Master::SetForce => "internal controller, F_ext = 0 set before every doStep",
            Master::SetAll => {
                "internal controller, r, r_dot, r_ddot, F_ext, k_p, k_i, k_d set to their values \
                 before every doStep"
            }
            Master::Pid => "plant only, PID in the master (F_ext changes at every step)",
        }
    }
}

impl Fmu {
    /// One run of `sc` with communication step `h` under `master`; the signals of
    /// [`signals`] but `e_dot` per point into `out`. `Err(t)`: fmi2DoStep failed at `t` (a
    /// master's sampled PID loop can be unstable where the continuous one is not).
    fn master_run(
        &self,
        master: Master,
        sc: &Scenario,
        rtol: f64,
        h: f64,
        out: &mut Vec<f64>,
    ) -> Result<(), f64> {
        let a = &self.api;
        let c = self.instantiate_with(c"master", sc, rtol);
        let ok = |s: Status, what: &str| assert!(s == 0, "{what} returned {s}");
        let t_end = sc.t_end;
        if master == Master::Pid {
            let vr = [self.vr("use_internal_controller")];
            ok(
                (a.set_boolean)(c, vr.as_ptr(), 1, [0].as_ptr()),
                "fmi2SetBoolean",
            );
        }
        ok(
            (a.setup_experiment)(c, 1, rtol, 0.0, 1, t_end),
            "fmi2SetupExperiment",
        );
        ok((a.enter_init)(c), "fmi2EnterInitializationMode");
        ok((a.exit_init)(c), "fmi2ExitInitializationMode");
        let gains = ["k_p", "k_i", "k_d"].map(|n| self.vr(n));
        let mut k = [0.0; 3];
        ok(
            (a.get_real)(c, gains.as_ptr(), 3, k.as_mut_ptr()),
            "fmi2GetReal",
        );
        let set_all: Vec<u32> = ["r", "r_dot", "r_ddot", "F_ext", "k_p", "k_i", "k_d"]
            .iter()
            .map(|n| self.vr(n))
            .collect();
        let set_all_values = [0.0, 0.0, 0.0, 0.0, k[0], k[1], k[2]];
        let f_ext = [self.vr("F_ext")];
        let names = signals(&sc.system);
        let read: Vec<u32> = names.iter().map(|n| self.vr(n)).collect();
        let ns = read.len() - 1;
        // The PID's inputs: e, e_int, e_dot.
        let (ie, iint, idot) = (0, ns - 1, ns);
        let mut row = [0.0; 8];
        out.clear();
        ok(
            (a.get_real)(c, read.as_ptr(), read.len(), row.as_mut_ptr()),
            "fmi2GetReal",
        );
        out.extend_from_slice(&row[..ns]);
        let n = (t_end / h).round() as usize;
        for step in 0..n {
            let t = step as f64 * h;
            match master {
                Master::Plain => {}
                Master::SetForce => {
                    (a.set_real)(c, f_ext.as_ptr(), 1, [0.0].as_ptr());
                }
                Master::SetAll => {
                    (a.set_real)(c, set_all.as_ptr(), 7, set_all_values.as_ptr());
                }
                Master::Pid => {
                    let u = -(k[0] * row[ie] + k[1] * row[iint] + k[2] * row[idot]);
                    (a.set_real)(c, f_ext.as_ptr(), 1, [u].as_ptr());
                }
            }
            if (a.do_step)(c, t, h, 1) != 0 {
                (a.free_instance)(c);
                return Err(t);
            }
            (a.get_real)(c, read.as_ptr(), read.len(), row.as_mut_ptr());
            out.extend_from_slice(&row[..ns]);
        }
        ok((a.terminate)(c), "fmi2Terminate");
        (a.free_instance)(c);
        Ok(())
    }
}

/// The signals a master reads after every step: those of the error measure of BENCHMARKS.md
/// (`e = q_t - r`, `e_b`, `v_t`, `v_b`, `z`, `e_int`), then `e_dot` for the master's PID.
fn signals(system: &str) -> &'static [&'static str] {
    if system == "alpha" {
        &["e", "v_t", "z", "e_int", "e_dot"]
    } else {
        &["e", "e_b", "v_t", "v_b", "z", "e_int", "e_dot"]
    }
}

/// Largest over the signals of max |x - x_ref| / range(x_ref); rows of `ns` signals.
fn normalized_error(x: &[f64], reference: &[f64], ns: usize) -> f64 {
    (0..ns)
        .map(|j| {
            let col = |d: &[f64]| d.iter().skip(j).step_by(ns).copied().collect::<Vec<f64>>();
            let (xs, rs) = (col(x), col(reference));
            let lo = rs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = rs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let d = xs
                .iter()
                .zip(&rs)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if hi > lo {
                d / (hi - lo)
            } else {
                d
            }
        })
        .fold(0.0, f64::max)
}

/// `--masters`: the table of the masters (module comment) for every scenario, printed and
/// written to `masters.md` in the output directory. Each master's runs alternate with runs of
/// the plain loop, and its ratio is that of the two medians, so that a drift of a shared
/// machine's speed slows both alike.
fn masters(cfg: &benchmarks::Config, fmus: &[(&str, Fmu)]) {
    let (h, rtol) = (1e-3, 1e-6);
    let mut md = String::from(
        "| scenario | master (1 kHz, rel_tol 1e-6) | median | best | runs | no sets, \
         alternating: median | ratio of medians | ratio of bests | error vs the same loop at \
         rel_tol 1e-12 |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let (mut buf, mut buf_plain) = (Vec::new(), Vec::new());
    for sc in &cfg.scenarios {
        let f = &fmus.iter().find(|(s, _)| *s == sc.system).expect("fmu").1;
        let ns = signals(&sc.system).len() - 1;
        for master in Master::ALL {
            let mut reference = Vec::new();
            if let Err(t) = f.master_run(master, sc, 1e-12, h, &mut reference) {
                eprintln!("  {:18} {}: fails at t = {t}", sc.name, master.label());
                md.push_str(&format!(
                    "| {} | {} | fmi2DoStep fails at t = {t} s: the sampled loop is unstable \
                     | | | | | |\n",
                    sc.name,
                    master.label()
                ));
                continue;
            }
            let run = |m: Master, out: &mut Vec<f64>| {
                f.master_run(m, sc, rtol, h, out)
                    .expect("the rel_tol 1e-12 run succeeded")
            };
            let (times, times_plain) = time_pairs(
                min_reps(),
                || run(master, &mut buf),
                || run(Master::Plain, &mut buf_plain),
            );
            let best = times.iter().copied().fold(f64::INFINITY, f64::min);
            let best_plain = times_plain.iter().copied().fold(f64::INFINITY, f64::min);
            let (med, med_plain) = (median(&times), median(&times_plain));
            let err = normalized_error(&buf, &reference, ns);
            eprintln!(
                "  {:18} {:70} {:8.3} ms (no sets alternating: {:8.3} ms) x {:.2}",
                sc.name,
                master.label(),
                med * 1e3,
                med_plain * 1e3,
                med / med_plain
            );
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {err:.1e} |\n",
                sc.name,
                master.label(),
                fmt_ms(med),
                fmt_ms(best),
                times.len(),
                fmt_ms(med_plain),
                med / med_plain,
                best / best_plain
            ));
        }
    }
    print!("{md}");
    let path = out_dir().join("masters.md");
    if let Err(e) = std::fs::write(&path, &md) {
        eprintln!("cannot write {}: {e}", path.display());
    }
}

fn fmt_ms(s: f64) -> String {
    format!("{:.3} ms", s * 1e3)
}

/// The runner name of the Rust API runs that alternate with the FMU's.
const INTERLEAVED: &str = "Rust API auto (interleaved with b)";

/// The FMU loop and the Rust API loop (`auto`) on the same grid, timed alternately; the times
/// of (b, a), the trajectories into `buf` and `buf_a`.
fn paired<const N: usize>(
    sc: &Scenario,
    fmu: &Fmu,
    vrs: &[u32],
    rtol: f64,
    n: usize,
    buf: &mut Vec<f64>,
    buf_a: &mut Vec<f64>,
) -> (Vec<f64>, Vec<f64>)
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let settings = Settings::with_nominals(Method::Auto, rtol, &stage.state_nominals());
    time_pairs(
        min_reps(),
        || fmu.run(sc, rtol, n, vrs, buf),
        || {
            run_grid(&stage, settings, sc.t_end, n, buf_a).expect("the Rust API run succeeds");
        },
    )
}

/// `--profile-a`: the loop of (a) that [`paired`] alternates with the FMU's, run `reps` times
/// without timing, so that callgrind can set its instructions beside those of `--profile`.
fn profile_a<const N: usize>(sc: &Scenario, h: f64, reps: usize)
where
    Stage<N>: StageModel<N>,
{
    let stage: Stage<N> = sc.stage();
    let settings = Settings::with_nominals(Method::Auto, 1e-6, &stage.state_nominals());
    let mut buf = Vec::new();
    for _ in 0..reps {
        run_grid(&stage, settings, sc.t_end, sc.n_intervals(h), &mut buf)
            .expect("the Rust API run succeeds");
    }
    eprintln!(
        "profiled (a) {} at h = {h}: {} points",
        sc.name,
        buf.len() / N
    );
}

fn fmu_dir(id: &str) -> PathBuf {
    std::env::var_os("BENCH_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| out_dir().join("fmu"))
        .join(id)
}

fn main() {
    let cfg = load_config();
    let args: Vec<String> = std::env::args().collect();
    let fmus: Vec<(&str, Fmu)> = ["alpha", "beta"]
        .iter()
        .filter(|s| cfg.scenarios.iter().any(|sc| sc.system == **s) || args.len() > 1)
        .map(|s| {
            let id = if *s == "alpha" {
                "MotionStageAlpha"
            } else {
                "MotionStageBeta"
            };
            (*s, Fmu::open(&fmu_dir(id), id))
        })
        .collect();
    let get = |system: &str| &fmus.iter().find(|(s, _)| *s == system).expect("fmu").1;
    let states = |system: &str| -> Vec<&'static str> {
        if system == "alpha" {
            STATES_ALPHA.to_vec()
        } else {
            STATES_BETA.to_vec()
        }
    };

    if args.get(1).map(String::as_str) == Some("--masters") {
        match args.get(2).and_then(|k| k.parse::<usize>().ok()) {
            Some(k) => {
                let master = Master::ALL[k.min(Master::ALL.len() - 1)];
                let name = args.get(3).map_or("beta_default", String::as_str);
                let sc = cfg
                    .scenarios
                    .iter()
                    .find(|s| s.name == name)
                    .unwrap_or_else(|| panic!("no scenario {name}"));
                let mut buf = Vec::new();
                let res = get(&sc.system).master_run(master, sc, 1e-6, 1e-3, &mut buf);
                assert!(res.is_ok(), "{res:?}");
                eprintln!("profiled: {}", master.label());
            }
            None => masters(&cfg, &fmus),
        }
        return;
    }

    if args.get(1).map(String::as_str) == Some("--serve") {
        benchmarks::serve(
            "fmu_cs_native --serve: SCENARIO RTOL H K",
            |cfg, sc, words| {
                let rtol: f64 = words.first()?.parse().ok()?;
                // A grid: b has no run to t_end only.
                let h = words.get(1)?.parse().ok().filter(|h: &f64| *h > 0.0)?;
                let k: usize = words.get(2)?.parse().ok()?;
                let fmu = get(&sc.system);
                let vrs: Vec<u32> = states(&sc.system).iter().map(|n| fmu.vr(n)).collect();
                let n = sc.n_intervals(h);
                let mut buf = Vec::with_capacity((n + 1) * vrs.len());
                Some(benchmarks::time_k(k, cfg.serve_warm_up_s, || {
                    fmu.run(sc, rtol, n, &vrs, &mut buf)
                }))
            },
        );
        return;
    }

    if let Some(mode @ ("--profile" | "--profile-a")) = args.get(1).map(String::as_str) {
        let name = args.get(2).expect("--profile SCENARIO H");
        let h: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
        let reps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(3);
        let sc = cfg
            .scenarios
            .iter()
            .find(|s| &s.name == name)
            .expect("scenario");
        if mode == "--profile-a" {
            match sc.system.as_str() {
                "alpha" => profile_a::<4>(sc, h, reps),
                _ => profile_a::<6>(sc, h, reps),
            }
            return;
        }
        let fmu = get(&sc.system);
        let vrs: Vec<u32> = states(&sc.system).iter().map(|n| fmu.vr(n)).collect();
        let mut buf = Vec::new();
        for _ in 0..reps {
            fmu.run(sc, 1e-6, sc.n_intervals(h), &vrs, &mut buf);
        }
        eprintln!(
            "profiled {} at h = {h}: {} points",
            sc.name,
            buf.len() / vrs.len()
        );
        return;
    }

    let mut records = Vec::new();
    for sc in &cfg.scenarios {
        let fmu = get(&sc.system);
        let vrs: Vec<u32> = states(&sc.system).iter().map(|n| fmu.vr(n)).collect();
        for &rtol in &cfg.rtols {
            for h in [cfg.output_step, cfg.output_step / 10.0] {
                let n = sc.n_intervals(h);
                let mut buf = Vec::with_capacity((n + 1) * vrs.len());
                let mut buf_a = Vec::with_capacity((n + 1) * vrs.len());
                let (times, times_a) = match sc.system.as_str() {
                    "alpha" => paired::<4>(sc, fmu, &vrs, rtol, n, &mut buf, &mut buf_a),
                    _ => paired::<6>(sc, fmu, &vrs, rtol, n, &mut buf, &mut buf_a),
                };
                let record =
                    |runner: &str, group: &str, times: Vec<f64>, id: &str, data: &[f64]| Record {
                        group: group.into(),
                        runner: runner.into(),
                        scenario: sc.name.clone(),
                        rtol,
                        h_out: h,
                        median_s: median(&times),
                        times,
                        traj: Some(save_traj(id, data)),
                        n_out: n + 1,
                        n_states: vrs.len(),
                        steps: None,
                        rhs_evals: None,
                        jac_evals: None,
                        note: "dlopen of the shipped .so; fmi2DoStep + fmi2GetReal(states) per \
                               point; runs alternate with the Rust API's"
                            .into(),
                        end_interleaved_s: None,
                    };
                let id = slug(&["b", &sc.name, &fmt_g(rtol), &fmt_g(h)]);
                let rec = record("FMU CS native C loop", "b", times, &id, &buf);
                let id_a = slug(&["ab", &sc.name, &fmt_g(rtol), &fmt_g(h)]);
                let rec_a = record(INTERLEAVED, "a", times_a, &id_a, &buf_a);
                eprintln!(
                    "  b {:18} rtol {:e} h {:e}: {:9.3} ms (Rust API alternating: {:9.3} ms)",
                    sc.name,
                    rtol,
                    h,
                    rec.median_s * 1e3,
                    rec_a.median_s * 1e3
                );
                records.push(rec);
                records.push(rec_a);
            }
        }
    }
    write_results("b_fmu_cs_native", &records);
}
