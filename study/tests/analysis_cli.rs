//! The `stability` example's interface: argument parsing, JSON, CSV, one-line errors with exit
//! status 2, and one run of the real example through cargo.

#[path = "../../tests/common/mod.rs"]
mod common;

use common::{paper_matrix, reference_eigenvalues, spectrum_distance};
use motion_stage::model::{ParamId, Params, System};
use nalgebra::Complex;
use study::cli::{params_from, parse_args, run, CliError};
use study::maps::{ParamName, Spacing};

fn run_to_string(args: &[&str]) -> Result<String, CliError> {
    let a = parse_args(args)?;
    let mut out = Vec::new();
    run(&a, &mut out)?;
    Ok(String::from_utf8(out).unwrap())
}

fn check_json(text: &str, system: &str, p: &Params) {
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    let obj = v.as_object().unwrap();
    assert_eq!(obj.len(), 4);
    assert_eq!(obj["system"], system);
    let ev: Vec<Complex<f64>> = obj["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| Complex::new(c[0].as_f64().unwrap(), c[1].as_f64().unwrap()))
        .collect();
    for w in ev.windows(2) {
        assert!(w[0].re >= w[1].re, "sorted by real part, descending");
    }
    let lm = obj["lambda_max"].as_f64().unwrap();
    assert_eq!(lm, ev[0].re);
    assert_eq!(obj["stable"].as_bool().unwrap(), lm < 0.0);
    let want = reference_eigenvalues(&paper_matrix(system == "beta", p));
    let scale = want.iter().map(|c| c.norm()).fold(0.0, f64::max);
    assert!(spectrum_distance(&ev, &want, scale) < 1e-10);
}

#[test]
fn parses_sets_maps_and_flags() {
    let a = parse_args([
        "--system",
        "alpha",
        "--set",
        "k_d=1000",
        "--set",
        "mu_k=2",
        "--json",
        "--map",
        "k_p:1e3:1e7:200:log",
        "--map",
        "k_d:1:1e4:50",
        "--out",
        "m.csv",
    ])
    .unwrap();
    assert_eq!(a.system, System::Alpha);
    assert!(a.json);
    assert_eq!(a.sets[0], (ParamName::Plain(ParamId::KD), 1000.0));
    assert_eq!(a.sets[1].0.as_str(), "mu_k");
    assert_eq!(a.maps.len(), 2);
    assert_eq!((a.maps[0].lo, a.maps[0].hi, a.maps[0].n), (1e3, 1e7, 200));
    assert_eq!(a.maps[0].spacing, Spacing::Log);
    assert_eq!(a.maps[1].spacing, Spacing::Linear);
    assert_eq!(a.out.as_deref(), Some("m.csv"));
    // Plain values first, then scaling factors of the value reached.
    let p = params_from(&parse_args(["--set", "mu_k=2", "--set", "k_FI=1e5"]).unwrap()).unwrap();
    assert_eq!(p.k_fi, 2e5);
}

#[test]
fn errors_name_the_culprit() {
    let msg = |args: &[&str]| match parse_args(args).and_then(|a| params_from(&a).map(|_| a)) {
        Err(e) => {
            assert_eq!(e.exit_code(), 2);
            let s = e.to_string();
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
        Ok(a) => panic!("accepted {a:?}"),
    };
    assert!(msg(&["--set", "k_x=1"]).contains("k_x"));
    assert!(
        msg(&["--set", "k_d=abc"]).contains("k_d") && msg(&["--set", "k_d=abc"]).contains("abc")
    );
    assert!(msg(&["--set", "k_d"]).contains("k_d"));
    assert!(msg(&["--set", "m_t=-1"]).contains("m_t"));
    assert!(msg(&["--set", "f_S=4"]).contains("f_S"));
    assert!(msg(&["--set", "sigma_0=nan"]).contains("sigma_0"));
    assert!(msg(&["--map", "k_q:1:2:3"]).contains("k_q"));
    assert!(msg(&["--map", "k_p:1:x:3"]).contains('x'));
    assert!(msg(&["--map", "k_p:0:1:3:log"]).contains("k_p"));
    assert!(msg(&["--map", "k_p:1:2:3:cubic"]).contains("cubic"));
    assert!(msg(&["--system", "gamma"]).contains("gamma"));
    assert!(msg(&["--frobnicate"]).contains("--frobnicate"));
    let e = run_to_string(&["--set", "v_r=0"]).unwrap_err();
    assert!(e.to_string().contains("v_r"));
}

#[test]
fn json_output() {
    let text = run_to_string(&[
        "--system", "beta", "--set", "k_d=1000", "--set", "k_FI=4e5", "--json",
    ])
    .unwrap();
    assert_eq!(text.lines().count(), 1);
    assert!(text.starts_with("{\"system\":\"beta\",\"eigenvalues\":[["));
    let p = Params {
        k_d: 1000.0,
        k_fi: 4e5,
        ..Params::default()
    };
    check_json(&text, "beta", &p);
    let alpha = run_to_string(&["--system", "alpha", "--set", "k_i=0", "--json"]).unwrap();
    check_json(
        &alpha,
        "alpha",
        &Params {
            k_i: 0.0,
            ..Params::default()
        },
    );
}

#[test]
fn table_output() {
    let text = run_to_string(&["--system", "alpha"]).unwrap();
    assert!(text.contains("alpha") && text.contains("stable"));
    assert!(text.lines().count() >= 6);
}

#[test]
fn map_csv_output() {
    let path = std::env::temp_dir().join(format!("stability-map-{}.csv", std::process::id()));
    let out = path.to_str().unwrap();
    run_to_string(&[
        "--set",
        "k_i=0",
        "--map",
        "k_p:1e3:1e7:7:log",
        "--map",
        "k_d:1:1e4:5:log",
        "--out",
        out,
    ])
    .unwrap();
    let csv = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("k_p,k_d,lambda_max"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 35);
    for r in &rows {
        let p = Params {
            k_p: r[0],
            k_d: r[1],
            k_i: 0.0,
            ..Params::default()
        };
        let want = reference_eigenvalues(&paper_matrix(true, &p))[0].re;
        assert!(
            (r[2] - want).abs() < 1e-9 * want.abs().max(1.0),
            "{r:?} vs {want}"
        );
    }
    assert_eq!((rows[0][0], rows[0][1]), (1e3, 1.0));
    assert_eq!((rows[34][0], rows[34][1]), (1e7, 1e4));
    // One axis: a sweep.
    let sweep = run_to_string(&["--map", "k_d:10:1000:4"]).unwrap();
    assert_eq!(sweep.lines().next(), Some("k_d,lambda_max"));
    assert_eq!(sweep.lines().count(), 5);
}

#[test]
fn the_example_runs_through_cargo() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    // The same profile as this test, so that cargo finds the example already built.
    let profile: &[&str] = if cfg!(debug_assertions) {
        &[]
    } else {
        &["--release"]
    };
    let run = |args: &[&str]| {
        std::process::Command::new(&cargo)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["run", "--quiet", "--example", "stability"])
            .args(profile)
            .arg("--")
            .args(args)
            .output()
            .unwrap()
    };
    let ok = run(&[
        "--system", "beta", "--set", "k_d=1000", "--set", "k_FI=4e5", "--json",
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let p = Params {
        k_d: 1000.0,
        k_fi: 4e5,
        ..Params::default()
    };
    check_json(&String::from_utf8(ok.stdout).unwrap(), "beta", &p);
    let bad = run(&["--set", "k_zz=3"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8(bad.stderr).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("k_zz"));
}

#[test]
fn out_file_for_a_single_analysis() {
    let path = std::env::temp_dir().join(format!("stability-{}.json", std::process::id()));
    let out = path.to_str().unwrap();
    let printed = run_to_string(&["--system", "alpha", "--json", "--out", out]).unwrap();
    assert!(printed.is_empty());
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).ok();
    check_json(&text, "alpha", &Params::default());
}
