//! Pictures for each FMU's `documentation/index.html`: a schematic of the stage and a plot of
//! its default run, so that users see what the model is before reading the variable table.
//!
//! Both are SVG text, to be inlined into the HTML. The plot is computed here, through the Rust
//! API, when the FMUs are built: no Python and no image files are involved.

use motion_stage::model::{Params, System};
use motion_stage::solver::Method;
use std::fmt::Write;
use study::sweep::simulate;

/// Hand-drawn schematic of System alpha (`beta = false`) or System beta (`beta = true`): table,
/// bearing, isolator spring and damper (beta), friction interface, actuator force.
pub fn schematic_svg(beta: bool) -> &'static str {
    if beta {
        include_str!("../assets/stage_beta.svg")
    } else {
        include_str!("../assets/stage_alpha.svg")
    }
}

/// Length of the plotted default run [s] (the FMU's DefaultExperiment).
const T_END: f64 = 2.0;
const WIDTH: f64 = 560.0;
const HEIGHT: f64 = 320.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 36.0;
const BOTTOM: f64 = 50.0;

/// A step of 1, 2 or 5 times a power of ten giving about `n` intervals over `span`.
fn nice_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(f64::MIN_POSITIVE);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// The plot's frame, grid, tick labels and axis titles, and the zero line, for `e` in
/// `[lo, hi]` µm with ticks every `ystep`.
fn frame(svg: &mut String, lo: f64, hi: f64, ystep: f64) {
    let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let px = |t: f64| LEFT + pw * t / T_END;
    let py = |v: f64| TOP + ph * (hi - v) / (hi - lo);
    let _ = write!(
        svg,
        r##"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="#222"/>"##
    );
    let n_y = ((hi - lo) / ystep).round() as i64;
    for k in 0..=n_y {
        let v = lo + k as f64 * ystep;
        let y = py(v);
        let label = if ystep >= 1.0 {
            format!("{v:.0}")
        } else {
            let digits = (-ystep.log10().floor()) as usize;
            format!("{v:.digits$}")
        };
        let _ = write!(
            svg,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"##,
            LEFT + pw,
            LEFT - 6.0,
            y + 4.0
        );
    }
    for k in 0..=4 {
        let t = k as f64 * 0.5;
        let x = px(t);
        let _ = write!(
            svg,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{t:.1}</text>"##,
            TOP + ph,
            TOP + ph + 16.0
        );
    }
    let _ = write!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">time t [s]</text>"#,
        LEFT + pw / 2.0,
        HEIGHT - 10.0
    );
    let _ = write!(
        svg,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">tracking error e [µm]</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0
    );
    if lo < 0.0 && hi > 0.0 {
        let y0 = py(0.0);
        let _ = write!(
            svg,
            r##"<line x1="{LEFT}" y1="{y0:.1}" x2="{:.1}" y2="{y0:.1}" stroke="#888"/>"##,
            LEFT + pw
        );
    }
}

