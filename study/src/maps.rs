//! Stability maps over two parameters and root loci along a parameter path (the paper's
//! Figs. stabilityAreaPD2D, designParamStability, massStability, locusAlpha).
//!
//! Axes are [`crate::axis::Axis`]; every cell goes through [`crate::axis::grid`].

use nalgebra::Complex;
use rayon::prelude::*;
use std::fmt;

use crate::axis::grid;
use motion_stage::analysis::{equilibrium_spectrum, linear_stability, AnalysisError, Stability};
use motion_stage::model::{Params, System};

pub use crate::axis::{Axis, AxisError, ParamName, Spacing};

/// Why a map or a locus cannot be set up (cells without an equilibrium are not errors: they
/// hold NaN).
#[derive(Clone, Debug, PartialEq)]
pub enum MapError {
    Axis(AxisError),
    /// Root-locus axes must have the same number of points.
    LengthMismatch,
}

impl From<AxisError> for MapError {
    fn from(e: AxisError) -> Self {
        MapError::Axis(e)
    }
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapError::Axis(e) => write!(f, "{e}"),
            MapError::LengthMismatch => {
                write!(f, "all axes of a root locus need the same number of points")
            }
        }
    }
}

impl std::error::Error for MapError {}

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
    let lambda_max = grid(base, x, y, |_, _, p| lambda_max_or_nan(system, p));
    StabilityMap {
        system,
        x: x.clone(),
        y: y.clone(),
        xs: x.values(),
        ys: y.values(),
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
