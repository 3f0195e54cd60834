//! Stability maps over two parameters and root loci along a parameter path (the paper's
//! Figs. stabilityAreaPD2D, designParamStability, massStability, locusAlpha).
//!
//! Axes name any parameter by its FMU name, or one of the paper's scaling factors
//! `mu_k`, `mu_c`, `mu_t`, `mu_b` (`k_FI = mu_k k_FI0`, `c_FI = mu_c c_FI0`, `m_t = mu_t m_t0`,
//! `m_b = mu_b m_b0`), where the `..0` values are those of the base parameter set.

use nalgebra::Complex;
use rayon::prelude::*;
use std::fmt;

use motion_stage::analysis::{equilibrium_spectrum, linear_stability, AnalysisError, Stability};
use motion_stage::model::{Params, System, PARAM_BOUNDS};

/// The scaling factors of the paper's parameter study.
pub const SCALE_NAMES: [&str; 4] = ["mu_k", "mu_c", "mu_t", "mu_b"];

/// A parameter that a map axis or a `--set` can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamName {
    /// A parameter of [`Params`], by its FMU name.
    Plain(&'static str),
    /// A scaling factor: multiplies the base value of the named parameter.
    Scale {
        name: &'static str,
        target: &'static str,
    },
}

impl ParamName {
    /// Resolves a name; `None` if neither a parameter nor a scaling factor has it.
    pub fn parse(name: &str) -> Option<Self> {
        if let Some((n, _)) = PARAM_BOUNDS.iter().find(|(n, _)| *n == name) {
            return Some(ParamName::Plain(n));
        }
        let target = match name {
            "mu_k" => "k_FI",
            "mu_c" => "c_FI",
            "mu_t" => "m_t",
            "mu_b" => "m_b",
            _ => return None,
        };
        let name = SCALE_NAMES.iter().find(|n| **n == name)?;
        Some(ParamName::Scale { name, target })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ParamName::Plain(n) => n,
            ParamName::Scale { name, .. } => name,
        }
    }

    /// Writes `value` into `p`; a scaling factor multiplies the value in `base`.
    pub fn apply(self, p: &mut Params, base: &Params, value: f64) {
        // Both names come from PARAM_BOUNDS, so `set` and `get` cannot fail.
        let (target, v) = match self {
            ParamName::Plain(n) => (n, value),
            ParamName::Scale { target, .. } => {
                (target, value * base.get(target).unwrap_or(f64::NAN))
            }
        };
        let _ = p.set(target, v);
    }
}

/// How the grid points of an axis are spaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    Linear,
    Log,
}

/// One axis: `n` values from `lo` to `hi` (both included).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub name: ParamName,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
    pub spacing: Spacing,
}

/// Why a map or a locus cannot be set up (cells without an equilibrium are not errors: they
/// hold NaN).
#[derive(Clone, Debug, PartialEq)]
pub enum MapError {
    UnknownParam(String),
    BadAxis {
        name: String,
        reason: String,
    },
    /// Root-locus axes must have the same number of points.
    LengthMismatch,
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapError::UnknownParam(n) => {
                let mut names: Vec<&str> = PARAM_BOUNDS.iter().map(|(n, _)| *n).collect();
                names.extend(SCALE_NAMES);
                write!(f, "unknown parameter '{n}': known are {}", names.join(", "))
            }
            MapError::BadAxis { name, reason } => write!(f, "bad axis for {name}: {reason}"),
            MapError::LengthMismatch => {
                write!(f, "all axes of a root locus need the same number of points")
            }
        }
    }
}

impl std::error::Error for MapError {}

impl Axis {
    /// Checks the name and the range.
    pub fn new(name: &str, lo: f64, hi: f64, n: usize, spacing: Spacing) -> Result<Self, MapError> {
        let pname = ParamName::parse(name).ok_or_else(|| MapError::UnknownParam(name.into()))?;
        let bad = |reason: &str| MapError::BadAxis {
            name: name.to_string(),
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

/// `lambda_max` over a grid: `lambda_max[ix * ny + iy]` belongs to `(xs[ix], ys[iy])`.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityMap {
    pub system: System,
    pub x: Axis,
    pub y: Axis,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// NaN where the cell has no slipping equilibrium or its parameters are invalid.
    pub lambda_max: Vec<f64>,
}

impl StabilityMap {
    pub fn get(&self, ix: usize, iy: usize) -> f64 {
        self.lambda_max[ix * self.ys.len() + iy]
    }
}

/// `lambda_max` at one parameter set; NaN where there is no linear analysis.
pub fn lambda_max_or_nan(system: System, p: &Params) -> f64 {
    equilibrium_spectrum(system, p).map_or(f64::NAN, |s| s.lambda_max())
}

/// The stability map of `system` over `x` and `y`, other parameters from `base`; cells are
/// computed in parallel (rayon) on fixed-size matrices.
pub fn stability_map(system: System, base: &Params, x: &Axis, y: &Axis) -> StabilityMap {
    let xs = x.values();
    let ys = y.values();
    let ny = ys.len();
    let lambda_max = (0..xs.len() * ny)
        .into_par_iter()
        .with_min_len(64)
        .map(|k| {
            let mut p = *base;
            x.name.apply(&mut p, base, xs[k / ny]);
            y.name.apply(&mut p, base, ys[k % ny]);
            lambda_max_or_nan(system, &p)
        })
        .collect();
    StabilityMap {
        system,
        x: x.clone(),
        y: y.clone(),
        xs,
        ys,
        lambda_max,
    }
}

/// One point of a root locus.
#[derive(Clone, Debug, PartialEq)]
pub struct LocusPoint {
    /// The axis values at this point, in axis order.
    pub values: Vec<f64>,
    pub stability: Result<Stability, AnalysisError>,
}

impl LocusPoint {
    /// The eigenvalues (empty where there is no equilibrium).
    pub fn eigenvalues(&self) -> &[Complex<f64>] {
        self.stability
            .as_ref()
            .map_or(&[][..], |s| s.eigenvalues.as_slice())
    }
}

/// Eigenvalues along a path on which one or more parameters move together: point `i` sets
/// every axis to its `i`-th value.
pub fn root_locus(
    system: System,
    base: &Params,
    axes: &[Axis],
) -> Result<Vec<LocusPoint>, MapError> {
    let n = axes.first().map_or(0, |a| a.n);
    if axes.iter().any(|a| a.n != n) {
        return Err(MapError::LengthMismatch);
    }
    Ok((0..n)
        .into_par_iter()
        .map(|i| {
            let mut p = *base;
            let values: Vec<f64> = axes.iter().map(|a| a.value(i)).collect();
            for (a, v) in axes.iter().zip(&values) {
                a.name.apply(&mut p, base, *v);
            }
            LocusPoint {
                values,
                stability: linear_stability(system, &p),
            }
        })
        .collect())
}
