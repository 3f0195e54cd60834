//! The verdict-until-certain sweep (`sweep::sweep_verdicts`) against the linear analysis on a
//! small beta grid over the paper's k_i-k_p plane (Fig. NumericalValidation).

use motion_stage::analysis::linear_stability;
use motion_stage::model::{Params, System};
use study::sweep::{agreement, sweep_verdicts, Axis, Verdict, VerdictSettings};

#[test]
fn verdicts_agree_with_lambda_max_outside_the_boundary_band() {
    let n = 12;
    let a = Axis::log("k_i", 1e4, 1e7, n).unwrap();
    let b = Axis::log("k_p", 1e3, 1e6, n).unwrap();
    let s = VerdictSettings::default();
    let cells = sweep_verdicts(System::Beta, &Params::default(), &a, &b, &s).unwrap();
    assert_eq!(cells.len(), n * n);

    // The analytic verdict of each cell, recomputed here.
    let stable: Vec<bool> = cells
        .iter()
        .map(|c| {
            let p = Params {
                k_i: c.a,
                k_p: c.b,
                ..Params::default()
            };
            linear_stability(System::Beta, &p).unwrap().lambda_max < 0.0
        })
        .collect();
    let (mut agree, mut compared) = (0, 0);
    for i in 0..n {
        for j in 0..n {
            let here = stable[i * n + j];
            let band = (i.saturating_sub(1)..=(i + 1).min(n - 1)).any(|ii| {
                (j.saturating_sub(1)..=(j + 1).min(n - 1)).any(|jj| stable[ii * n + jj] != here)
            });
            if band {
                continue;
            }
            let d = cells[i * n + j].decision.expect("every cell is valid");
            assert!(d.certain, "cell {i},{j} undecided: {d:?}");
            compared += 1;
            agree += usize::from((d.verdict == Verdict::Decays) == here);
        }
    }
    let (share, counted) = agreement(&cells, n);
    assert_eq!(counted, compared);
    assert!((share - agree as f64 / compared as f64).abs() < 1e-12);
    assert!(compared >= n * n / 2, "{compared} cells outside the band");
    assert!(share >= 0.99, "agreement {share} over {compared} cells");

    // Both verdicts occur outside the band, and some stable cells settle only after the fixed
    // 4 s horizon that the first version of the figure used.
    let settled: Vec<_> = cells
        .iter()
        .filter_map(|c| c.decision)
        .filter(|d| d.verdict == Verdict::Decays)
        .collect();
    assert!(!settled.is_empty() && settled.len() < n * n);
    assert!(
        settled.iter().any(|d| d.t_decided > 4.0),
        "no slow decay in the grid: {settled:?}"
    );
    for d in &settled {
        assert!(d.amplitude <= s.settle_ratio * d.start_amplitude, "{d:?}");
    }
}
