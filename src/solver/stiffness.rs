//! The switching of [`Method::Auto`] (the rule is documented on [`Integrator`]): the method
//! change and the spectral radius estimate used while on Rodas5P.

use nalgebra::{SMatrix, SVector};

use super::*;

impl<const N: usize> Integrator<N> {
    pub(super) fn switch_to(&mut self, to: Active) {
        self.active = to;
        self.stats.method_switches += 1;
        self.stiff_hits = 0;
        self.nonstiff_hits = 0;
        self.explicit_hits = 0;
        self.reset_controller();
    }
}

/// `sqrt(||J^2 v|| / ||v||)` with `v = power` carried over from the previous step (and
/// replaced by `J^2 v` normalized): converges to the spectral radius of the Jacobian as the
/// run goes on.
#[inline]
pub(super) fn spectral_radius<const N: usize>(
    power: &mut SVector<f64, N>,
    jac: &SMatrix<f64, N, N>,
) -> f64 {
    let mut v = *power;
    let nv = v.norm();
    if !(nv > 0.0 && nv.is_finite()) {
        v = power_start();
    }
    let nv = v.norm();
    let w = jac * (jac * v);
    let nw = w.norm();
    if nw > 0.0 && nw.is_finite() {
        *power = w / nw;
        (nw / nv).sqrt()
    } else {
        *power = power_start();
        0.0
    }
}

/// Start of the power iteration: no structure, so that it is unlikely to be an eigenvector or
/// in a null space (unlike a vector of ones).
pub(super) fn power_start<const N: usize>() -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let a = 1.0 + 0.618_033_988_749_895 * i as f64;
        if i % 2 == 0 {
            a
        } else {
            -0.5 * a
        }
    })
}
