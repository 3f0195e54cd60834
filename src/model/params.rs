//! Physical parameters, controller gains and structural options: the parameter table
//! [`PARAMS`] (names, units, ranges, the paper's defaults of docs/MODEL.md Eqs. (35), (36) and
//! v_r = 10 mm/s), the named fields the equations read, and the validation.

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
    /// The `default` column of [`PARAMS`].
    fn default() -> Self {
        let mut p = Self {
            m_t: 0.0,
            m_b: 0.0,
            f_s: 0.0,
            f_c: 0.0,
            v_s: 0.0,
            sigma_0: 0.0,
            sigma_1: 0.0,
            sigma_2: 0.0,
            k_fi: 0.0,
            c_fi: 0.0,
            k_p: 0.0,
            k_i: 0.0,
            k_d: 0.0,
            v_r: 0.0,
        };
        for spec in &PARAMS {
            *p.value_mut(spec.id) = spec.default;
        }
        p
    }
}

/// A real parameter of [`Params`], by meaning: the typed key of the FMU's parameter variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamId {
    MT,
    MB,
    FS,
    FC,
    VS,
    Sigma0,
    Sigma1,
    Sigma2,
    KFi,
    CFi,
    KP,
    KI,
    KD,
    VR,
}

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub id: ParamId,
    /// Variable name as the FMU spells it (and as `serde` writes the field).
    pub name: &'static str,
    /// SI unit as the model description writes it.
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
    pub bound: Bound,
    /// The paper's value (docs/MODEL.md, Eqs. (35) and (36); `v_r` = 10 mm/s).
    pub default: f64,
    pub description: &'static str,
    /// Retunable between steps (the gains); the others are fixed after initialization.
    pub tunable: bool,
    /// Only System beta has it (the isolator).
    pub beta_only: bool,
}

const fn spec(
    id: ParamId,
    name: &'static str,
    unit: &'static str,
    bound: Bound,
    default: f64,
    description: &'static str,
) -> ParamSpec {
    ParamSpec {
        id,
        name,
        unit,
        display_unit: None,
        bound,
        default,
        description,
        tunable: false,
        beta_only: false,
    }
}

const fn beta_only(s: ParamSpec) -> ParamSpec {
    ParamSpec {
        beta_only: true,
        ..s
    }
}

const fn tunable(s: ParamSpec) -> ParamSpec {
    ParamSpec { tunable: true, ..s }
}

/// Every real parameter of both systems, in [`ParamId`] order (checked at compile time): the
/// one place where a parameter's name, unit, range, default and meaning are written.
pub const PARAMS: [ParamSpec; ParamId::COUNT] =
    {
        use Bound::{Any, NonNegative, Positive};
        use ParamId::*;
        let t = [
        spec(MT, "m_t", "kg", Positive, 1.0, "table mass"),
        spec(
            MB,
            "m_b",
            "kg",
            Positive,
            0.5,
            "bearing mass (alpha moves m_t + m_b as one body)",
        ),
        spec(FS, "f_S", "N", Positive, 6.5, "static friction force (f_S >= f_C)"),
        spec(FC, "f_C", "N", Positive, 5.1, "Coulomb friction force"),
        spec(VS, "v_s", "m/s", Positive, 0.0167, "Stribeck velocity"),
        spec(Sigma0, "sigma_0", "N/m", Positive, 2.2e6, "bristle stiffness"),
        spec(Sigma1, "sigma_1", "N.s/m", NonNegative, 237.0, "bristle micro-damping"),
        spec(
            Sigma2,
            "sigma_2",
            "N.s/m",
            NonNegative,
            14.2,
            "viscous friction coefficient",
        ),
        beta_only(spec(KFi, "k_FI", "N/m", Positive, 4e4, "friction isolator stiffness")),
        beta_only(spec(
            CFi,
            "c_FI",
            "N.s/m",
            NonNegative,
            2.0,
            "friction isolator damping",
        )),
        tunable(spec(KP, "k_p", "N/m", NonNegative, 2e4, "proportional gain")),
        tunable(spec(KI, "k_i", "N/(m.s)", NonNegative, 1e6, "integral gain")),
        tunable(spec(KD, "k_d", "N.s/m", NonNegative, 200.0, "derivative gain")),
        ParamSpec {
            display_unit: Some("mm/s"),
            ..spec(
                VR,
                "v_r",
                "m/s",
                Any,
                0.01,
                "velocity of the internal ramp reference; operating point of the linear analysis",
            )
        },
    ];
        let mut i = 0;
        while i < t.len() {
            assert!(t[i].id as usize == i, "PARAMS must be in ParamId order");
            i += 1;
        }
        t
    };

