//! Physical parameters, controller gains and structural options: the parameter table
//! [`PARAMS`] (names, value references, units, ranges, the paper's defaults of docs/MODEL.md
//! Eqs. (35), (36) and v_r = 10 mm/s), the named fields the equations read, and the validation.

use serde::{Deserialize, Serialize};
use std::fmt;

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub id: ParamId,
    /// Variable name as the FMU spells it (and as `serde` writes the field).
    pub name: &'static str,
    /// Value reference of the FMU variable; stable, since importers and scripts store it.
    pub vr: u32,
    /// The symbol in docs/MODEL.md (LaTeX).
    pub symbol: &'static str,
    /// SI unit as the model description writes it.
    pub unit: &'static str,
    pub display_unit: Option<&'static str>,
    pub bound: Bound,
    /// A parameter this one may not be smaller than (`f_S >= f_C`).
    pub at_least: Option<ParamId>,
    /// The paper's value (docs/MODEL.md, Eqs. (35) and (36); `v_r` = 10 mm/s).
    pub default: f64,
    pub description: &'static str,
    /// Retunable between steps (the gains); the others are fixed after initialization.
    pub tunable: bool,
    /// Only System beta has it (the isolator).
    pub beta_only: bool,
}

impl ParamSpec {
    /// The fields a row may leave out.
    const BASE: ParamSpec = ParamSpec {
        id: ParamId::MT,
        name: "",
        vr: 0,
        symbol: "",
        unit: "",
        display_unit: None,
        bound: Bound::Any,
        at_least: None,
        default: f64::NAN,
        description: "",
        tunable: false,
        beta_only: false,
    };
}

