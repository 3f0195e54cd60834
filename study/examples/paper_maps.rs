//! Writes every stability map and root locus that the Results-section figures need, as CSV files
//! for `examples/paper_figures.py`:
//!
//! ```text
//! cargo run --release -p study --example paper_maps -- --out target/paper_maps [--grid 160] [--sim-grid 100]
//! ```
//!
//! Each map file has a leading "family" column (the parameter that distinguishes the curves of
//! one figure, e.g. `v_r`) followed by the two axes and `lambda_max` (NaN where no slipping
//! equilibrium exists). The numerical-validation maps are verdict maps of
//! [`study::sweep::sweep_verdicts`]: each cell simulated until its verdict is certain;
//! `numval_agreement.csv` holds their [`study::sweep::agreement`] with `lambda_max`.
//! `root_locus.csv` holds the eigenvalues along the locus paths and `root_locus_jacobian.csv` the
//! Jacobians they come from (row-major), from which the figure takes each branch's mode.

use motion_stage::analysis::{equilibrium_jacobian, linear_stability};
use motion_stage::model::{Alpha, Beta, Params, StageModel, System};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::exit;
use std::time::Instant;
use study::maps::lambda_max_or_nan;
use study::sweep::{agreement, grid, sweep_verdicts, write_verdict_csv, Axis, VerdictSettings};

fn fail(msg: &str) -> ! {
    eprintln!("paper_maps: {msg}");
    exit(2)
}

/// An axis with log spacing; the bounds are the example's own, so an error is a bug here.
fn log_axis(name: &str, lo: f64, hi: f64, n: usize) -> Axis {
    Axis::log(name, lo, hi, n).unwrap_or_else(|e| fail(&e.to_string()))
}

fn with(base: &Params, changes: &[(&str, f64)]) -> Params {
    let mut p = *base;
    for (k, v) in changes {
        p.set(k, *v).unwrap_or_else(|e| fail(&e.to_string()));
    }
    p
}

/// `lambda_max` over the grid (`b` fastest), in parallel.
fn lambda_map(system: System, base: &Params, a: &Axis, b: &Axis) -> Vec<f64> {
    grid(base, a, b, |_, _, p| lambda_max_or_nan(system, p))
}

struct Out {
    dir: PathBuf,
}

impl Out {
    fn create(&self, name: &str) -> BufWriter<File> {
        let path = self.dir.join(name);
        let f = File::create(&path)
            .unwrap_or_else(|e| fail(&format!("cannot create {}: {e}", path.display())));
        BufWriter::new(f)
    }

    /// One CSV holding one map per family value: `family,system,a,b,lambda_max`.
    fn family_maps(
        &self,
        name: &str,
        family: &str,
        cases: &[(System, f64, Params)],
        a: &Axis,
        b: &Axis,
    ) {
        let mut w = self.create(name);
        let res = (|| -> std::io::Result<()> {
            writeln!(w, "{family},system,{},{},lambda_max", a.name, b.name)?;
            for (system, fv, base) in cases {
                let lm = lambda_map(*system, base, a, b);
                let mut k = 0;
                for x in a.values() {
                    for y in b.values() {
                        writeln!(w, "{fv:e},{},{x:e},{y:e},{:e}", system.name(), lm[k])?;
                        k += 1;
                    }
                }
            }
            w.flush()
        })();
        res.unwrap_or_else(|e| fail(&format!("writing {name}: {e}")));
        eprintln!("paper_maps: wrote {name}");
    }
}

/// The k_p-k_d axes that several figures share: full (`n` points), coarse and zoomed on beta's
/// regions (`n / 2`).
struct Grids {
    kp: Axis,
    kd: Axis,
    kp_c: Axis,
    kd_c: Axis,
    kp_z: Axis,
    kd_z: Axis,
}

impl Grids {
    fn new(n: usize) -> Self {
        Self {
            kp: log_axis("k_p", 1e2, 1e7, n),
            kd: log_axis("k_d", 1e-1, 1e4, n),
            kp_c: log_axis("k_p", 1e2, 1e7, n / 2),
            kd_c: log_axis("k_d", 1e-1, 1e4, n / 2),
            // beta's regions fill about 1 % of the full axes.
            kp_z: log_axis("k_p", 3e3, 3e5, n / 2),
            kd_z: log_axis("k_d", 20.0, 2e3, n / 2),
        }
    }
}

