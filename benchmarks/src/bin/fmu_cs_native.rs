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
//! `--profile SCENARIO H` runs one such loop a few times without timing (for callgrind).

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};

use benchmarks::{fmt_g, load_config, median, min_reps, out_dir, run_grid, save_traj, slug};
use benchmarks::{time_pairs, write_results, Record, Scenario};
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
    get_real: extern "C" fn(Component, *const u32, usize, *mut f64) -> Status,
    do_step: extern "C" fn(Component, f64, f64, c_int) -> Status,
    terminate: extern "C" fn(Component) -> Status,
}

/// A symbol address as the function pointer type `F`.
///
/// # Safety
/// `p` must be a function with the signature `F`.
unsafe fn cast<F: Copy>(p: *mut c_void) -> F {
    assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
    // SAFETY: same size; the caller guarantees the signature.
    unsafe { std::mem::transmute_copy(&p) }
}

fn load(so: &Path) -> Api {
    let path = CString::new(so.to_string_lossy().as_bytes()).expect("path without NUL");
    // SAFETY: dlopen of the FMU's shared library; it stays loaded for the process lifetime.
    let h = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    assert!(!h.is_null(), "dlopen {} failed", so.display());
    let sym = |name: &str| -> *mut c_void {
        let c = CString::new(name).expect("symbol name");
        // SAFETY: looking up an exported FMI function by name.
        let p = unsafe { libc::dlsym(h, c.as_ptr()) };
        assert!(!p.is_null(), "missing symbol {name}");
        p
    };
    // SAFETY: each symbol is the FMI 2.0 function of that name with the standard signature.
    unsafe {
        Api {
            instantiate: cast(sym("fmi2Instantiate")),
            free_instance: cast(sym("fmi2FreeInstance")),
            setup_experiment: cast(sym("fmi2SetupExperiment")),
            enter_init: cast(sym("fmi2EnterInitializationMode")),
            exit_init: cast(sym("fmi2ExitInitializationMode")),
            set_real: cast(sym("fmi2SetReal")),
            get_real: cast(sym("fmi2GetReal")),
            do_step: cast(sym("fmi2DoStep")),
            terminate: cast(sym("fmi2Terminate")),
        }
    }
}

/// GUID and `name -> valueReference` of the Real variables, read from the XML text.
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
        if !body.contains("<Real") {
            continue;
        }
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
            .unwrap_or_else(|| panic!("no Real variable {name}"))
    }

    /// One co-simulation run with communication step `t_end / n`; states into `out`.
    fn run(&self, sc: &Scenario, rtol: f64, n: usize, state_vrs: &[u32], out: &mut Vec<f64>) {
        let a = &self.api;
        let name = c"bench";
        let c = (a.instantiate)(
            name.as_ptr(),
            1,
            self.guid.as_ptr(),
            self.resources.as_ptr(),
            &self.callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate failed");
        let ok = |s: Status, what: &str| assert!(s == 0, "{what} returned {s}");
        let (pv, pr): (Vec<u32>, Vec<f64>) = sc
            .params
            .iter()
            .map(|(k, v)| (self.vr(k), *v))
            .chain(std::iter::once((self.vr("rel_tol"), rtol)))
            .unzip();
        ok(
            (a.set_real)(c, pv.as_ptr(), pv.len(), pr.as_ptr()),
            "fmi2SetReal",
        );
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

    if args.get(1).map(String::as_str) == Some("--profile") {
        let name = args.get(2).expect("--profile SCENARIO H");
        let h: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
        let reps: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(3);
        let sc = cfg
            .scenarios
            .iter()
            .find(|s| &s.name == name)
            .expect("scenario");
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
