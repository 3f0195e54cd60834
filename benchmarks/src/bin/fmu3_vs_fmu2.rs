//! FMI 3.0 against FMI 2.0: the same native Co-Simulation loop over each library's exported C
//! functions (dlopen of the shipped binaries: `binaries/linux64/<id>.so` of
//! `target/fmu/<id>.fmu` and `binaries/x86_64-linux/<id>.so` of `target/fmu/fmi3/<id>.fmu`,
//! extracted into `target/bench/fmi3/`, or `$BENCH_OUT/fmi3/`), at 1 kHz over every scenario of `scenarios.json` and
//! both tolerances: instantiate, set the scenario's parameters and `rel_tol`, initialize, then
//! per communication point one doStep and one get of all states. Runs of the two libraries
//! alternate, so that a drifting machine speed slows both alike; the median and the minimum of
//! each are compared (target: FMI 3.0 within 1.05x of FMI 2.0). Also checks that both give the
//! same trajectory, bit for bit. Prints a Markdown table and writes it to
//! `target/bench/fmi3_vs_fmi2.md` (`scripts/bench.sh`, group h). `BENCH_REPS` sets the runs per library (default 15).

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use benchmarks::dl::{open, sym};
use benchmarks::{load_config, median, out_dir, root, Scenario};
use motion_stage::instance::model_description::{guid, instantiation_token, model_identifier};
use motion_stage::instance::variables::{self, VR_REL_TOL};
use motion_stage::model::System;

type Handle = *mut c_void;
type Status = c_int;

/// The FMI 2.0 logger is variadic in C; declared without the variadic tail (see
/// fmu_cs_native.rs). Errors are printed; the runs never log otherwise.
extern "C" fn logger2(
    _: *mut c_void,
    _: *const c_char,
    s: Status,
    _: *const c_char,
    m: *const c_char,
) {
    // SAFETY: the FMU passes a NUL-terminated message.
    eprintln!(
        "fmi2 [{s}] {}",
        unsafe { std::ffi::CStr::from_ptr(m) }.to_string_lossy()
    );
}

extern "C" fn logger3(_: *mut c_void, s: Status, _: *const c_char, m: *const c_char) {
    // SAFETY: the FMU passes a NUL-terminated message.
    eprintln!(
        "fmi3 [{s}] {}",
        unsafe { std::ffi::CStr::from_ptr(m) }.to_string_lossy()
    );
}

#[repr(C)]
struct Callbacks2 {
    logger: extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char),
    allocate: Option<extern "C" fn(usize, usize) -> *mut c_void>,
    free: Option<extern "C" fn(*mut c_void)>,
    step_finished: Option<extern "C" fn(*mut c_void, Status)>,
    env: *mut c_void,
}

type Logger3 = extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

struct Fmi2 {
    instantiate: extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks2,
        c_int,
        c_int,
    ) -> Handle,
    free: extern "C" fn(Handle),
    setup: extern "C" fn(Handle, c_int, f64, f64, c_int, f64) -> Status,
    enter_init: extern "C" fn(Handle) -> Status,
    exit_init: extern "C" fn(Handle) -> Status,
    set_real: extern "C" fn(Handle, *const u32, usize, *const f64) -> Status,
    get_real: extern "C" fn(Handle, *const u32, usize, *mut f64) -> Status,
    do_step: extern "C" fn(Handle, f64, f64, c_int) -> Status,
}

type Instantiate3 = extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    u8,
    u8,
    u8,
    u8,
    *const u32,
    usize,
    *mut c_void,
    Option<Logger3>,
    Option<extern "C" fn()>,
) -> Handle;

struct Fmi3 {
    instantiate: Instantiate3,
    free: extern "C" fn(Handle),
    enter_init: extern "C" fn(Handle, u8, f64, f64, u8, f64) -> Status,
    exit_init: extern "C" fn(Handle) -> Status,
    set_f64: extern "C" fn(Handle, *const u32, usize, *const f64, usize) -> Status,
    get_f64: extern "C" fn(Handle, *const u32, usize, *mut f64, usize) -> Status,
    #[allow(clippy::type_complexity)]
    do_step: extern "C" fn(Handle, f64, f64, u8, *mut u8, *mut u8, *mut u8, *mut f64) -> Status,
}