/// Both systems at `base`, labelled `fv` in the family column.
fn both(base: &Params, fv: f64) -> Vec<(System, f64, Params)> {
    vec![(System::Alpha, fv, *base), (System::Beta, fv, *base)]
}

fn beta_only(c: &[(System, f64, Params)]) -> Vec<(System, f64, Params)> {
    c.iter().filter(|x| x.0 == System::Beta).cloned().collect()
}

/// `--out DIR`, `--grid N`, `--sim-grid N`.
fn parse_args() -> (PathBuf, usize, usize) {
    let mut dir = PathBuf::from("target/paper_maps");
    let mut n = 160usize;
    let mut n_sim = 100usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = |flag: &str| {
            args.next()
                .unwrap_or_else(|| fail(&format!("{flag} needs a value")))
        };
        match a.as_str() {
            "--out" => dir = PathBuf::from(val("--out")),
            "--grid" => n = val("--grid").parse().unwrap_or_else(|_| fail("--grid N")),
            "--sim-grid" => {
                n_sim = val("--sim-grid")
                    .parse()
                    .unwrap_or_else(|_| fail("--sim-grid N"))
            }
            other => fail(&format!("unknown argument '{other}'")),
        }
    }
    (dir, n, n_sim)
}

/// Figs. stabilityAreaPD2D and stabilityAreaPD3DAlongv0: the PD regions.
fn pd_maps(out: &Out, d: &Params, g: &Grids) {
    let pd = with(d, &[("k_i", 0.0)]);
    // Fig. stabilityAreaPD2D: PD (k_i = 0) at v_r = 10 mm/s.
    out.family_maps("pd_region.csv", "v_r", &both(&pd, d.v_r), &g.kp, &g.kd);

    // Fig. stabilityAreaPD3DAlongv0: the PD region as v_r varies (v_s / sqrt(2) is the worst case
    // of Eq. extremeSigma for alpha).
    let vrs = [0.002, 0.005, 0.01, d.v_s / 2f64.sqrt(), 0.02, 0.03, 0.05];
    let cases: Vec<_> = vrs
        .iter()
        .flat_map(|&v| both(&with(&pd, &[("v_r", v)]), v))
        .collect();
    out.family_maps("pd_region_vr.csv", "v_r", &cases, &g.kp_c, &g.kd_c);
    // beta's regions fill about 1 % of those axes: the same families on a zoomed grid.
    out.family_maps(
        "pd_region_vr_zoom.csv",
        "v_r",
        &beta_only(&cases),
        &g.kp_z,
        &g.kd_z,
    );
}

/// Figs. PIDstabilityComparison and stabilityAreaPD3DAlongki: the PID regions.
fn pid_maps(out: &Out, d: &Params, g: &Grids, n: usize) {
    // Fig. PIDstabilityComparison: k_i against k_p and k_d at v_r = 10 mm/s and in the decoupled
    // case |v_r| >> v_s (v_r = 100 v_s makes rho_f = exp(-1e4), i.e. 0).
    let v_far = 100.0 * d.v_s;
    let ki = log_axis("k_i", 1e3, 1e8, n);
    let mut cases = both(d, d.v_r);
    cases.extend(both(&with(d, &[("v_r", v_far)]), v_far));
    out.family_maps("pid_ki_kp.csv", "v_r", &cases, &ki, &g.kp);
    out.family_maps("pid_ki_kd.csv", "v_r", &cases, &ki, &g.kd);

    // Fig. stabilityAreaPD3DAlongki: the k_p-k_d region as k_i varies.
    let kis = [0.0, 1e5, 1e6, 3e6, 1e7];
    let cases: Vec<_> = kis
        .iter()
        .flat_map(|&k| both(&with(d, &[("k_i", k)]), k))
        .collect();
    out.family_maps("pid_region_ki.csv", "k_i", &cases, &g.kp_c, &g.kd_c);
    out.family_maps(
        "pid_region_ki_zoom.csv",
        "k_i",
        &beta_only(&cases),
        &g.kp_z,
        &g.kd_z,
    );
}

