//! The transcendental functions of the simulation (the Stribeck curve's `exp`, the step-size
//! controllers' `exp`, `log` and `pow`): `exp` and `log` our own, `pow` from the two, so that
//! they give the same bits on every platform.
//! Each platform's C library may round them differently in the last bit; in a step-size
//! controller that changes a step, in a limit cycle the difference grows, and a run on Windows
//! would no longer reproduce the same run on Linux
//! (tests/python/test_platforms.py compares them to 1e-9 of each signal's range). The analysis
//! (`lambda_max`) keeps the standard library's functions: it feeds no simulation.

mod exp_table;
mod ln_table;

/// `1.5 * 2^52`: adding it to a value below `2^51` in magnitude rounds that to the nearest
/// integer `k` (ties to even) and leaves `k` in the low bits of the sum; subtracting it again
/// gives `k` as a float.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;

/// `e^x` within about half an ulp: `x = k ln(2)/128 + r` with `|r| <= ln(2)/256`, then
/// `e^x = 2^(k div 128) 2^((k mod 128)/128) e^r`. The first two factors come from a table (a
/// head whose exponent takes `k div 128` by an integer addition, and a tail), `e^r - 1` from its
/// Taylor polynomial to `r^5` (the first term left out is below `6e-19`). No division and no
/// branch on the way, unlike libm's rational form; the operations are IEEE additions and
/// multiplications (Rust never fuses them) and integer bit operations, so the bits are the same
/// on every platform. Outside `|x| < 700` (overflow, subnormal results, NaN) libm's. Not inlined:
/// the right-hand side that calls it stays small enough to be inlined into the stage loops.
#[inline(never)]
pub fn exp(x: f64) -> f64 {
    use exp_table::{LN2_N_HEAD, LN2_N_TAIL, N, N_LN2, TWO_POW_J_N};
    // False for NaN too.
    let in_table = x.abs() < 700.0;
    if !in_table {
        return libm::exp(x);
    }
    let shifted = x * N_LN2 + ROUND_SHIFT;
    let k_bits = shifted.to_bits();
    // |k| < 2^17, so `kd LN2_N_HEAD` is exact and so is the first subtraction.
    let kd = shifted - ROUND_SHIFT;
    let r = (x - kd * LN2_N_HEAD) - kd * LN2_N_TAIL;
    let (head_bits, tail) = TWO_POW_J_N[k_bits as usize % N];
    // 2^(k/128) rounded: the head of 2^(j/128) with `k div 128` added to its exponent (only the
    // low bits of `k_bits`, those of `k`, survive the shift), a normal number for |x| < 700.
    let scale = f64::from_bits(head_bits.wrapping_add(k_bits << (52 - N.trailing_zeros())));
    let r2 = r * r;
    let q = r2 * (0.5 + r * (1.0 / 6.0)) + (r2 * r2) * (1.0 / 24.0 + r * (1.0 / 120.0));
    // `tail + r` is ready while `q` is still computed: one addition less after it.
    scale + scale * ((tail + r) + q)
}

