//! Error norms, finiteness checks and the time resolution shared by the driver and the steps.

use nalgebra::{SMatrix, SVector};

/// Smallest meaningful step near `t` (a few ulps of the larger of `t` and the target).
#[inline]
pub(super) fn resolution(t: f64, t_end: f64) -> f64 {
    4.0 * f64::EPSILON * t.abs().max(t_end.abs())
}

#[inline]
pub(super) fn finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|a| a.is_finite())
}

/// No NaN and no infinity in `m`, decided by the sum of its entries: one pass of adds instead of
/// a branch per entry (it runs twice per implicit step, on the Jacobian and on the inverse).
/// Entries so large that their sum overflows count as
/// non-finite; the step they would enter overflows anyway.
#[inline]
pub(super) fn finite_m<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    m.sum().is_finite()
}

/// Inverse error weights `1 / (atol_i + rtol max(|x0_i|, |x1_i|))` (Hairer's `1 / sk`).
#[inline]
pub(super) fn weights<const N: usize>(
    x0: &SVector<f64, N>,
    x1: &SVector<f64, N>,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let s = atol[i] + rtol * x0[i].abs().max(x1[i].abs());
        if s > 0.0 {
            1.0 / s
        } else {
            1.0 / f64::MIN_POSITIVE
        }
    })
}

/// Weighted mean square `mean((e_i w_i)^2)`.
#[inline]
pub(super) fn wms<const N: usize>(e: &SVector<f64, N>, w: &SVector<f64, N>) -> f64 {
    let s: f64 = e.iter().zip(w.iter()).map(|(a, b)| (a * b) * (a * b)).sum();
    s / N as f64
}

/// Weighted RMS norm `sqrt(mean((e_i w_i)^2))`.
#[inline]
pub(super) fn err_norm<const N: usize>(e: &SVector<f64, N>, w: &SVector<f64, N>) -> f64 {
    wms(e, w).sqrt()
}

/// Bitwise equality (NaN-safe, tells `0.0` from `-0.0`): a restored run must be the same run.
pub(super) fn same<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(p, q)| p.to_bits() == q.to_bits())
}
