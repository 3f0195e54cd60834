//! Parameter axes and the one grid loop of every map and sweep.
//!
//! An axis names any parameter by its FMU name, or one of the paper's scaling factors `mu_k`,
//! `mu_c`, `mu_t`, `mu_b` (`k_FI = mu_k k_FI0`, `c_FI = mu_c c_FI0`, `m_t = mu_t m_t0`,
//! `m_b = mu_b m_b0`), where the `..0` values are those of the base parameter set.

use rayon::prelude::*;
use std::fmt;

use motion_stage::model::{ParamId, Params, PARAMS};

/// The scaling factors of the paper's parameter study and the parameter each one scales.
pub const SCALES: [(&str, ParamId); 4] = [
    ("mu_k", ParamId::KFi),
    ("mu_c", ParamId::CFi),
    ("mu_t", ParamId::MT),
    ("mu_b", ParamId::MB),
];

/// A parameter that an axis or a `--set` can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamName {
    /// A parameter of [`Params`].
    Plain(ParamId),
    /// A scaling factor: multiplies the base value of `target`.
    Scale { name: &'static str, target: ParamId },
}

impl ParamName {
    /// Resolves a name; `None` if neither a parameter nor a scaling factor has it.
    pub fn parse(name: &str) -> Option<Self> {
        if let Some(id) = ParamId::from_name(name) {
            return Some(ParamName::Plain(id));
        }
        SCALES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|&(name, target)| ParamName::Scale { name, target })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ParamName::Plain(id) => id.name(),
            ParamName::Scale { name, .. } => name,
        }
    }

    /// Writes `value` into `p`; a scaling factor multiplies the value in `base`.
    pub fn apply(self, p: &mut Params, base: &Params, value: f64) {
        match self {
            ParamName::Plain(id) => *p.value_mut(id) = value,
            ParamName::Scale { target, .. } => *p.value_mut(target) = value * base.value(target),
        }
    }
}

impl fmt::Display for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How the grid points of an axis are spaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    Linear,
    /// Equally spaced in the logarithm (both bounds > 0).
    Log,
}

/// Why an axis cannot be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisError {
    UnknownParam(String),
    Bad { axis: String, reason: String },
}

impl fmt::Display for AxisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AxisError::UnknownParam(n) => {
                let mut names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
                names.extend(SCALES.map(|(n, _)| n));
                write!(f, "unknown parameter '{n}': known are {}", names.join(", "))
            }
            AxisError::Bad { axis, reason } => write!(f, "bad axis '{axis}': {reason}"),
        }
    }
}

impl std::error::Error for AxisError {}

/// One axis: `n` values from `lo` to `hi` (both included).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: ParamName,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
    pub spacing: Spacing,
}

