//! Long Co-Simulation runs at 1 kHz communication. At every step the FMU's time
//! (fmi2LastSuccessfulTime, and the internal ramp r_ref = v_r t, which the model evaluates at its
//! own time) equals the communication time k h to 1e-12 relative; no drift; VmRSS flat.
//!
//! CI: `cargo test --test hard_long_run -- --nocapture` (10 s simulated, both systems).
//! Full: `LONG_RUN_SECONDS=1000 cargo test --release --test hard_long_run -- --nocapture`
//! (1e6 doSteps per system).

#[path = "hard_common/fmi.rs"]
mod fmi;
mod hard_common;

use fmi::*;

use motion_stage as _;

const H: f64 = 1e-3;

fn long_run(md: &ModelDescription, seconds: f64) {
    let fmu = Fmu::instantiate(md, CO_SIMULATION, "long", false);
    fmu.init();
    let (s, v) = fmu.get_real(&[md.vr("v_r")]);
    assert_eq!(s, OK);
    let v_r = v[0];
    let vrs = [md.vr("r_ref"), md.vr("q_t"), md.vr("e")];
    let n = (seconds / H).round() as u64;
    let (mut worst_t, mut worst_r, mut worst_e) = (0.0f64, 0.0f64, 0.0f64);
    let rss0 = hard_common::vm_rss_kib();
    let mut rss_max = rss0;
    for k in 0..n {
        // The master's clock: k h, not an accumulated sum.
        let tc = k as f64 * H;
        let st = fmu.do_step(tc, H);
        assert_eq!(st, OK, "{} doStep at {tc}", md.model_identifier);
        let t = (k + 1) as f64 * H;
        let mut last = f64::NAN;
        assert_eq!(unsafe { fmi2GetRealStatus(fmu.c, 2, &mut last) }, OK);
        let rel = (last - t).abs() / t;
        worst_t = worst_t.max(rel);
        assert!(
            rel <= 1e-12,
            "step {k}: fmi2LastSuccessfulTime {last} vs {t} (rel {rel:e})"
        );
        let (s, out) = fmu.get_real(&vrs);
        assert_eq!(s, OK);
        assert!(out.iter().all(|x| x.is_finite()), "step {k}: {out:?}");
        let rr = (out[0] - v_r * t).abs() / (v_r * t).abs();
        worst_r = worst_r.max(rr);
        assert!(
            rr <= 1e-12,
            "step {k}: r_ref {} vs v_r t {} (rel {rr:e})",
            out[0],
            v_r * t
        );
        if t > 1.0 {
            worst_e = worst_e.max(out[2].abs());
        }
        if k % 100_000 == 0 {
            rss_max = rss_max.max(hard_common::vm_rss_kib());
        }
    }
    let rss1 = hard_common::vm_rss_kib();
    println!(
        "long run {}: {n} doSteps of {H} s ({seconds} s simulated); worst relative time error \
         {worst_t:e} (fmi2LastSuccessfulTime), {worst_r:e} (r_ref); max |e| after 1 s {worst_e:e} m; \
         VmRSS {rss0} -> {rss1} KiB (max {rss_max})",
        md.model_identifier
    );
    // The default gains are stable: the tracking error stays small over the whole run.
    assert!(worst_e < 1e-3, "tracking error grew to {worst_e}");
    assert!(
        rss1.max(rss_max) - rss0 < 1024,
        "VmRSS grew from {rss0} to {rss1} KiB"
    );
}

#[test]
fn long_run_alpha() {
    let s = hard_common::env_u64("LONG_RUN_SECONDS", 10) as f64;
    long_run(&ModelDescription::load("MotionStageAlpha"), s);
}

#[test]
fn long_run_beta() {
    let s = hard_common::env_u64("LONG_RUN_SECONDS", 10) as f64;
    long_run(&ModelDescription::load("MotionStageBeta"), s);
}