/// SVG line plot of the tracking error `e = q_t - r` in um over the default 2 s run (default
/// parameters, internal ramp r = v_r t, start at rest at the origin). If the simulation cannot
/// run, the SVG says so instead of plotting.
pub fn default_run_svg(beta: bool) -> String {
    let system = if beta { System::Beta } else { System::Alpha };
    let mut svg = String::new();
    let _ = write!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let name = if beta { "β" } else { "α" };
    let _ = write!(
        svg,
        r#"<text x="{}" y="20" text-anchor="middle" font-size="14" font-weight="bold">System {name}, default run: tracking error e = q_t − r</text>"#,
        WIDTH / 2.0
    );
    let history = match simulate(system, &Params::default(), T_END, 2e-3, Method::Auto, 1e-7) {
        Ok(h) if !h.t.is_empty() => h,
        Ok(_) | Err(_) => {
            let _ = write!(
                svg,
                r#"<text x="{}" y="{}" text-anchor="middle">simulation of the default run failed</text></svg>"#,
                WIDTH / 2.0,
                HEIGHT / 2.0
            );
            return svg;
        }
    };
    let e_um: Vec<f64> = history.e.iter().map(|e| e * 1e6).collect();
    let (mut lo, mut hi) = e_um
        .iter()
        .fold((0.0f64, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    if hi - lo < 1e-12 {
        hi += 1.0;
        lo -= 1.0;
    }
    let ystep = nice_step(hi - lo, 6.0);
    lo = (lo / ystep).floor() * ystep;
    hi = (hi / ystep).ceil() * ystep;
    let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let px = |t: f64| LEFT + pw * t / T_END;
    let py = |v: f64| TOP + ph * (hi - v) / (hi - lo);

    frame(&mut svg, lo, hi, ystep);
    // The curve.
    svg.push_str(r##"<polyline fill="none" stroke="#1f5fa8" stroke-width="1.6" points=""##);
    for (t, v) in history.t.iter().zip(&e_um) {
        let _ = write!(svg, "{:.2},{:.2} ", px(*t), py(*v));
    }
    svg.push_str(r#""/></svg>"#);
    svg
}

/// The body of the documentation's "Figures" section: the schematic and the default run.
pub fn figures_html(beta: bool) -> String {
    format!(
        "<figure>{}<figcaption>Schematic of System {}.</figcaption></figure>\n\
         <figure>{}<figcaption>Default run (default parameters, r = v_r t, 2 s), computed when \
         the FMU was built.</figcaption></figure>\n",
        schematic_svg(beta),
        if beta { "beta" } else { "alpha" },
        default_run_svg(beta)
    )
}

/// The Platforms section: the binaries this FMU carries.
pub fn platforms_html(folders: &[(&str, &str)]) -> String {
    let mut rows = String::new();
    for (folder, runs_on) in folders {
        let _ = writeln!(
            rows,
            "<tr><td><code>binaries/{folder}</code></td><td>{runs_on}</td></tr>"
        );
    }
    format!(
        "<h2 id=\"platforms\">Platforms</h2>\n<p>Binaries in this FMU, all from the same source, \
         with the same modelDescription.xml:</p>\n<table>\n<tr><th>folder</th><th>runs on</th>\
         </tr>\n{rows}</table>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn polyline_points(svg: &str) -> Vec<(f64, f64)> {
        let start = svg.find("points=\"").expect("a polyline") + 8;
        let end = start + svg[start..].find('"').expect("closing quote");
        svg[start..end]
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').expect("x,y");
                (x.parse().expect("x"), y.parse().expect("y"))
            })
            .collect()
    }

    #[test]
    fn figures_hold_the_schematic_and_the_plot() {
        let html = figures_html(true);
        assert_eq!(html.matches("<svg").count(), 2);
        assert!(html.contains("k_FI"), "beta's schematic");
        assert!(
            !figures_html(false).contains("k_FI"),
            "alpha has no isolator"
        );
    }

    #[test]
    fn schematics_are_distinct_svg_documents() {
        for beta in [false, true] {
            let s = schematic_svg(beta);
            assert!(s.trim_start().starts_with("<svg") && s.trim_end().ends_with("</svg>"));
            assert!(s.contains("f_f") && s.contains("actuator"));
        }
        assert!(schematic_svg(true).contains("k_FI") && schematic_svg(true).contains("c_FI"));
        assert!(!schematic_svg(false).contains("k_FI"));
    }

    #[test]
    fn default_run_plot_spans_the_frame_and_ends_settled() {
        for beta in [false, true] {
            let svg = default_run_svg(beta);
            assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
            assert!(svg.contains("[µm]") && svg.contains("time t [s]"));
            let pts = polyline_points(&svg);
            assert_eq!(pts.len(), 1001, "2 s sampled every 2 ms");
            // Inside the frame.
            for &(x, y) in &pts {
                assert!((LEFT - 0.01..=WIDTH - RIGHT + 0.01).contains(&x));
                assert!((TOP - 0.01..=HEIGHT - BOTTOM + 0.01).contains(&y));
            }
            // The start at e = 0 and the curve's extremes: the ramp starts with the stage at
            // rest, so e first goes negative (lags the reference), then the PID settles it.
            let y_first = pts[0].1;
            let y_max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
            assert!(y_max > y_first + 10.0, "e dips below its start");
            // The default gains are stable for both systems: the last 0.1 s is flat near e = 0.
            let tail = &pts[pts.len() - 50..];
            let spread = tail.iter().map(|p| p.1).fold(f64::MIN, f64::max)
                - tail.iter().map(|p| p.1).fold(f64::MAX, f64::min);
            assert!(spread < 1.0, "settled: tail spread {spread} px");
            assert!((tail[0].1 - y_first).abs() < 2.0, "back at e = 0");
        }
    }
}
