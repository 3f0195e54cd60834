//! Physical parameters, controller gains and structural options, with the paper's defaults
//! (Eq. standardParam, Eq. standardGain, v_r = 10 mm/s) and their validation.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Every real-valued parameter of both systems. Field names follow the FMU's variable names
/// (`serde` renames the few that differ in case), so a JSON parameter file reads like the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Table mass [kg].
    pub m_t: f64,
    /// Bearing mass [kg]; System alpha moves `m_t + m_b` as one body.
    pub m_b: f64,
    /// Static friction [N].
    #[serde(rename = "f_S")]
    pub f_s: f64,
    /// Coulomb friction [N].
    #[serde(rename = "f_C")]
    pub f_c: f64,
    /// Stribeck velocity [m/s].
    pub v_s: f64,
    /// Bristle stiffness [N/m].
    pub sigma_0: f64,
    /// Bristle micro-damping [N s/m].
    pub sigma_1: f64,
    /// Viscous friction [N s/m].
    pub sigma_2: f64,
    /// Isolator stiffness [N/m] (System beta only).
    #[serde(rename = "k_FI")]
    pub k_fi: f64,
    /// Isolator damping [N s/m] (System beta only).
    #[serde(rename = "c_FI")]
    pub c_fi: f64,
    /// Proportional gain [N/m].
    pub k_p: f64,
    /// Integral gain [N/(m s)].
    pub k_i: f64,
    /// Derivative gain [N s/m].
    pub k_d: f64,
    /// Velocity of the internal ramp reference and operating point of the linear analysis [m/s].
    pub v_r: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            m_t: 1.0,
            m_b: 0.5,
            f_s: 6.5,
            f_c: 5.1,
            v_s: 0.0167,
            sigma_0: 2.2e6,
            sigma_1: 237.0,
            sigma_2: 14.2,
            k_fi: 4e4,
            c_fi: 2.0,
            k_p: 2e4,
            k_i: 1e6,
            k_d: 200.0,
            v_r: 0.01,
        }
    }
}

/// Where the reference trajectory comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceSource {
    /// `r = v_r t`, the paper's constant-velocity scenario.
    #[default]
    InternalRamp,
    /// `r`, `r_dot`, `r_ddot` come from the inputs.
    External,
}

/// Structural switches: which parts of the closed loop the model contains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Options {
    pub reference_source: ReferenceSource,
    /// `false`: plant only; the input `F_ext` is then the whole actuator force.
    pub use_internal_controller: bool,
    /// Adds `u_f = (m_t + m_b) r''` (Eq. fullController).
    pub use_feedforward: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            reference_source: ReferenceSource::InternalRamp,
            use_internal_controller: true,
            use_feedforward: true,
        }
    }
}

/// A parameter value that the model cannot use.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Variable name as the FMU spells it.
    pub name: &'static str,
    pub value: f64,
    /// What is allowed, in words, e.g. "> 0" or ">= f_C (5.1)".
    pub allowed: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid parameter {} = {}: allowed is {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

/// Lower bound of a parameter's range, used by validation and by the FMU's `min` attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Strictly positive.
    Positive,
    /// Zero or more.
    NonNegative,
    /// Any finite value.
    Any,
}

impl Bound {
    fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Bound::Positive => v > 0.0,
                Bound::NonNegative => v >= 0.0,
                Bound::Any => true,
            }
    }

    fn describe(self) -> &'static str {
        match self {
            Bound::Positive => "a finite value > 0",
            Bound::NonNegative => "a finite value >= 0",
            Bound::Any => "a finite value",
        }
    }
}

/// The names of all real parameters, in a fixed order, with their bound.
pub const PARAM_BOUNDS: [(&str, Bound); 14] = [
    ("m_t", Bound::Positive),
    ("m_b", Bound::Positive),
    ("f_S", Bound::Positive),
    ("f_C", Bound::Positive),
    ("v_s", Bound::Positive),
    ("sigma_0", Bound::Positive),
    ("sigma_1", Bound::NonNegative),
    ("sigma_2", Bound::NonNegative),
    ("k_FI", Bound::Positive),
    ("c_FI", Bound::NonNegative),
    ("k_p", Bound::NonNegative),
    ("k_i", Bound::NonNegative),
    ("k_d", Bound::NonNegative),
    ("v_r", Bound::Any),
];

impl Params {
    /// Total moving mass `m_alpha = m_t + m_b`.
    pub fn m_alpha(&self) -> f64 {
        self.m_t + self.m_b
    }

    /// The value of the parameter called `name` (FMU spelling), if there is one.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "m_t" => self.m_t,
            "m_b" => self.m_b,
            "f_S" => self.f_s,
            "f_C" => self.f_c,
            "v_s" => self.v_s,
            "sigma_0" => self.sigma_0,
            "sigma_1" => self.sigma_1,
            "sigma_2" => self.sigma_2,
            "k_FI" => self.k_fi,
            "c_FI" => self.c_fi,
            "k_p" => self.k_p,
            "k_i" => self.k_i,
            "k_d" => self.k_d,
            "v_r" => self.v_r,
            _ => return None,
        })
    }

    /// Sets one parameter by its FMU name. Only the name is checked here; call
    /// [`Params::validate`] on the whole set, since `f_S >= f_C` couples two of them.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParam> {
        let slot = match name {
            "m_t" => &mut self.m_t,
            "m_b" => &mut self.m_b,
            "f_S" => &mut self.f_s,
            "f_C" => &mut self.f_c,
            "v_s" => &mut self.v_s,
            "sigma_0" => &mut self.sigma_0,
            "sigma_1" => &mut self.sigma_1,
            "sigma_2" => &mut self.sigma_2,
            "k_FI" => &mut self.k_fi,
            "c_FI" => &mut self.c_fi,
            "k_p" => &mut self.k_p,
            "k_i" => &mut self.k_i,
            "k_d" => &mut self.k_d,
            "v_r" => &mut self.v_r,
            _ => return Err(UnknownParam(name.to_string())),
        };
        *slot = value;
        Ok(())
    }

    /// Checks every value against its range: masses > 0, f_S >= f_C > 0, v_s > 0, sigma_0 > 0,
    /// sigma_1 >= 0, sigma_2 >= 0, k_FI > 0, c_FI >= 0, gains >= 0, all finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, bound) in PARAM_BOUNDS {
            let value = self.get(name).unwrap_or(f64::NAN);
            if !bound.admits(value) {
                return Err(ParamError {
                    name,
                    value,
                    allowed: bound.describe().to_string(),
                });
            }
        }
        if self.f_s < self.f_c {
            return Err(ParamError {
                name: "f_S",
                value: self.f_s,
                allowed: format!(">= f_C ({})", self.f_c),
            });
        }
        Ok(())
    }
}

/// A parameter name that neither system has.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownParam(pub String);

impl fmt::Display for UnknownParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = PARAM_BOUNDS.iter().map(|(n, _)| *n).collect();
        write!(
            f,
            "unknown parameter '{}': known are {}",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownParam {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip_by_name() {
        let p = Params::default();
        p.validate().unwrap();
        let mut q = Params {
            m_t: 0.0,
            ..Params::default()
        };
        for (name, _) in PARAM_BOUNDS {
            q.set(name, p.get(name).unwrap()).unwrap();
        }
        assert_eq!(p, q);
    }

    #[test]
    fn json_uses_fmu_names() {
        let s = serde_json::to_string(&Params::default()).unwrap();
        assert!(s.contains("\"f_S\":6.5") && s.contains("\"k_FI\":40000"));
        let back: Params = serde_json::from_str(&s).unwrap();
        assert_eq!(back, Params::default());
    }
}