/// `ln(x)` within about half an ulp, without a division (libm's has one, on the step size
/// controllers' path from one step to the next): `x = 2^k z` with `z` in `[OFF, 2 OFF)`, then
/// `ln(x) = k ln(2) - ln(inv_c) + ln(1 + r)` with `r = z inv_c - 1`, `|r| < 2^-7`, for a
/// table's `inv_c` near `1/z` of 9 significant bits: `z` with its 9 low bits cleared times `inv_c`
/// is exact, and so is the subtraction of 1, so `r` is rounded once. `ln(1 + r) - r` is its
/// Taylor polynomial to `r^8` (the first term left out is below `2^-56 |r|`); `inv_c = 1` next to
/// `x = 1`, where `r = x - 1` then. `k ln(2) - ln(inv_c)` is a head with an exact sum and a
/// tail; adding `r` keeps its rounding error (Fast2Sum), added last with the tails.
/// IEEE additions and multiplications and integer bit operations only, as in [`exp`]. Not
/// inlined: its six callers would each carry a copy, for no fewer instructions in any run.
#[inline(never)]
pub fn ln(x: f64) -> f64 {
    use ln_table::{INV_BITS, LN2_HI, LN2_LO, N, OFF, TABLE};
    // Two comparisons: `Range::contains` made the shipped library's runs take about
    // 0.8 % more instructions.
    #[allow(clippy::manual_range_contains)]
    let (bits, k_sub) = if x >= f64::MIN_POSITIVE && x < f64::INFINITY {
        (x.to_bits(), 0)
    } else if x > 0.0 && x < f64::INFINITY {
        // Subnormal: scaled by 2^54 into the normal range.
        ((x * f64::from_bits(0x4350_0000_0000_0000)).to_bits(), 54)
    } else if x == 0.0 {
        return f64::NEG_INFINITY;
    } else if x == f64::INFINITY {
        return x;
    } else {
        // Negative or NaN.
        return f64::NAN;
    };
    let t = bits.wrapping_sub(OFF);
    let i = (t >> (52 - N.trailing_zeros())) as usize % N;
    let k = (t as i64 >> 52) - k_sub;
    let z = bits.wrapping_sub(t & (0xfff << 52));
    let (inv_c, head, tail) = TABLE[i];
    let inv_c = f64::from_bits(inv_c);
    let z_hi = f64::from_bits(z & !((1 << INV_BITS) - 1));
    let z_lo = f64::from_bits(z) - z_hi;
    let r = (z_hi * inv_c - 1.0) + z_lo * inv_c;
    let kd = k as f64;
    let (head, tail) = (f64::from_bits(head), f64::from_bits(tail));
    // Exact (the head is a multiple of ulp(LN2_HI)), and |w| > |r| unless w = 0.
    let w = kd * LN2_HI + head;
    let hi = w + r;
    let hi_err = (w - hi) + r;
    let r2 = r * r;
    let p = r2
        * ((-0.5 + r * (1.0 / 3.0))
            + r2 * (-0.25 + r * 0.2)
            + (r2 * r2) * ((-1.0 / 6.0 + r * (1.0 / 7.0)) + r2 * -0.125));
    hi + (p + (hi_err + (kd * LN2_LO + tail)))
}

