//! Argument parsing and output of the `stability` example, kept here so that tests can reach it.
//!
//! ```text
//! stability [--system alpha|beta] [--set NAME=VALUE]... [--json]
//!           [--map NAME:LO:HI:N[:lin|log]]... [--out FILE]
//! ```
//! Without `--map`: eigenvalues at the slipping equilibrium (a table, or one JSON object with
//! `--json`). With one or two `--map`: CSV of `lambda_max` over the grid (one axis: a sweep).
//! Output goes to `--out` if given, else to stdout. `--set` applies plain parameters first, then
//! the scaling factors `mu_k`, `mu_c`, `mu_t`, `mu_b` to the values reached.

use serde::Serialize;
use std::fmt;
use std::io::Write;

use crate::maps::{root_locus, stability_map, Axis, AxisError, MapError, ParamName, StabilityMap};
use motion_stage::analysis::{linear_stability, AnalysisError, Stability};
use motion_stage::model::{ParamError, Params, System};

pub const USAGE: &str = "usage: stability [--system alpha|beta] [--set NAME=VALUE]... [--json] \
[--map NAME:LO:HI:N[:lin|log]]... [--out FILE]";

/// What the command line asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct CliArgs {
    pub system: System,
    /// In command-line order; plain parameters are applied before scaling factors.
    pub sets: Vec<(ParamName, f64)>,
    pub json: bool,
    pub maps: Vec<Axis>,
    pub out: Option<String>,
    pub help: bool,
}

/// A command-line error; every one is reported in one line and exits with status 2.
#[derive(Clone, Debug, PartialEq)]
pub enum CliError {
    Usage(String),
    UnknownParam(String),
    BadValue { what: String, value: String },
    InvalidParams(ParamError),
    Analysis(AnalysisError),
    Map(MapError),
    Io(String),
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage(m) => write!(f, "{m} ({USAGE})"),
            CliError::UnknownParam(n) => write!(f, "{}", AxisError::UnknownParam(n.clone())),
            CliError::BadValue { what, value } => {
                write!(f, "malformed value for {what}: '{value}'")
            }
            CliError::InvalidParams(e) => write!(f, "{e}"),
            CliError::Analysis(e) => write!(f, "{e}"),
            CliError::Map(e) => write!(f, "{e}"),
            CliError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for CliError {}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        2
    }
}

fn number(what: &str, s: &str) -> Result<f64, CliError> {
    s.trim().parse::<f64>().map_err(|_| CliError::BadValue {
        what: what.to_string(),
        value: s.to_string(),
    })
}

fn param_name(s: &str) -> Result<ParamName, CliError> {
    ParamName::parse(s).ok_or_else(|| CliError::UnknownParam(s.to_string()))
}

/// Parses `NAME:LO:HI:N[:lin|log]`.
pub fn parse_axis(spec: &str) -> Result<Axis, CliError> {
    Axis::parse(spec).map_err(|e| CliError::Map(e.into()))
}

/// Parses the arguments after the program name.
pub fn parse_args<I, S>(args: I) -> Result<CliArgs, CliError>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let mut out = CliArgs {
        system: System::Beta,
        sets: Vec::new(),
        json: false,
        maps: Vec::new(),
        out: None,
        help: false,
    };
    let args: Vec<String> = args.into_iter().map(|s| s.as_ref().to_string()).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| CliError::Usage(format!("{flag} needs a value")))
        };
        match a.as_str() {
            "--system" => {
                let s = value("--system")?;
                out.system = match s.as_str() {
                    "alpha" => System::Alpha,
                    "beta" => System::Beta,
                    _ => {
                        return Err(CliError::BadValue {
                            what: "--system (alpha or beta)".into(),
                            value: s,
                        })
                    }
                };
            }
            "--set" => {
                let s = value("--set")?;
                let (name, v) = s.split_once('=').ok_or_else(|| CliError::BadValue {
                    what: "--set (expected NAME=VALUE)".into(),
                    value: s.clone(),
                })?;
                let pname = param_name(name.trim())?;
                out.sets.push((pname, number(pname.as_str(), v)?));
            }
            "--map" => {
                let s = value("--map")?;
                if out.maps.len() == 2 {
                    return Err(CliError::Usage("at most two --map axes".into()));
                }
                out.maps.push(parse_axis(&s)?);
            }
            "--out" => out.out = Some(value("--out")?),
            "--json" => out.json = true,
            "--help" | "-h" => out.help = true,
            other => return Err(CliError::Usage(format!("unknown argument '{other}'"))),
        }
    }
    Ok(out)
}

