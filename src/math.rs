//! The transcendental functions of the simulation (the Stribeck curve's `exp`, the step-size
//! controllers' `exp`, `log` and `pow`), from the `libm` crate (Rust's port of musl's): the same
//! bits on every platform. Each platform's C library may round them differently in the last
//! bit; in a step-size controller that changes a step, in a limit cycle the difference grows,
//! and a run on Windows would no longer reproduce the same run on Linux
//! (tests/python/test_platforms.py compares them to 1e-9 of each signal's range). The analysis
//! (`lambda_max`) keeps the standard library's functions: it feeds no simulation.

#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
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
            assert!(close(powf(y, -0.2), y.powf(-0.2)), "powf({y})");
        }
    }
}
