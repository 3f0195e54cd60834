//! The states and the non-state outputs of both systems, by meaning. Their positions in the
//! state vector are [`ALPHA_STATES`] and [`BETA_STATES`] (docs/MODEL.md Eq. (7)); the outputs'
//! order is [`OutputVar::ALL`], used for the output Jacobian's rows.

use super::stage::System;

/// An input, by meaning. Its position (`index`) is that of [`crate::model::Inputs::to_array`] and of the
/// columns of the input Jacobian.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputVar {
    R,
    RDot,
    RDdot,
    FExt,
}

impl InputVar {
    pub const ALL: [InputVar; 4] = [InputVar::R, InputVar::RDot, InputVar::RDdot, InputVar::FExt];

    pub const fn index(self) -> usize {
        self as usize
    }

    /// The FMU's variable name.
    pub const fn name(self) -> &'static str {
        match self {
            InputVar::R => "r",
            InputVar::RDot => "r_dot",
            InputVar::RDdot => "r_ddot",
            InputVar::FExt => "F_ext",
        }
    }
}

/// A continuous state, by meaning; its position in the state vector depends on the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StateVar {
    Qt,
    Vt,
    Qb,
    Vb,
    Z,
    Eint,
}

/// System alpha's state vector `[q_t, v_t, z, e_int]` (docs/MODEL.md Eq. (7a)).
pub const ALPHA_STATES: [StateVar; 4] = [StateVar::Qt, StateVar::Vt, StateVar::Z, StateVar::Eint];

/// System beta's state vector `[q_t, q_b, v_t, v_b, z, e_int]` (docs/MODEL.md Eq. (7b)).
pub const BETA_STATES: [StateVar; 6] = [
    StateVar::Qt,
    StateVar::Qb,
    StateVar::Vt,
    StateVar::Vb,
    StateVar::Z,
    StateVar::Eint,
];

impl StateVar {
    /// The FMU's variable name.
    pub const fn name(self) -> &'static str {
        match self {
            StateVar::Qt => "q_t",
            StateVar::Vt => "v_t",
            StateVar::Qb => "q_b",
            StateVar::Vb => "v_b",
            StateVar::Z => "z",
            StateVar::Eint => "e_int",
        }
    }

    /// The states of `system` in state-vector order.
    pub const fn of_system(system: System) -> &'static [StateVar] {
        match system {
            System::Alpha => &ALPHA_STATES,
            System::Beta => &BETA_STATES,
        }
    }

    /// Index in the state vector of `system`, `None` for the bearing states of alpha.
    pub const fn index(self, system: System) -> Option<usize> {
        position(Self::of_system(system), self)
    }
}

/// Position of `s` in `states`.
pub const fn position(states: &[StateVar], s: StateVar) -> Option<usize> {
    let mut i = 0;
    while i < states.len() {
        if states[i] as u8 == s as u8 {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// Position of `s` in `states`; a compile error where used in a constant if it is missing.
pub const fn index_in<const N: usize>(states: &[StateVar; N], s: StateVar) -> usize {
    match position(states, s) {
        Some(i) => i,
        None => panic!("state not in the state vector"),
    }
}

/// The names of `states`.
pub const fn state_names<const N: usize>(states: [StateVar; N]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = states[i].name();
        i += 1;
    }
    names
}

/// A non-state output, by meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputVar {
    RRef,
    E,
    EDot,
    EB,
    FFriction,
    FFi,
    FControl,
}

impl OutputVar {
    pub const COUNT: usize = 7;

    /// In row order of the output Jacobian.
    pub const ALL: [OutputVar; OutputVar::COUNT] = [
        OutputVar::RRef,
        OutputVar::E,
        OutputVar::EDot,
        OutputVar::EB,
        OutputVar::FFriction,
        OutputVar::FFi,
        OutputVar::FControl,
    ];

    /// Row in the output Jacobian ([`OutputVar::ALL`] order).
    pub const fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Alpha, Beta, Options, Params};
    use crate::ode::OdeSystem;
    use nalgebra::SVector;

    /// The declared state order is the one the equations use: `q' = v` for each body and
    /// `e_int' = q_t - r`.
    #[test]
    fn state_order_is_the_order_of_the_equations() {
        let p = Params::default();
        let t = 0.3;
        let a = Alpha::new(p, Options::default());
        let xa = SVector::<f64, 4>::new(1.1e-3, 0.012, 1.3e-6, 2e-4);
        let fa = a.rhs(t, &xa);
        let i = |s: StateVar| s.index(System::Alpha).unwrap();
        assert_eq!(fa[i(StateVar::Qt)], xa[i(StateVar::Vt)]);
        assert_eq!(fa[i(StateVar::Eint)], xa[i(StateVar::Qt)] - p.v_r * t);
        let b = Beta::new(p, Options::default());
        let xb = SVector::<f64, 6>::from([1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4]);
        let fb = b.rhs(t, &xb);
        let j = |s: StateVar| s.index(System::Beta).unwrap();
        assert_eq!(fb[j(StateVar::Qt)], xb[j(StateVar::Vt)]);
        assert_eq!(fb[j(StateVar::Qb)], xb[j(StateVar::Vb)]);
        assert_eq!(fb[j(StateVar::Eint)], xb[j(StateVar::Qt)] - p.v_r * t);
        assert_eq!(StateVar::Qb.index(System::Alpha), None);
    }

    #[test]
    fn output_rows_follow_the_enum() {
        for (i, o) in OutputVar::ALL.iter().enumerate() {
            assert_eq!(o.index(), i);
        }
    }

    /// Each input reaches its own field, in both directions, at its position.
    #[test]
    fn inputs_by_meaning() {
        use crate::model::Inputs;
        let u = Inputs {
            r: 1.0,
            r_dot: 2.0,
            r_ddot: 3.0,
            f_ext: 4.0,
        };
        assert_eq!(u.to_array(), [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(Inputs::from_array(u.to_array()), u);
        assert_eq!(u.get(InputVar::FExt), 4.0);
        for (k, i) in InputVar::ALL.iter().enumerate() {
            assert_eq!(i.index(), k);
        }
    }
}
