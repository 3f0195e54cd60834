//! The verdicts the paper states (docs/MODEL.md, "Verdicts the paper states") reproduced by simulating the nonlinear systems, not
//! only by eigenvalues: from the paper's initial state, does the oscillation of the tracking error
//! die out, persist, or grow? Also the limit-cycle amplitudes of alpha and beta at
//! k_p = 6.5e5, k_i = 1e6, k_d = 20 (beta's clearly smaller).
//!
//! Writes the checked table to docs/verdicts_by_simulation.md, then asserts every row.

use motion_stage::analysis::linear_stability;
use motion_stage::model::{Params, System};
use std::fmt::Write as _;
use study::sweep::{measure, simulate, Measurement, SimSettings, Verdict};

/// What the paper says about one system in one case.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Paper {
    Stable,
    /// Unbounded growth of the error.
    Unbounded,
    /// Unstable fixed point, bounded oscillation.
    Bounded,
    /// Bounded and sticking: the sliding body's velocity reaches 0 every cycle.
    StickSlip,
    /// Bounded, and the sliding body never sticks.
    NoStickSlip,
    /// Bounded with a small amplitude of the table's velocity error (peak-to-peak below v_r / 2).
    SmallAmplitude,
    /// Bounded, not periodic.
    Chaotic,
}

impl Paper {
    fn text(self) -> &'static str {
        match self {
            Paper::Stable => "stable",
            Paper::Unbounded => "unstable, error grows without bound",
            Paper::Bounded => "unstable (bounded)",
            Paper::StickSlip => "unstable, stick-slip",
            Paper::NoStickSlip => "unstable, no stick-slip",
            Paper::SmallAmplitude => "unstable, small amplitude",
            Paper::Chaotic => "chaotic-looking oscillation",
        }
    }
}

