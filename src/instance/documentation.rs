//! `documentation/index.html` of each FMU and the README's variable table, written from the
//! same variable table as the XML.

use super::model_description::{generated_guid, model_identifier, start_values};
use super::variables::{self, Kind, LogCategory, Slot, Variable};
use crate::model::Bound;
use crate::model::System;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn about(system: System) -> &'static str {
    match system {
        System::Alpha => {
            "<p>System &alpha; of the paper: the conventional stage. Table and bearing move as \
             one body of mass m<sub>t</sub> + m<sub>b</sub>; LuGre friction acts on it. States \
             [q_t, v_t, z, e_int].</p>"
        }
        System::Beta => {
            "<p>System &beta; of the paper: the stage with a friction isolator. The table \
             (m<sub>t</sub>, driven by the actuator) and the bearing (m<sub>b</sub>, carrying the \
             LuGre friction) are coupled by the isolator f<sub>FI</sub> = k<sub>FI</sub> \
             (q<sub>b</sub> - q<sub>t</sub>) + c<sub>FI</sub> (v<sub>b</sub> - v<sub>t</sub>). \
             States [q_t, q_b, v_t, v_b, z, e_int].</p>"
        }
    }
}

/// `Real`, `Integer`, `Boolean`, with the value mapping of the enumerated options.
fn type_text(v: &Variable) -> String {
    match v.kind {
        Kind::Real => "Real".to_string(),
        Kind::Integer => match v.option_type() {
            Some(e) => format!("Integer ({})", e.mapping()),
            None => "Integer".to_string(),
        },
        Kind::Boolean => "Boolean".to_string(),
        Kind::Enumeration(e) => format!("Enumeration ({})", e.mapping()),
    }
}

/// The type (enumerations by their type name), start value (enumerations by item name) and
/// allowed range of `v`, as the README and the HTML page show them.
fn cells(v: &Variable, start: Option<String>) -> (String, String, String) {
    let (kind, start) = match (v.kind, start) {
        (Kind::Enumeration(e), Some(s)) => {
            let item = s
                .parse::<usize>()
                .ok()
                .and_then(|k| e.items().get(k.wrapping_sub(1)).copied());
            (
                format!("Enumeration `{}`", e.type_name()),
                item.map_or(s, |(name, _)| format!("`{name}`")),
            )
        }
        (Kind::Integer, s) => ("Integer".to_string(), s.unwrap_or_default()),
        (_, s) => (type_text(v), s.unwrap_or_default()),
    };
    let range = match (v.slot, v.min(), v.max) {
        (Slot::Param(id), _, _) => match id.spec().bound {
            Bound::Any => String::new(),
            b => b.symbol().to_string(),
        },
        (_, Some(lo), Some(hi)) => format!("{lo:e} .. {hi}"),
        (_, Some(lo), None) => format!(">= {lo}"),
        (_, None, Some(hi)) => format!("<= {hi}"),
        (_, None, None) => String::new(),
    };
    (kind, start, range)
}

/// Markers around the generated variable table in README.md.
pub const README_MARKERS: (&str, &str) = ("<!-- gen:variables -->", "<!-- /gen:variables -->");

/// The README's variable table (Markdown): every variable of both FMUs, those only System beta
/// has marked "(beta)", with the start values a fresh instance reports and the allowed ranges.
pub fn readme_variable_table() -> String {
    // Beta has every variable; the start values of the shared ones are the same in alpha.
    let starts = start_values(System::Beta);
    let mut t = String::from(
        "| name | valueReference | type | causality / variability | unit | start | range | \
         description |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (v, start) in variables::of_system(System::Beta).zip(starts) {
        let name = if v.in_system(System::Alpha) {
            format!("`{}`", v.name)
        } else {
            format!("`{}` (beta)", v.name)
        };
        let (kind, start, range) = cells(v, start);
        t.push_str(&format!(
            "| {name} | {} | {kind} | {} / {} | {} | {start} | {range} | {} |\n",
            v.vr,
            v.causality.name(),
            v.variability.name(),
            v.unit.unwrap_or(""),
            v.full_description().replace('|', "\\|"),
        ));
    }
    t
}

/// `text` with the part between `markers` replaced by `table`; `None` if a marker is missing.
fn fill_between(text: &str, markers: (&str, &str), table: &str) -> Option<String> {
    let (open, close) = markers;
    let a = text.find(open)? + open.len();
    let b = a + text[a..].find(close)?;
    Some(format!("{}\n{table}{}", &text[..a], &text[b..]))
}

/// `readme` with the text between [`README_MARKERS`] replaced by [`readme_variable_table`];
/// `None` if the markers are missing.
pub fn fill_readme(readme: &str) -> Option<String> {
    fill_between(readme, README_MARKERS, &readme_variable_table())
}

/// Markers around the generated parameter table in docs/MODEL.md.
pub const MODEL_MARKERS: (&str, &str) = ("<!-- gen:params -->", "<!-- /gen:params -->");

/// A number as a person writes it: `2.2e6`, `0.0167`, `1`.
fn short(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e4).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// docs/MODEL.md's parameter table (Markdown) from [`crate::model::PARAMS`].
pub fn model_parameter_table() -> String {
    let mut t = String::from(
        "| name | symbol | unit | default | allowed | meaning |\n\
         | --- | --- | --- | --- | --- | --- |\n",
    );
    for s in &crate::model::PARAMS {
        let mut allowed = s.bound.symbol().to_string();
        if let Some(lower) = s.at_least {
            allowed.push_str(&format!(", >= `{}`", lower.name()));
        }
        let beta = if s.beta_only { " (beta)" } else { "" };
        t.push_str(&format!(
            "| `{}` | ${}$ | {} | {} | {allowed} | {}{beta} |\n",
            s.name,
            s.symbol,
            s.unit,
            short(s.default),
            s.description,
        ));
    }
    t
}