/// Writes, from one list of rows, the struct [`Params`] (one named `f64` field per row, which
/// serializes under the FMU name), the enum [`ParamId`], the table [`PARAMS`] and the map
/// between them: adding a parameter is adding a row here and the equation that reads it.
macro_rules! parameter_table {
    ($( $(#[$doc:meta])* $id:ident $field:ident $name:literal { $($key:ident: $value:expr),* $(,)? } )*) => {
        /// Every real-valued parameter of both systems. Field names follow the FMU's variable
        /// names (`serde` writes the FMU spelling), so a JSON parameter file reads like the FMU.
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Params {
            $( $(#[$doc])* #[serde(rename = $name)] pub $field: f64, )*
        }

        /// A real parameter of [`Params`], by meaning: the typed key of the FMU's parameter
        /// variables.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum ParamId { $($id),* }

        /// Every real parameter of both systems, in [`ParamId`] order: the one place where a
        /// parameter's name, value reference, unit, range, default and meaning are written.
        pub const PARAMS: [ParamSpec; ParamId::COUNT] = [
            $( ParamSpec { id: ParamId::$id, name: $name, $($key: $value,)* ..ParamSpec::BASE }, )*
        ];

        impl ParamId {
            pub const COUNT: usize = [$(ParamId::$id),*].len();
            /// All parameters in table order.
            pub const ALL: [ParamId; ParamId::COUNT] = [$(ParamId::$id),*];
        }

        impl Params {
            /// The field that holds parameter `id`.
            pub fn value_mut(&mut self, id: ParamId) -> &mut f64 {
                match id { $( ParamId::$id => &mut self.$field, )* }
            }

            /// The value of parameter `id`.
            #[inline]
            pub fn value(&self, id: ParamId) -> f64 {
                match id { $( ParamId::$id => self.$field, )* }
            }
        }

        impl Default for Params {
            /// The `default` column of [`PARAMS`].
            fn default() -> Self {
                Self { $( $field: ParamId::$id.spec().default, )* }
            }
        }
    };
}

parameter_table! {
    /// Table mass [kg].
    MT m_t "m_t" {
        vr: 1, symbol: "m_t", unit: "kg", bound: Bound::Positive, default: 1.0,
        description: "table mass",
    }
    /// Bearing mass [kg]; System alpha moves `m_t + m_b` as one body.
    MB m_b "m_b" {
        vr: 2, symbol: "m_b", unit: "kg", bound: Bound::Positive, default: 0.5,
        description: "bearing mass (alpha moves m_t + m_b as one body)",
    }
    /// Static friction [N].
    FS f_s "f_S" {
        vr: 3, symbol: "f_S", unit: "N", bound: Bound::Positive, at_least: Some(ParamId::FC),
        default: 6.5, description: "static friction force (f_S >= f_C)",
    }
    /// Coulomb friction [N].
    FC f_c "f_C" {
        vr: 4, symbol: "f_C", unit: "N", bound: Bound::Positive, default: 5.1,
        description: "Coulomb friction force",
    }
    /// Stribeck velocity [m/s].
    VS v_s "v_s" {
        vr: 5, symbol: "v_s", unit: "m/s", bound: Bound::Positive, default: 0.0167,
        description: "Stribeck velocity",
    }
    /// Bristle stiffness [N/m].
    Sigma0 sigma_0 "sigma_0" {
        vr: 6, symbol: "\\sigma_0", unit: "N/m", bound: Bound::Positive, default: 2.2e6,
        description: "bristle stiffness",
    }
    /// Bristle micro-damping [N s/m].
    Sigma1 sigma_1 "sigma_1" {
        vr: 7, symbol: "\\sigma_1", unit: "N.s/m", bound: Bound::NonNegative, default: 237.0,
        description: "bristle micro-damping",
    }
    /// Viscous friction [N s/m].
    Sigma2 sigma_2 "sigma_2" {
        vr: 8, symbol: "\\sigma_2", unit: "N.s/m", bound: Bound::NonNegative, default: 14.2,
        description: "viscous friction coefficient",
    }
    /// Isolator stiffness [N/m] (System beta only).
    KFi k_fi "k_FI" {
        vr: 9, symbol: "k_{FI}", unit: "N/m", bound: Bound::Positive, default: 4e4,
        description: "friction isolator stiffness", beta_only: true,
    }
    /// Isolator damping [N s/m] (System beta only).
    CFi c_fi "c_FI" {
        vr: 10, symbol: "c_{FI}", unit: "N.s/m", bound: Bound::NonNegative, default: 2.0,
        description: "friction isolator damping", beta_only: true,
    }
    /// Proportional gain [N/m].
    KP k_p "k_p" {
        vr: 11, symbol: "k_p", unit: "N/m", bound: Bound::NonNegative, default: 2e4,
        description: "proportional gain", tunable: true,
    }
    /// Integral gain [N/(m s)].
    KI k_i "k_i" {
        vr: 12, symbol: "k_i", unit: "N/(m.s)", bound: Bound::NonNegative, default: 1e6,
        description: "integral gain", tunable: true,
    }
    /// Derivative gain [N s/m].
    KD k_d "k_d" {
        vr: 13, symbol: "k_d", unit: "N.s/m", bound: Bound::NonNegative, default: 200.0,
        description: "derivative gain", tunable: true,
    }
    /// Velocity of the internal ramp reference and operating point of the linear analysis [m/s].
    VR v_r "v_r" {
        vr: 14, symbol: "v_r", unit: "m/s", display_unit: Some("mm/s"), bound: Bound::Any,
        default: 0.01,
        description: "velocity of the internal ramp reference; operating point of the linear analysis",
    }
}

/// The table is in [`ParamId`] order (so that `PARAMS[id as usize]` is `id`'s row) and its
/// value references are distinct.
const _: () = {
    let mut i = 0;
    while i < ParamId::COUNT {
        assert!(
            PARAMS[i].id as usize == i,
            "PARAMS must be in ParamId order"
        );
        let mut j = 0;
        while j < i {
            assert!(
                PARAMS[i].vr != PARAMS[j].vr,
                "value references of PARAMS repeat"
            );
            j += 1;
        }
        i += 1;
    }
};

impl ParamId {
    pub const fn spec(self) -> &'static ParamSpec {
        &PARAMS[self as usize]
    }

    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    pub const fn vr(self) -> u32 {
        self.spec().vr
    }

    /// The parameter the FMU calls `name`.
    pub fn from_name(name: &str) -> Option<ParamId> {
        PARAMS.iter().find(|s| s.name == name).map(|s| s.id)
    }

    /// The sign check that `fmi2SetReal` applies to one finite value (the coupling
    /// `f_S >= f_C` is [`Params::validate`]'s).
    pub fn check(self, value: f64) -> Result<(), String> {
        let bound = self.spec().bound;
        if bound.admits(value) {
            return Ok(());
        }
        let name = self.name();
        Err(format!(
            "parameter {name} = {value}: allowed is {name} {}",
            bound.symbol()
        ))
    }
}

/// How many parameters are [`ParamSpec::tunable`].
pub const TUNABLE_COUNT: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < PARAMS.len() {
        n += PARAMS[i].tunable as usize;
        i += 1;
    }
    n
};

/// The tunable parameters, in [`PARAMS`] order.
pub const TUNABLES: [ParamId; TUNABLE_COUNT] = {
    let mut t = [ParamId::ALL[0]; TUNABLE_COUNT];
    let (mut i, mut k) = (0, 0);
    while i < PARAMS.len() {
        if PARAMS[i].tunable {
            t[k] = PARAMS[i].id;
            k += 1;
        }
        i += 1;
    }
    t
};

impl Params {
    /// The values of [`TUNABLES`], in that order.
    #[inline(always)]
    pub fn tunable_values(&self) -> [f64; TUNABLE_COUNT] {
        TUNABLES.map(|id| self.value(id))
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

    /// The bound as a relation, e.g. `> 0`.
    pub fn symbol(self) -> &'static str {
        match self {
            Bound::Positive => "> 0",
            Bound::NonNegative => ">= 0",
            Bound::Any => "finite",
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

impl Params {
    /// Total moving mass `m_alpha = m_t + m_b`.
    pub fn m_alpha(&self) -> f64 {
        self.m_t + self.m_b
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

    /// Checks every value against its row of [`PARAMS`]: its bound, then its `at_least`
    /// coupling.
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
        for spec in &PARAMS {
            let (value, Some(lower)) = (self.value(spec.id), spec.at_least) else {
                continue;
            };
            let bound = self.value(lower);
            if value < bound {
                return Err(ParamError {
                    name: spec.name,
                    value,
                    allowed: format!(">= {} ({bound})", lower.name()),
                });
            }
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
        for spec in &PARAMS {
            q.set(spec.name, p.get(spec.name).unwrap()).unwrap();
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
