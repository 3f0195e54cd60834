//! The contract between a dynamical system and the integrators in [`crate::solver`].
//!
//! Kept apart from both so that the solver knows nothing of friction and the model nothing of
//! integrators.

use nalgebra::{SMatrix, SVector};

/// An ODE `x' = f(t, x)` with a fixed-size state of dimension `N`.
pub trait OdeSystem<const N: usize> {
    /// Right-hand side `f(t, x)`. Must not allocate.
    fn rhs(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;

    /// Jacobian `df/dx` at `(t, x)`. Must not allocate.
    fn jacobian(&self, t: f64, x: &SVector<f64, N>) -> SMatrix<f64, N, N>;

    /// `df/dt` at `(t, x)`, which the Rosenbrock method needs for a non-autonomous `f`, if it
    /// is known in closed form. `None` (the default) makes the integrator take a forward
    /// difference, one more right-hand side call per implicit step.
    #[inline]
    fn time_derivative(&self, _t: f64, _x: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        None
    }

    /// Rows `i` of the Jacobian that are unit vectors `e_j`, `j != i`, whatever the state
    /// (`f_i = x_j + g(t)`: a position and its velocity, an integral and its integrand), as
    /// pairs `(i, j)`, each listed after the pair of row `j` if `j` is one of them (so no
    /// cycle). The Rosenbrock methods eliminate them from their iteration matrix first, which
    /// leaves a smaller system to invert. The default, none, inverts the whole matrix.
    const UNIT_ROWS: &'static [(usize, usize)] = &[];

    /// Which smooth piece of `f` the point `(t, x)` lies in: `f` must be smooth while the value
    /// stays the same and may have a kink where it changes (LuGre's `|v|` at `v = 0`). The
    /// integrators test a step whose stages see more than one piece more strictly, since their
    /// error estimates assume a smooth `f`. The default, one piece, claims `f` smooth everywhere.
    #[inline]
    fn piece(&self, _t: f64, _x: &SVector<f64, N>) -> u32 {
        0
    }
}