/// `doc` with the text between [`MODEL_MARKERS`] replaced by [`model_parameter_table`];
/// `None` if the markers are missing.
pub fn fill_model_doc(doc: &str) -> Option<String> {
    fill_between(doc, MODEL_MARKERS, &model_parameter_table())
}

/// One table row per variable of `system`.
fn variable_rows(system: System) -> String {
    let mut rows = String::new();
    for (v, start) in variables::of_system(system).zip(start_values(system)) {
        let (_, start, range) = cells(v, start);
        let kind = type_text(v);
        let causality = v.causality.name();
        let variability = v.variability.name();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{causality} / \
             {variability}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(v.name),
            v.vr,
            esc(&kind),
            esc(v.unit.unwrap_or("")),
            esc(start.trim_matches('`')),
            esc(&range),
            esc(v.description)
        ));
    }
    rows
}

/// One table row per log category.
fn category_rows() -> String {
    let mut categories = String::new();
    for c in LogCategory::ALL {
        categories.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n",
            esc(c.name()),
            if c.default_on() { "yes" } else { "no" },
            esc(c.description())
        ));
    }
    categories
}

/// The parts of the page that are the same for both systems: equations, options, tolerance.
const NOTES_HTML: &str = r#"<p>LuGre friction: z' = v - |v| z / g(v), g(v) = (f_C + (f_S - f_C) exp(-(v/v_s)<sup>2</sup>)) /
sigma_0, f_f = sigma_0 z + sigma_1 z' + sigma_2 v. Controller: u = -k_p e - k_i e_int - k_d e'
+ (m_t + m_b) r'' with e = q_t - r and e_int the integral of e. The reference is the internal
ramp r = v_r t or the inputs r, r_dot, r_ddot (<code>reference_source</code>); with
<code>use_internal_controller = false</code> the input F_ext is the whole actuator force.</p>
<p>In Co-Simulation an internal adaptive integrator (<code>solver</code>, <code>rel_tol</code>,
<code>max_step</code>; the tolerance of fmi2SetupExperiment is used unless rel_tol is set)
lands exactly on every communication point. <code>lambda_max</code> and
<code>linearly_stable</code> are the paper's linear stability analysis at the slipping
equilibrium for v_r and the current gains; they are updated when k_p, k_i or k_d are retuned.
With v_r = 0 there is no slipping equilibrium: a warning is logged, linearly_stable is false and
fmi2GetReal refuses lambda_max as undefined (never fmi2OK with NaN).</p>

<p>The options <code>reference_source</code> and <code>solver</code> are Enumerations and have
Integer forms <code>reference_source_int</code> and <code>solver_int</code> with the same values,
for importers that ignore Enumerations (libcosim). Both forms hold one value: a non-default value
set through either wins over the default set through the other, and two different non-default
values are refused with an error.</p>

<h2>Tolerance</h2>
<p>The internal integrator aims at a global error of about <code>rel_tol</code> relative to the
signal ranges. Unless <code>rel_tol</code> is set, the tolerance passed to fmi2SetupExperiment
replaces its default 1e-6 (clamped to [1e-12, 0.1]); importers that pass 1e-4 (OMSimulator,
FMI++) therefore get results that differ from FMPy's (which passes none in Co-Simulation) at
the 1e-4 level. For the same numbers in every importer, set <code>rel_tol</code>: an explicit
value wins over the experiment's tolerance.</p>"#;

/// The HTML page of `system`'s FMU; `figures` is the HTML of its Figures section (fmu-build
/// draws the schematic and simulates a default run for it).
pub fn index_html(system: System, figures: &str) -> String {
    let id = model_identifier(system);
    let rows = variable_rows(system);
    let categories = category_rows();
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{id}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }}
code, pre {{ background: #f4f4f4; }}
</style>
</head>
<body>
<h1>{id}</h1>
<p>FMI 2.0 FMU (Model Exchange and Co-Simulation) of a precision motion stage with LuGre
friction, a PID controller with feedforward and a reference generator, after "Friction Induced
Instability and Vibration in a Precision Motion Stage with a Friction Isolator" (Wang, Dong,
Barry, Okwudire). GUID <code>{guid}</code>.</p>

<h2>Model</h2>
{about}
{notes}

<h2>Logging</h2>
<p>Errors and warnings are always passed to the logger. With loggingOn = true and no category
named in fmi2SetDebugLogging, the categories marked "default" are logged; naming categories logs
exactly those.</p>
<table>
<tr><th>category</th><th>default</th><th>what</th></tr>
{categories}</table>

<h2>Figures</h2>
{figures}

<h2>Variables</h2>
<table>
<tr><th>name</th><th>valueReference</th><th>type</th><th>causality / variability</th><th>unit</th><th>start</th><th>range</th><th>description</th></tr>
{rows}</table>

<h2>Quick start (Python, FMPy)</h2>
<pre>
from fmpy import simulate_fmu
res = simulate_fmu("{id}.fmu", fmi_type="CoSimulation", stop_time=2.0, output_interval=1e-3,
                   start_values={{"k_p": 2e4, "k_i": 1e6, "k_d": 200}})
print(res["q_t"][-1], res["e"][-1])
</pre>
</body>
</html>
"#,
        guid = generated_guid(system),
        about = about(system),
        notes = NOTES_HTML,
    )
}
