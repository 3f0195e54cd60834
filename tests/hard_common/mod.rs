//! Shared pieces of the hardening tests: a seeded generator, resident-memory readings and
//! environment knobs. Included with `mod hard_common;` by each `tests/hard_*.rs`.

#![allow(dead_code)]

/// SplitMix64 (Steele, Lea, Flood 2014): tiny, seedable, good enough to pick calls and values.
/// Every failure report prints the seed, so a run can be replayed exactly.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Log-uniform in `[lo, hi]`, both > 0.
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }

    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len() as u64) as usize]
    }

    /// A real that is often nasty: NaN, +-Inf, +-0, subnormal, huge, tiny, or an ordinary value
    /// near `typical`.
    pub fn nasty_f64(&mut self, typical: f64) -> f64 {
        match self.below(16) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => f64::MIN_POSITIVE / 8.0,
            6 => f64::MAX,
            7 => -f64::MAX,
            8 => 1e300 * self.uniform(-1.0, 1.0),
            9 => 1e-300 * self.uniform(-1.0, 1.0),
            10 => f64::from_bits(self.next_u64()),
            11 => -typical,
            _ => typical * self.uniform(0.0, 2.0),
        }
    }
}

/// Resident set size of this process in KiB (`VmRSS` of /proc/self/status).
pub fn vm_rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("read /proc/self/status");
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("VmRSS line")
}

/// An unsigned knob from the environment, e.g. `FUZZ_CALLS=10000000`.
pub fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.replace('_', "").parse().ok())
        .unwrap_or(default)
}

/// The seed for a run: `HARD_SEED` or a fixed default, so CI is reproducible.
pub fn seed() -> u64 {
    env_u64("HARD_SEED", 0x5EED_F00D_0F41)
}