/// `x^y` for `x >= 0` and `y != 0` (the step-size controllers' factors) as `e^(y ln x)`:
/// within about `|y ln x| + 2` ulps, and less than half the work of a correctly rounded `pow`.
/// `0^y` and `inf^y` are `0` or `inf` as for `pow`; a negative `x` gives NaN.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    exp(y * ln(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agree_with_the_standard_library_to_an_ulp() {
        for i in 1..2000 {
            let x = f64::from(i) * 0.013 - 13.0;
            let y = f64::from(i) * 1e-3 + 1e-9;
            let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
            assert!(close(exp(x), x.exp()), "exp({x})");
            assert!(close(ln(y), y.ln()), "ln({y})");
            let p = y.powf(-0.2);
            let tol = (0.2 * y.ln().abs() + 2.0) * f64::EPSILON * p;
            assert!((powf(y, -0.2) - p).abs() <= tol, "powf({y})");
        }
    }

    #[test]
    fn powf_over_the_controllers_range_and_its_ends() {
        // Error ratios from 1e-300 to 1e300 with the exponents the controllers use.
        for i in 0..6001 {
            let x = 10f64.powf(f64::from(i) * 0.1 - 300.0);
            for y in [0.2, -0.2, 0.5, -0.5, 1.0 / 3.0, -1.0 / 3.0] {
                let p = x.powf(y);
                let tol = ((y * x.ln()).abs() + 2.0) * f64::EPSILON * p;
                assert!((powf(x, y) - p).abs() <= tol, "powf({x:e}, {y})");
            }
        }
        assert_eq!(powf(0.0, 0.2), 0.0);
        assert_eq!(powf(0.0, -0.5), f64::INFINITY);
        assert_eq!(powf(f64::INFINITY, 0.2), f64::INFINITY);
        assert_eq!(powf(f64::INFINITY, -0.2), 0.0);
        assert_eq!(powf(1.0, -0.2), 1.0);
        assert!(powf(-1.0, 0.2).is_nan() && powf(f64::NAN, 0.2).is_nan());
    }

    /// Distance in ulps between two finite values of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn exp_is_within_an_ulp_of_the_standard_library_and_of_libm() {
        // Dense on the Stribeck curve's arguments, then across the whole table range, with
        // points on both sides of the ends of |x| < 700.
        let stribeck = (0..200_000).map(|i| -f64::from(i) * 2e-4);
        let wide = (0..200_000).map(|i| -745.0 + f64::from(i) * 7.275e-3);
        let edges = [-700.0, 700.0].into_iter().flat_map(|e: f64| {
            (-50..=50).map(move |k| f64::from_bits((e.to_bits() as i64 + k) as u64))
        });
        let mut worst = 0;
        for x in stribeck.chain(wide).chain(edges) {
            let (ours, std, musl) = (exp(x), x.exp(), libm::exp(x));
            let d = ulps(ours, std).max(ulps(ours, musl));
            assert!(d <= 1, "exp({x:e}) = {ours:e}: std {std:e}, libm {musl:e}");
            worst = worst.max(d);
        }
        assert_eq!(worst, 1, "the sample should reach a rounding difference");
    }

    #[test]
    fn ln_is_within_an_ulp_of_the_standard_library_and_of_libm() {
        // Dense next to 1 (the error ratios the controllers see most), then across the whole
        // normal range, the subnormals, and every subinterval's ends.
        let near_one = (-200_000..200_000).map(|i| 1.0 + f64::from(i) * 1e-7);
        let wide = (0..200_000).map(|i| 10f64.powf(f64::from(i) * 3.2e-3 - 310.0));
        let table = (0..4096u64).flat_map(|j| {
            let start = ln_table::OFF + ((j % 256) << 45) + ((j / 256) << 52);
            [start, start - 1, start + 1, start + (1 << 44)]
        });
        let edges = [f64::MIN_POSITIVE, f64::MAX, 5e-324, 1.0, 2.0, 0.5]
            .into_iter()
            .flat_map(|e: f64| {
                (-20..=20).map(move |k| f64::from_bits((e.to_bits() as i64 + k) as u64))
            })
            .filter(|x| x.is_finite() && *x > 0.0);
        let mut worst = 0;
        let mut n = 0;
        for x in near_one
            .chain(wide)
            .chain(table.map(f64::from_bits))
            .chain(edges)
        {
            let (ours, std, musl) = (ln(x), x.ln(), libm::log(x));
            let d = if ours == 0.0 && std == 0.0 {
                0
            } else {
                ulps(ours, std).max(ulps(ours, musl))
            };
            assert!(d <= 1, "ln({x:e}) = {ours:e}: std {std:e}, libm {musl:e}");
            worst = worst.max(d);
            n += 1;
        }
        assert!(n > 600_000);
        assert_eq!(worst, 1, "the sample should reach a rounding difference");
    }

    #[test]
    fn ln_table_meets_the_reductions_conditions() {
        use ln_table::{INV_BITS, LN2_HI, LN2_LO, N, OFF, TABLE};
        let width = 1u64 << (52 - N.trailing_zeros());
        for (i, &(inv_c, head, tail)) in TABLE.iter().enumerate() {
            let (inv_c, head, tail) = (
                f64::from_bits(inv_c),
                f64::from_bits(head),
                f64::from_bits(tail),
            );
            // Few enough significant bits that z_hi inv_c is exact.
            assert_eq!(
                inv_c.to_bits() & ((1 << (52 - INV_BITS + 1)) - 1),
                0,
                "inv_c {i}"
            );
            // The head on the grid of k LN2_HI, head + tail = -ln(inv_c).
            let scaled = head * 2f64.powi(42);
            assert_eq!(scaled, scaled.round(), "head {i}");
            assert!(
                (head + tail + inv_c.ln()).abs() <= 1e-16 * head.abs().max(1e-300),
                "{i}"
            );
            // |r| < 2^-7 over the subinterval, and below |head| where k = 0 (Fast2Sum).
            let start = f64::from_bits(OFF + i as u64 * width);
            let end = f64::from_bits(OFF + (i as u64 + 1) * width - 1);
            for z in [start, end] {
                let r = z * inv_c - 1.0;
                assert!(r.abs() < 1.0 / 128.0, "subinterval {i}: r = {r:e}");
                assert!(head == 0.0 || r.abs() < head.abs(), "subinterval {i}");
            }
        }
        assert_eq!(LN2_HI.to_bits() & ((1 << 11) - 1), 0);
        let ln2 = std::f64::consts::LN_2;
        assert!(((LN2_HI - ln2) + LN2_LO).abs() <= f64::EPSILON * ln2);
    }

    #[test]
    fn ln_special_values() {
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert_eq!(ln(-0.0), f64::NEG_INFINITY);
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert!(ln(f64::NAN).is_nan() && ln(-1.0).is_nan() && ln(f64::NEG_INFINITY).is_nan());
        assert!(ln(-5e-324).is_nan());
    }

    #[test]
    fn exp_special_values() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(710.0), f64::INFINITY);
        assert_eq!(exp(-746.0), 0.0);
        assert!(exp(-740.0) > 0.0 && exp(-740.0) < f64::MIN_POSITIVE);
        // Tiny arguments: e^x - 1 = x to the last bit of 1 + x.
        for x in [1e-300, -1e-300, 1e-17, -1e-17, 2.3e-16, -1.2e-16] {
            assert_eq!(exp(x), 1.0 + x, "exp({x:e})");
        }
    }

    #[test]
    fn exp_table_is_two_to_the_j_over_n_to_106_bits() {
        use exp_table::{LN2_N_HEAD, LN2_N_TAIL, N, N_LN2, TWO_POW_J_N};
        // Double-double arithmetic (a head and an exact tail via the fused multiply-add):
        // (head + tail)^N must be 2^j to 1e-29 (the squarings lose about 2e-30): a tail off
        // by more than about 2^-103 of the head fails.
        let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| {
            let p = a * c;
            let e = a.mul_add(c, -p) + (a * d + b * c);
            let s = p + e;
            (s, e - (s - p))
        };
        for (j, &(h, t)) in TWO_POW_J_N.iter().enumerate() {
            let head = f64::from_bits(h + ((j as u64) << (52 - N.trailing_zeros())));
            assert!(
                t.abs() <= f64::EPSILON / 2.0,
                "tail {j} is not below half an ulp"
            );
            let mut x = (head, t * head);
            for _ in 0..N.trailing_zeros() {
                x = mul(x, x);
            }
            let want = 2f64.powi(j as i32);
            let rel = ((x.0 - want) + x.1) / want;
            assert!(
                rel.abs() < 1e-29,
                "2^({j}/{N}): (head + tail)^{N} is off by {rel:e}"
            );
        }
        // The split of ln(2)/N: its head has the zero bits that make `k head` exact for
        // |k| < 2^17, and head + tail is ln(2)/N to well below an ulp.
        assert_eq!(LN2_N_HEAD.to_bits() & ((1 << 17) - 1), 0);
        let ln2_n = std::f64::consts::LN_2 / N as f64;
        assert!(((LN2_N_HEAD - ln2_n) + LN2_N_TAIL).abs() <= f64::EPSILON * ln2_n);
        assert_eq!(N_LN2, N as f64 / std::f64::consts::LN_2);
    }
}