/// Figs. stabilityAreaPD3DAlongfi, designParamStability and massStability: beta's design
/// parameters.
fn design_maps(out: &Out, d: &Params, g: &Grids, n: usize) {
    // Fig. stabilityAreaPD3DAlongfi: beta's k_p-k_d region as mu_k and mu_c vary.
    let mus = [0.1, 0.3, 1.0, 3.0, 10.0];
    let cases: Vec<_> = mus
        .iter()
        .map(|&m| (System::Beta, m, with(d, &[("k_FI", m * d.k_fi)])))
        .collect();
    out.family_maps("fi_mu_k.csv", "mu_k", &cases, &g.kp_c, &g.kd_c);
    out.family_maps("fi_mu_k_zoom.csv", "mu_k", &cases, &g.kp_z, &g.kd_z);
    let mucs = [0.25, 1.0, 4.0, 16.0, 64.0];
    let cases: Vec<_> = mucs
        .iter()
        .map(|&m| (System::Beta, m, with(d, &[("c_FI", m * d.c_fi)])))
        .collect();
    out.family_maps("fi_mu_c.csv", "mu_c", &cases, &g.kp_c, &g.kd_c);
    out.family_maps("fi_mu_c_zoom.csv", "mu_c", &cases, &g.kp_z, &g.kd_z);

    // Fig. designParamStability: k_FI-c_FI and m_t-m_b maps of beta with the default gains
    // (axes in physical units; the figure divides by the defaults to show mu).
    let k_fi = log_axis("k_FI", 0.1 * d.k_fi, 10.0 * d.k_fi, n);
    let c_fi = log_axis("c_FI", 0.1 * d.c_fi, 100.0 * d.c_fi, n);
    out.family_maps(
        "design_kc.csv",
        "k_i",
        &[(System::Beta, d.k_i, *d)],
        &k_fi,
        &c_fi,
    );
    let m_t = log_axis("m_t", 0.2 * d.m_t, 5.0 * d.m_t, n);
    let m_b = log_axis("m_b", 0.2 * d.m_b, 5.0 * d.m_b, n);
    out.family_maps(
        "design_mass.csv",
        "k_i",
        &[(System::Beta, d.k_i, *d)],
        &m_t,
        &m_b,
    );

    // Fig. massStability: the m_t-m_b region as k_i and as mu_c vary.
    let m_t_c = log_axis("m_t", 0.2 * d.m_t, 5.0 * d.m_t, n / 2);
    let m_b_c = log_axis("m_b", 0.2 * d.m_b, 5.0 * d.m_b, n / 2);
    let cases: Vec<_> = [1e5, 3e5, 1e6, 3e6]
        .iter()
        .map(|&k| (System::Beta, k, with(d, &[("k_i", k)])))
        .collect();
    out.family_maps("mass_ki.csv", "k_i", &cases, &m_t_c, &m_b_c);
    let cases: Vec<_> = [0.25, 1.0, 4.0, 16.0]
        .iter()
        .map(|&m| (System::Beta, m, with(d, &[("c_FI", m * d.c_fi)])))
        .collect();
    out.family_maps("mass_mu_c.csv", "mu_c", &cases, &m_t_c, &m_b_c);
}

/// Fig. NumericalValidation: the simulated verdict maps.
fn numval_maps(out: &Out, d: &Params, n_sim: usize) {
    // Fig. NumericalValidation: beta verdict maps, each cell run until its verdict is certain,
    // with the analytic lambda_max of each cell.
    let s = VerdictSettings::default();
    let ki_s = log_axis("k_i", 1e4, 1e7, n_sim);
    let kp_s = log_axis("k_p", 1e3, 1e6, n_sim);
    let kd_s = log_axis("k_d", 1.0, 1e4, n_sim);
    let mut shares = out.create("numval_agreement.csv");
    writeln!(shares, "map,agreement,compared").unwrap_or_else(|e| fail(&e.to_string()));
    for (name, b) in [("numval_ki_kp.csv", &kp_s), ("numval_ki_kd.csv", &kd_s)] {
        let t1 = Instant::now();
        let cells =
            sweep_verdicts(System::Beta, d, &ki_s, b, &s).unwrap_or_else(|e| fail(&e.to_string()));
        let path: &Path = &out.dir.join(name);
        let f = File::create(path).unwrap_or_else(|e| fail(&e.to_string()));
        write_verdict_csv(BufWriter::new(f), &ki_s, b, &cells)
            .unwrap_or_else(|e| fail(&e.to_string()));
        let (share, compared) = agreement(&cells, b.n);
        writeln!(shares, "{name},{share:e},{compared}").unwrap_or_else(|e| fail(&e.to_string()));
        eprintln!(
            "paper_maps: wrote {name} ({} cells, {:.1} s; agreement {:.2} % of {compared})",
            cells.len(),
            t1.elapsed().as_secs_f64(),
            share * 100.0
        );
    }
    shares.flush().unwrap_or_else(|e| fail(&e.to_string()));
    eprintln!("paper_maps: wrote numval_agreement.csv");
}