impl Axis {
    /// Checks the name and the range.
    pub fn new(
        name: &str,
        lo: f64,
        hi: f64,
        n: usize,
        spacing: Spacing,
    ) -> Result<Self, AxisError> {
        let pname = ParamName::parse(name).ok_or_else(|| AxisError::UnknownParam(name.into()))?;
        let bad = |reason: &str| AxisError::Bad {
            axis: name.to_string(),
            reason: reason.to_string(),
        };
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(bad("the bounds must be finite"));
        }
        if n == 0 {
            return Err(bad("at least one point is needed"));
        }
        if spacing == Spacing::Log && !(lo > 0.0 && hi > 0.0) {
            return Err(bad("log spacing needs positive bounds"));
        }
        Ok(Self {
            name: pname,
            lo,
            hi,
            n,
            spacing,
        })
    }

    /// `n` values equally spaced in the logarithm.
    pub fn log(name: &str, lo: f64, hi: f64, n: usize) -> Result<Self, AxisError> {
        Self::new(name, lo, hi, n, Spacing::Log)
    }

    /// Parses `NAME:LO:HI:N[:lin|log]` (linear when the spacing is left out).
    pub fn parse(spec: &str) -> Result<Self, AxisError> {
        let bad = |reason: String| AxisError::Bad {
            axis: spec.to_string(),
            reason,
        };
        let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
        if !(4..=5).contains(&parts.len()) {
            return Err(bad("expected NAME:LO:HI:N[:lin|log]".into()));
        }
        let number = |what: &str, s: &str| {
            s.parse::<f64>()
                .map_err(|_| bad(format!("{what} '{s}' is not a number")))
        };
        let (lo, hi) = (number("LO", parts[1])?, number("HI", parts[2])?);
        let n = parts[3]
            .parse::<usize>()
            .map_err(|_| bad(format!("N '{}' is not a whole number", parts[3])))?;
        let spacing = match parts.get(4).copied() {
            None | Some("lin") | Some("linear") => Spacing::Linear,
            Some("log") => Spacing::Log,
            Some(other) => return Err(bad(format!("spacing '{other}' is not lin or log"))),
        };
        Self::new(parts[0], lo, hi, n, spacing)
    }

    /// The `i`-th grid value (`i < n`); the end points are exact.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 || i == 0 {
            return self.lo;
        }
        if i == self.n - 1 {
            return self.hi;
        }
        let s = i as f64 / (self.n - 1) as f64;
        match self.spacing {
            Spacing::Linear => self.lo + (self.hi - self.lo) * s,
            Spacing::Log => (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * s).exp(),
        }
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.value(i)).collect()
    }
}

/// `f(a, b, params)` for every `(a, b)` of the grid (`b` varies fastest) in parallel in the
/// current rayon pool, with `params` the base set with both axes applied.
pub fn grid<T: Send>(
    base: &Params,
    a: &Axis,
    b: &Axis,
    f: impl Fn(f64, f64, &Params) -> T + Sync,
) -> Vec<T> {
    let (xs, ys) = (a.values(), b.values());
    let ny = ys.len();
    (0..xs.len() * ny)
        .into_par_iter()
        .map(|k| {
            let (x, y) = (xs[k / ny], ys[k % ny]);
            let mut p = *base;
            a.name.apply(&mut p, base, x);
            b.name.apply(&mut p, base, y);
            f(x, y, &p)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_gives_the_grid_and_names_what_is_wrong() {
        let a = Axis::parse("k_p:1e3:1e7:5:log").unwrap();
        assert_eq!(a.name, ParamName::Plain(ParamId::KP));
        for (v, w) in a.values().iter().zip([1e3, 1e4, 1e5, 1e6, 1e7]) {
            assert!((v / w - 1.0).abs() < 1e-12, "{v} against {w}");
        }
        assert_eq!(
            Axis::parse("k_d:0:100:3").unwrap().values(),
            vec![0.0, 50.0, 100.0]
        );
        for (spec, culprit) in [
            ("nope:1:2:3:lin", "nope"),
            ("k_p:0:2:3:log", "positive"),
            ("k_p:1:2:x:lin", "'x'"),
            ("k_p:1:2:3:cubic", "cubic"),
            ("k_p:1:2", "NAME:LO:HI:N"),
        ] {
            let e = Axis::parse(spec).unwrap_err().to_string();
            assert!(e.contains(culprit), "{spec}: {e}");
        }
    }

    #[test]
    fn grid_sets_both_axes_b_fastest() {
        let base = Params::default();
        let a = Axis::new("k_p", 1.0, 2.0, 2, Spacing::Linear).unwrap();
        let b = Axis::new("mu_k", 1.0, 3.0, 3, Spacing::Linear).unwrap();
        let cells = grid(&base, &a, &b, |x, y, p| (x, y, p.k_p, p.k_fi));
        assert_eq!(cells.len(), 6);
        assert_eq!(cells[1], (1.0, 2.0, 1.0, 2.0 * base.k_fi));
        assert_eq!(cells[5], (2.0, 3.0, 2.0, 3.0 * base.k_fi));
    }
}