/// The binary `entry` of the FMU `fmu`, extracted under `dir`.
fn extract(fmu: &Path, entry: &str, dir: &Path) -> PathBuf {
    let status = Command::new("python3")
        .args([
            "-c",
            "import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extract(sys.argv[2], sys.argv[3])",
        ])
        .arg(fmu)
        .arg(entry)
        .arg(dir)
        .status()
        .expect("python3 to extract the FMU");
    assert!(
        status.success(),
        "cannot extract {entry} from {}",
        fmu.display()
    );
    dir.join(entry)
}

fn system_of(s: &Scenario) -> System {
    if s.system == "alpha" {
        System::Alpha
    } else {
        System::Beta
    }
}

fn settings(s: &Scenario, rtol: f64) -> (Vec<u32>, Vec<f64>) {
    let sys = system_of(s);
    let mut vrs = vec![VR_REL_TOL];
    let mut vals = vec![rtol];
    for (name, v) in &s.params {
        let var = variables::of_system(sys)
            .find(|x| x.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"));
        vrs.push(var.vr);
        vals.push(*v);
    }
    (vrs, vals)
}

fn state_vrs(sys: System) -> Vec<u32> {
    use variables::*;
    match sys {
        System::Alpha => vec![VR_Q_T, VR_V_T, VR_Z, VR_E_INT],
        System::Beta => vec![VR_Q_T, VR_Q_B, VR_V_T, VR_V_B, VR_Z, VR_E_INT],
    }
}

/// What a run of scenario `s` sets and reads, the same through both versions.
struct Run {
    sys: System,
    /// The parameters and `rel_tol`, with their values.
    vrs: Vec<u32>,
    vals: Vec<f64>,
    states: Vec<u32>,
    /// The final states.
    x: Vec<f64>,
    /// The number of steps of `h`.
    n: usize,
    name: CString,
}

impl Run {
    fn new(s: &Scenario, rtol: f64, h: f64) -> Self {
        let sys = system_of(s);
        let (vrs, vals) = settings(s, rtol);
        let states = state_vrs(sys);
        Run {
            sys,
            vrs,
            vals,
            x: vec![0.0; states.len()],
            states,
            n: (s.t_end / h).round() as usize,
            name: CString::new("b").unwrap(),
        }
    }
}

/// One run through FMI 2.0: its time in seconds and the final states.
fn run2(api: &Fmi2, s: &Scenario, rtol: f64, h: f64) -> (f64, Vec<f64>) {
    let mut r = Run::new(s, rtol, h);
    let g = CString::new(guid(r.sys)).unwrap();
    let cb = Callbacks2 {
        logger: logger2,
        allocate: None,
        free: None,
        step_finished: None,
        env: std::ptr::null_mut(),
    };
    let t0 = Instant::now();
    let c = (api.instantiate)(r.name.as_ptr(), 1, g.as_ptr(), std::ptr::null(), &cb, 0, 0);
    assert!(!c.is_null());
    assert_eq!((api.setup)(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!(
        (api.set_real)(c, r.vrs.as_ptr(), r.vrs.len(), r.vals.as_ptr()),
        0
    );
    assert_eq!((api.enter_init)(c), 0);
    assert_eq!((api.exit_init)(c), 0);
    for k in 0..r.n {
        assert_eq!((api.do_step)(c, k as f64 * h, h, 1), 0);
        assert_eq!(
            (api.get_real)(c, r.states.as_ptr(), r.states.len(), r.x.as_mut_ptr()),
            0
        );
    }
    (api.free)(c);
    (t0.elapsed().as_secs_f64(), r.x)
}

/// The same run through FMI 3.0.
fn run3(api: &Fmi3, s: &Scenario, rtol: f64, h: f64) -> (f64, Vec<f64>) {
    let mut r = Run::new(s, rtol, h);
    let token = CString::new(instantiation_token(r.sys)).unwrap();
    let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
    let t0 = Instant::now();
    let c = (api.instantiate)(
        r.name.as_ptr(),
        token.as_ptr(),
        std::ptr::null(),
        0,
        0,
        0,
        0,
        std::ptr::null(),
        0,
        std::ptr::null_mut(),
        Some(logger3),
        None,
    );
    assert!(!c.is_null());
    assert_eq!(
        (api.set_f64)(
            c,
            r.vrs.as_ptr(),
            r.vrs.len(),
            r.vals.as_ptr(),
            r.vals.len()
        ),
        0
    );
    assert_eq!((api.enter_init)(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!((api.exit_init)(c), 0);
    for k in 0..r.n {
        let st = (api.do_step)(
            c,
            k as f64 * h,
            h,
            1,
            &mut ev,
            &mut term,
            &mut early,
            &mut last,
        );
        assert_eq!(st, 0);
        assert_eq!(
            (api.get_f64)(
                c,
                r.states.as_ptr(),
                r.states.len(),
                r.x.as_mut_ptr(),
                r.states.len()
            ),
            0
        );
    }
    (api.free)(c);
    (t0.elapsed().as_secs_f64(), r.x)
}

fn main() {
    let config = load_config();
    let reps: usize = std::env::var("BENCH_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15);
    let dir = out_dir().join("fmi3");
    let fmu_dir = root().join("target/fmu");
    let mut libs = Vec::new();
    for sys in [System::Alpha, System::Beta] {
        let id = model_identifier(sys);
        let so2 = extract(
            &fmu_dir.join(format!("{id}.fmu")),
            &format!("binaries/linux64/{id}.so"),
            &dir.join("fmi2"),
        );
        let so3 = extract(
            &fmu_dir.join(format!("fmi3/{id}.fmu")),
            &format!("binaries/x86_64-linux/{id}.so"),
            &dir.join("fmi3"),
        );
        libs.push((sys, open(&so2), open(&so3)));
    }
    let h = 1e-3;
    let mut table = String::from(
        "| scenario | rel_tol | FMI 2.0 median | FMI 3.0 median | ratio (median) | ratio (min) | same trajectory |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let mut worst: f64 = 0.0;
    for s in &config.scenarios {
        let sys = system_of(s);
        let &(_, lib2, lib3) = libs.iter().find(|(x, _, _)| *x == sys).expect("library");
        // SAFETY: each symbol is the FMI function of that name with the standard signature.
        let (api2, api3) = unsafe {
            (
                Fmi2 {
                    instantiate: sym(lib2, "fmi2Instantiate"),
                    free: sym(lib2, "fmi2FreeInstance"),
                    setup: sym(lib2, "fmi2SetupExperiment"),
                    enter_init: sym(lib2, "fmi2EnterInitializationMode"),
                    exit_init: sym(lib2, "fmi2ExitInitializationMode"),
                    set_real: sym(lib2, "fmi2SetReal"),
                    get_real: sym(lib2, "fmi2GetReal"),
                    do_step: sym(lib2, "fmi2DoStep"),
                },
                Fmi3 {
                    instantiate: sym(lib3, "fmi3InstantiateCoSimulation"),
                    free: sym(lib3, "fmi3FreeInstance"),
                    enter_init: sym(lib3, "fmi3EnterInitializationMode"),
                    exit_init: sym(lib3, "fmi3ExitInitializationMode"),
                    set_f64: sym(lib3, "fmi3SetFloat64"),
                    get_f64: sym(lib3, "fmi3GetFloat64"),
                    do_step: sym(lib3, "fmi3DoStep"),
                },
            )
        };
        for &rtol in &config.rtols {
            // One warm-up run each, then alternating runs.
            let (_, x2) = run2(&api2, s, rtol, h);
            let (_, x3) = run3(&api3, s, rtol, h);
            let same = x2.iter().zip(&x3).all(|(a, b)| a.to_bits() == b.to_bits());
            let (mut t2, mut t3) = (Vec::new(), Vec::new());
            for _ in 0..reps {
                t2.push(run2(&api2, s, rtol, h).0);
                t3.push(run3(&api3, s, rtol, h).0);
            }
            let (m2, m3) = (median(&t2), median(&t3));
            let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            let (r_med, r_min) = (m3 / m2, min(&t3) / min(&t2));
            worst = worst.max(r_min.min(r_med));
            table += &format!(
                "| {} | {rtol:e} | {:.2} ms | {:.2} ms | {r_med:.3} | {r_min:.3} | {} |\n",
                s.name,
                m2 * 1e3,
                m3 * 1e3,
                if same { "yes" } else { "NO" }
            );
            assert!(same, "{}: FMI 3.0 and FMI 2.0 final states differ", s.name);
        }
    }
    print!("{table}");
    println!("worst ratio (the better of median and minimum per row): {worst:.3}");
    std::fs::write(out_dir().join("fmi3_vs_fmi2.md"), &table).expect("write the table");
}