fn main() {
    let (dir, n, n_sim) = parse_args();
    std::fs::create_dir_all(&dir)
        .unwrap_or_else(|e| fail(&format!("cannot create {}: {e}", dir.display())));
    let out = Out { dir };
    let d = Params::default();
    let g = Grids::new(n);
    let t0 = Instant::now();
    pd_maps(&out, &d, &g);
    pid_maps(&out, &d, &g, n);
    design_maps(&out, &d, &g, n);
    // Fig. locusAlpha: eigenvalues along k_p and along k_d (k_i = 1e6).
    root_locus(&out, &d, 400);
    eprintln!(
        "paper_maps: analysis maps done in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    if n_sim > 0 {
        numval_maps(&out, &d, n_sim);
    }
}

/// `system,path,k_p,k_d,omega_n,index,re,im,stable` for every eigenvalue along two paths: `k_p`
/// from 1e3 to 1e7 N/m (k_d default) and `k_d` from 1 to 1e4 N s/m (k_p default).
fn root_locus(out: &Out, d: &Params, n: usize) {
    let mut w = out.create("root_locus.csv");
    let mut wj = out.create("root_locus_jacobian.csv");
    let res = (|| -> std::io::Result<()> {
        writeln!(w, "system,path,k_p,k_d,omega_n,index,re,im,stable")?;
        writeln!(wj, "system,path,k_p,k_d,states,jacobian_row_major")?;
        for system in [System::Alpha, System::Beta] {
            let m = match system {
                System::Alpha => d.m_alpha(),
                System::Beta => d.m_t,
            };
            // With k_i > 0 the Jacobian keeps every state, in the model's order.
            let states = match system {
                System::Alpha => Alpha::STATE_NAMES.join(" "),
                System::Beta => Beta::STATE_NAMES.join(" "),
            };
            for path in ["k_p", "k_d"] {
                for k in 0..n {
                    let f = k as f64 / (n - 1) as f64;
                    let (k_p, k_d) = if path == "k_p" {
                        (10f64.powf(3.0 + 4.0 * f), d.k_d)
                    } else {
                        (d.k_p, 10f64.powf(4.0 * f))
                    };
                    let p = with(d, &[("k_p", k_p), ("k_d", k_d)]);
                    let Ok(st) = linear_stability(system, &p) else {
                        continue;
                    };
                    let omega_n = (k_p / m).sqrt();
                    let j = equilibrium_jacobian(system, &p)
                        .unwrap_or_else(|e| fail(&format!("Jacobian at {p:?}: {e}")));
                    let entries: Vec<String> = (0..j.nrows())
                        .flat_map(|r| (0..j.ncols()).map(move |c| (r, c)))
                        .map(|(r, c)| format!("{:e}", j[(r, c)]))
                        .collect();
                    writeln!(
                        wj,
                        "{},{path},{k_p:e},{k_d:e},{states},{}",
                        system.name(),
                        entries.join(" ")
                    )?;
                    for (i, ev) in st.eigenvalues.iter().enumerate() {
                        writeln!(
                            w,
                            "{},{path},{k_p:e},{k_d:e},{omega_n:e},{i},{:e},{:e},{}",
                            system.name(),
                            ev.re,
                            ev.im,
                            st.stable as u8
                        )?;
                    }
                }
            }
        }
        w.flush()?;
        wj.flush()
    })();
    res.unwrap_or_else(|e| fail(&format!("writing root_locus.csv: {e}")));
    eprintln!("paper_maps: wrote root_locus.csv, root_locus_jacobian.csv");
}