/// The parameter set: defaults, then plain `--set` values, then scaling factors (which multiply
/// the value reached so far); validated.
pub fn params_from(args: &CliArgs) -> Result<Params, CliError> {
    let mut p = Params::default();
    for (n, v) in &args.sets {
        if let ParamName::Plain(_) = n {
            n.apply(&mut p, &Params::default(), *v);
        }
    }
    let base = p;
    for (n, v) in &args.sets {
        if let ParamName::Scale { .. } = n {
            n.apply(&mut p, &base, *v);
        }
    }
    p.validate().map_err(CliError::InvalidParams)?;
    Ok(p)
}

#[derive(Serialize)]
struct StabilityJson<'a> {
    system: &'a str,
    eigenvalues: Vec<[f64; 2]>,
    lambda_max: f64,
    stable: bool,
}

/// `{"system":..,"eigenvalues":[[re,im],..],"lambda_max":..,"stable":..}`, one line.
pub fn stability_json(s: &Stability) -> String {
    let j = StabilityJson {
        system: s.system.name(),
        eigenvalues: s.eigenvalues.iter().map(|c| [c.re, c.im]).collect(),
        lambda_max: s.lambda_max,
        stable: s.stable,
    };
    serde_json::to_string(&j).unwrap_or_default()
}

/// A readable table of the eigenvalues.
pub fn stability_table(s: &Stability, p: &Params) -> String {
    let mut t = format!(
        "System {} at the slipping equilibrium (v_r = {} m/s, k_p = {}, k_i = {}, k_d = {})\n",
        s.system.name(),
        p.v_r,
        p.k_p,
        p.k_i,
        p.k_d
    );
    t += &format!(
        "{:>3}  {:>16}  {:>16}\n",
        "#", "real part [1/s]", "imag part [1/s]"
    );
    for (i, c) in s.eigenvalues.iter().enumerate() {
        t += &format!("{:>3}  {:>16.6e}  {:>16.6e}\n", i + 1, c.re, c.im);
    }
    t += &format!(
        "lambda_max = {:.6e} 1/s: {}\n",
        s.lambda_max,
        if s.stable { "stable" } else { "unstable" }
    );
    t
}

/// Writes the map as CSV: header `x,y,lambda_max`, the second axis running fastest.
pub fn write_map_csv(m: &StabilityMap, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "{},{},lambda_max", m.x.name.as_str(), m.y.name.as_str())?;
    for (ix, x) in m.xs.iter().enumerate() {
        for (iy, y) in m.ys.iter().enumerate() {
            writeln!(w, "{x},{y},{}", m.get(ix, iy))?;
        }
    }
    Ok(())
}

fn io(e: std::io::Error) -> CliError {
    CliError::Io(format!("write failed: {e}"))
}

/// Runs the parsed command, writing results to `stdout` (or to `--out`).
pub fn run(args: &CliArgs, stdout: &mut dyn Write) -> Result<(), CliError> {
    if args.help {
        writeln!(stdout, "{USAGE}").map_err(io)?;
        return Ok(());
    }
    let p = params_from(args)?;
    let mut file;
    let sink: &mut dyn Write = match &args.out {
        Some(path) => {
            file = std::io::BufWriter::new(
                std::fs::File::create(path)
                    .map_err(|e| CliError::Io(format!("cannot create {path}: {e}")))?,
            );
            &mut file
        }
        _ => stdout,
    };
    match args.maps.as_slice() {
        [] => {
            let s = linear_stability(args.system, &p).map_err(CliError::Analysis)?;
            let text = if args.json {
                stability_json(&s) + "\n"
            } else {
                stability_table(&s, &p)
            };
            sink.write_all(text.as_bytes()).map_err(io)?;
        }
        [x] => {
            let pts =
                root_locus(args.system, &p, std::slice::from_ref(x)).map_err(CliError::Map)?;
            writeln!(sink, "{},lambda_max", x.name.as_str()).map_err(io)?;
            for pt in pts {
                let lm = pt.stability.as_ref().map_or(f64::NAN, |s| s.lambda_max);
                writeln!(sink, "{},{lm}", pt.values[0]).map_err(io)?;
            }
        }
        [x, y, ..] => {
            let m = stability_map(args.system, &p, x, y);
            write_map_csv(&m, sink).map_err(io)?;
        }
    }
    sink.flush().map_err(io)
}