impl ParamId {
    pub const COUNT: usize = 14;

    /// All parameters in table order.
    pub const ALL: [ParamId; ParamId::COUNT] = {
        let mut a = [ParamId::MT; ParamId::COUNT];
        let mut i = 0;
        while i < ParamId::COUNT {
            a[i] = PARAMS[i].id;
            i += 1;
        }
        a
    };

    pub const fn spec(self) -> &'static ParamSpec {
        &PARAMS[self as usize]
    }

    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    /// The parameter the FMU calls `name`.
    pub fn from_name(name: &str) -> Option<ParamId> {
        PARAMS.iter().find(|s| s.name == name).map(|s| s.id)
    }

    /// The sign check that `fmi2SetReal` applies to one finite value (the coupling
    /// `f_S >= f_C` is [`Params::validate`]'s).
    pub fn check(self, value: f64) -> Result<(), String> {
        let (ok, allowed) = match self.spec().bound {
            Bound::Positive => (value > 0.0, "> 0"),
            Bound::NonNegative => (value >= 0.0, ">= 0"),
            Bound::Any => (true, ""),
        };
        if ok {
            return Ok(());
        }
        let name = self.name();
        Err(format!(
            "parameter {name} = {value}: allowed is {name} {allowed}"
        ))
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
    /// Adds `u_f = (m_t + m_b) r''` (docs/MODEL.md Eq. (14)).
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

/// `(name, bound)` of every real parameter in table order, for the study tools that take
/// parameters by name; derived from [`PARAMS`].
pub const PARAM_BOUNDS: [(&str, Bound); ParamId::COUNT] = {
    let mut t = [("", Bound::Any); ParamId::COUNT];
    let mut i = 0;
    while i < ParamId::COUNT {
        t[i] = (PARAMS[i].name, PARAMS[i].bound);
        i += 1;
    }
    t
};

impl Params {
    /// Total moving mass `m_alpha = m_t + m_b`.
    pub fn m_alpha(&self) -> f64 {
        self.m_t + self.m_b
    }

    /// The field that holds parameter `id`: the one map from the table to the equations'
    /// named fields.
    pub fn value_mut(&mut self, id: ParamId) -> &mut f64 {
        match id {
            ParamId::MT => &mut self.m_t,
            ParamId::MB => &mut self.m_b,
            ParamId::FS => &mut self.f_s,
            ParamId::FC => &mut self.f_c,
            ParamId::VS => &mut self.v_s,
            ParamId::Sigma0 => &mut self.sigma_0,
            ParamId::Sigma1 => &mut self.sigma_1,
            ParamId::Sigma2 => &mut self.sigma_2,
            ParamId::KFi => &mut self.k_fi,
            ParamId::CFi => &mut self.c_fi,
            ParamId::KP => &mut self.k_p,
            ParamId::KI => &mut self.k_i,
            ParamId::KD => &mut self.k_d,
            ParamId::VR => &mut self.v_r,
        }
    }

    /// The value of parameter `id`.
    #[inline]
    pub fn value(&self, id: ParamId) -> f64 {
        let mut p = *self;
        *p.value_mut(id)
    }

    /// The value of the parameter called `name` (FMU spelling), if there is one.
    pub fn get(&self, name: &str) -> Option<f64> {
        ParamId::from_name(name).map(|id| self.value(id))
    }

    /// Sets one parameter by its FMU name. Only the name is checked here; call
    /// [`Params::validate`] on the whole set, since `f_S >= f_C` couples two of them.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), UnknownParam> {
        let id = ParamId::from_name(name).ok_or_else(|| UnknownParam(name.to_string()))?;
        *self.value_mut(id) = value;
        Ok(())
    }

    /// Checks every value against its range: masses > 0, f_S >= f_C > 0, v_s > 0, sigma_0 > 0,
    /// sigma_1 >= 0, sigma_2 >= 0, k_FI > 0, c_FI >= 0, gains >= 0, all finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in &PARAMS {
            let value = self.value(spec.id);
            if !spec.bound.admits(value) {
                return Err(ParamError {
                    name: spec.name,
                    value,
                    allowed: spec.bound.describe().to_string(),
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
        let names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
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