struct Case {
    name: &'static str,
    changes: Vec<(&'static str, f64)>,
    alpha: Option<Paper>,
    beta: Option<Paper>,
}

fn cases() -> Vec<Case> {
    let d = Params::default();
    vec![
        Case {
            name: "default gains",
            changes: vec![],
            alpha: Some(Paper::Stable),
            beta: Some(Paper::Stable),
        },
        Case {
            name: "k_i = 4.5e6",
            changes: vec![("k_i", 4.5e6)],
            alpha: Some(Paper::Unbounded),
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "k_i = 1e5, k_d = 20",
            changes: vec![("k_i", 1e5), ("k_d", 20.0)],
            alpha: Some(Paper::StickSlip),
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "k_d = 1e3",
            changes: vec![("k_d", 1e3)],
            alpha: Some(Paper::Stable),
            beta: Some(Paper::SmallAmplitude),
        },
        Case {
            name: "mu_k = 3, mu_c = 0.25",
            changes: vec![("k_FI", 3.0 * d.k_fi), ("c_FI", 0.25 * d.c_fi)],
            alpha: None,
            beta: Some(Paper::NoStickSlip),
        },
        Case {
            name: "mu_t = 0.5",
            changes: vec![("m_t", 0.5 * d.m_t)],
            alpha: None,
            beta: Some(Paper::Stable),
        },
        Case {
            name: "mu_b = 2",
            changes: vec![("m_b", 2.0 * d.m_b)],
            alpha: None,
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "mu_t = 2",
            changes: vec![("m_t", 2.0 * d.m_t)],
            alpha: None,
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "mu_b = 0.5",
            changes: vec![("m_b", 0.5 * d.m_b)],
            alpha: None,
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "k_p = 6.5e5, k_i = 1e6, k_d = 20",
            changes: vec![("k_p", 6.5e5), ("k_d", 20.0)],
            alpha: Some(Paper::Bounded),
            beta: Some(Paper::Bounded),
        },
        Case {
            name: "k_p = 2e4, k_i = 8e6, k_d = 200",
            changes: vec![("k_i", 8e6)],
            alpha: None,
            beta: Some(Paper::Chaotic),
        },
    ]
}

/// Settings of every run: 6 s from rest, the last two 0.5 s windows compared.
fn settings() -> SimSettings {
    SimSettings {
        t_end: 6.0,
        window: 0.5,
        ..SimSettings::default()
    }
}

/// Distinct levels of the local maxima of `e` over the last two windows (maxima closer than 1 %
/// of the peak-to-peak count as one level): 1 for a simple periodic limit cycle, a few for a
/// periodic orbit with several humps, many for a non-periodic oscillation.
fn maxima_levels(system: System, p: &Params, s: &SimSettings) -> usize {
    let h = simulate(system, p, s.t_end, s.sample_dt, s.method, s.rtol).unwrap();
    let from = h.t.partition_point(|&t| t < s.t_end - 2.0 * s.window);
    let e = &h.e[from..];
    let mut peaks: Vec<f64> = (1..e.len() - 1)
        .filter(|&i| e[i] > e[i - 1] && e[i] >= e[i + 1])
        .map(|i| e[i])
        .collect();
    if peaks.is_empty() {
        return 0;
    }
    let ptp =
        e.iter().cloned().fold(f64::MIN, f64::max) - e.iter().cloned().fold(f64::MAX, f64::min);
    peaks.sort_by(f64::total_cmp);
    1 + peaks
        .windows(2)
        .filter(|w| w[1] - w[0] > 0.01 * ptp)
        .count()
}

struct Row {
    case: &'static str,
    system: System,
    paper: Paper,
    lambda_max: f64,
    m: Measurement,
    levels: Option<usize>,
    agrees: bool,
    why: String,
}

fn judge(paper: Paper, m: &Measurement, levels: Option<usize>, v_r: f64) -> (bool, String) {
    let stick = m.min_sliding_speed < 1e-3 * v_r;
    let v = m.verdict;
    match paper {
        Paper::Stable => (v == Verdict::Decays, format!("oscillation {}", v.name())),
        Paper::Unbounded => (v == Verdict::Grows, format!("error {}", v.name())),
        Paper::Bounded => (
            v == Verdict::Persists,
            format!("bounded oscillation: {}", v.name()),
        ),
        Paper::StickSlip => (
            v == Verdict::Persists && stick,
            format!("{}, sticks: {stick}", v.name()),
        ),
        Paper::NoStickSlip => (
            v == Verdict::Persists && !stick,
            format!("{}, sticks: {stick}", v.name()),
        ),
        Paper::SmallAmplitude => (
            v == Verdict::Persists && m.velocity_amplitude < 0.5 * v_r,
            format!(
                "{}, e' peak-to-peak {:.2} mm/s vs v_r = {} mm/s",
                v.name(),
                m.velocity_amplitude * 1e3,
                v_r * 1e3
            ),
        ),
        Paper::Chaotic => {
            let n = levels.unwrap_or(0);
            (
                v == Verdict::Persists && n >= 10,
                format!("{}, {n} distinct levels of the maxima of e", v.name()),
            )
        }
    }
}

fn um(x: f64) -> String {
    if x.is_finite() {
        format!("{:.4}", x * 1e6)
    } else {
        "unbounded".to_string()
    }
}

#[test]
fn notes_verdicts_hold_in_simulation_and_beta_limit_cycle_is_smaller() {
    let s = settings();
    let d = Params::default();
    let mut rows = Vec::new();
    for c in cases() {
        let mut p = d;
        for (k, v) in &c.changes {
            p.set(k, *v).unwrap();
        }
        for (system, paper) in [(System::Alpha, c.alpha), (System::Beta, c.beta)] {
            let Some(paper) = paper else { continue };
            let m = measure(system, &p, &s).unwrap();
            let levels = (paper == Paper::Chaotic || c.name.starts_with("k_p = 6.5e5"))
                .then(|| maxima_levels(system, &p, &s));
            let lambda_max = linear_stability(system, &p).unwrap().lambda_max;
            let (agrees, why) = judge(paper, &m, levels, p.v_r);
            rows.push(Row {
                case: c.name,
                system,
                paper,
                lambda_max,
                m,
                levels,
                agrees,
                why,
            });
        }
    }
    let lc = |sys: System| {
        rows.iter()
            .find(|r| r.case.starts_with("k_p = 6.5e5") && r.system == sys)
            .unwrap()
            .m
    };
    let (lc_a, lc_b) = (lc(System::Alpha), lc(System::Beta));

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# The paper's verdicts reproduced by simulation\n\n\
         Written by `cargo test -p study --test sim_verdicts` (study/tests/sim_verdicts.rs), which asserts every \
         row. Each run: the nonlinear system through the crate's integrator (method {:?}, rtol {:e}), \
         from rest at the origin with r = v_r t, v_r = 10 mm/s, for {} s; amplitudes are \
         peak-to-peak of the tracking error e = q_t - r over the last {} s and the {} s before. \
         Verdict: *decays* if the last amplitude is below {} nm or below {} x the previous one, \
         *grows* if above {} x the previous one or |e| exceeds {} m, else *persists*. Stick-slip: \
         the sliding body's speed falls below 1e-3 v_r in the last window.\n",
        s.method,
        s.rtol,
        s.t_end,
        s.window,
        s.window,
        s.settled_amplitude * 1e9,
        s.decay_ratio,
        s.growth_ratio,
        s.divergence_limit
    );
    let _ = writeln!(
        md,
        "## Limit cycle at k_p = 6.5e5 N/m, k_i = 1e6 N/(m s), k_d = 20 N s/m\n\n\
         | system | peak-to-peak of e [um] | peak-to-peak of e' [mm/s] |\n| --- | --- | --- |\n\
         | alpha | {} | {:.3} |\n| beta | {} | {:.3} |\n\n\
         beta / alpha amplitude ratio: {:.3} (asserted < 0.5).\n",
        um(lc_a.amplitude),
        lc_a.velocity_amplitude * 1e3,
        um(lc_b.amplitude),
        lc_b.velocity_amplitude * 1e3,
        lc_b.amplitude / lc_a.amplitude
    );
    let _ = writeln!(
        md,
        "## Verdicts\n\n| case | system | paper | lambda_max [1/s] | e p-p last [um] | \
         e p-p before [um] | min sliding speed [mm/s] | levels of maxima | simulation | agrees |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3} | {} | {} | {:.3} | {} | {} | {} |",
            r.case,
            r.system.name(),
            r.paper.text(),
            r.lambda_max,
            um(r.m.amplitude),
            um(r.m.previous_amplitude),
            r.m.min_sliding_speed * 1e3,
            r.levels.map_or("-".to_string(), |n| n.to_string()),
            r.why,
            if r.agrees { "yes" } else { "NO" }
        );
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/verdicts_by_simulation.md"
    );
    std::fs::write(path, &md).unwrap();
    println!("{md}");

    // The linear verdict and the simulated one agree wherever the paper calls a case stable.
    for r in &rows {
        assert!(
            r.agrees,
            "{} / {}: the paper says '{}', simulation: {} (lambda_max {}, maxima levels {:?})",
            r.case,
            r.system.name(),
            r.paper.text(),
            r.why,
            r.lambda_max,
            r.levels
        );
        assert_eq!(
            r.paper == Paper::Stable,
            r.lambda_max < 0.0,
            "{} / {}: linear verdict",
            r.case,
            r.system.name()
        );
    }
    assert!(lc_a.amplitude.is_finite() && lc_b.amplitude > 0.0);
    assert!(
        lc_b.amplitude < 0.5 * lc_a.amplitude,
        "beta's limit cycle {} m is not clearly smaller than alpha's {} m",
        lc_b.amplitude,
        lc_a.amplitude
    );
}
