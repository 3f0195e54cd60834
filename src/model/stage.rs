//! Systems alpha and beta in absolute coordinates: the only place where the paper's state
//! equations (docs/MODEL.md Eq. (8) with Eq. (14)) and the outputs and their slopes are written.
//!
//! - alpha, `x = [q_t, v_t, z, e_int]`: one body of mass `m_alpha = m_t + m_b`, friction on it,
//!   `v = v_t`.
//! - beta, `x = [q_t, q_b, v_t, v_b, z, e_int]`: table and bearing coupled by the isolator
//!   `f_FI = k_FI (q_b - q_t) + c_FI (v_b - v_t)`; friction on the bearing, `v = v_b`; the
//!   actuator acts on the table.
//!
//! `e_int = integral of (q_t - r) dt`, so the paper's `epsilon_i = k_i e_int` (docs/MODEL.md,
//! Conventions).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::lugre::LuGre;
use super::params::{Options, Params, ReferenceSource};
use super::signals::{
    index_in, position, state_names, InputVar, OutputVar, StateVar, ALPHA_STATES, BETA_STATES,
};
use crate::ode::OdeSystem;

/// The two systems of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum System {
    /// Conventional stage, one body.
    Alpha,
    /// Stage with the friction isolator, table and bearing.
    Beta,
}

impl System {
    pub fn name(self) -> &'static str {
        match self {
            System::Alpha => "alpha",
            System::Beta => "beta",
        }
    }

    /// Number of continuous states.
    pub fn n_states(self) -> usize {
        StateVar::of_system(self).len()
    }
}

/// The input values of the model at one instant (the FMU inputs `r`, `r_dot`, `r_ddot`, `F_ext`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    pub r: f64,
    pub r_dot: f64,
    pub r_ddot: f64,
    pub f_ext: f64,
}

impl Inputs {
    /// The field of `input`: the one mapping from an input to its value.
    pub fn get_mut(&mut self, input: InputVar) -> &mut f64 {
        match input {
            InputVar::R => &mut self.r,
            InputVar::RDot => &mut self.r_dot,
            InputVar::RDdot => &mut self.r_ddot,
            InputVar::FExt => &mut self.f_ext,
        }
    }

    pub fn get(mut self, input: InputVar) -> f64 {
        *self.get_mut(input)
    }

    /// The values in the order of [`InputVar::ALL`].
    pub fn to_array(self) -> [f64; 4] {
        InputVar::ALL.map(|i| self.get(i))
    }

    pub fn from_array(a: [f64; 4]) -> Self {
        let mut u = Self::default();
        for i in InputVar::ALL {
            *u.get_mut(i) = a[i.index()];
        }
        u
    }
}

/// Inputs over a communication interval: `value + slope (t - t0)`. A zero slope holds the
/// inputs constant; a non-zero one is FMI's first-order input interpolation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputSignal {
    pub t0: f64,
    pub value: Inputs,
    pub slope: Inputs,
}

impl InputSignal {
    /// Constant inputs.
    pub fn constant(value: Inputs) -> Self {
        Self {
            t0: 0.0,
            value,
            slope: Inputs::default(),
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> Inputs {
        let dt = t - self.t0;
        Inputs {
            r: self.value.r + self.slope.r * dt,
            r_dot: self.value.r_dot + self.slope.r_dot * dt,
            r_ddot: self.value.r_ddot + self.slope.r_ddot * dt,
            f_ext: self.value.f_ext + self.slope.f_ext * dt,
        }
    }
}

/// The reference in use: `r`, `r'`, `r''`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    pub r: f64,
    pub r_dot: f64,
    pub r_ddot: f64,
}

/// Every output that is not a state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Reference in use.
    pub r_ref: f64,
    /// `e = q_t - r`.
    pub e: f64,
    /// `e' = v_t - r'`.
    pub e_dot: f64,
    /// `e_b = q_b - r` (beta; equals `e` for alpha, where table and bearing are one body).
    pub e_b: f64,
    /// Friction force `f_f` on the sliding body.
    pub f_friction: f64,
    /// Isolator force on the table `f_FI` (beta; 0 for alpha).
    pub f_fi: f64,
    /// Force of the internal controller `u = u_b + u_f` (0 in plant-only mode).
    pub f_control: f64,
}

/// A stage with `N` states: `Stage<4>` is System alpha, `Stage<6>` System beta.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stage<const N: usize> {
    pub params: Params,
    pub options: Options,
    pub input: InputSignal,
}

pub type Alpha = Stage<4>;
pub type Beta = Stage<6>;

/// What the right-hand side computes from the parameters alone: the friction model with its
/// `1/v_s` and the reciprocal masses. [`Stage::prepared`] works them out once for the many
/// evaluations of a call to the integrator; `rhs` works them out at each, with the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhsConstants {
    lugre: LuGre,
    /// The mass the actuator drives: `1/m_alpha` (alpha), `1/m_t` (beta).
    inv_m_t: f64,
    /// `1/m_b` (beta; 0 for alpha, which has one body).
    inv_m_b: f64,
}

/// A stage with its [`RhsConstants`] worked out: what to hand the integrator. The same system
/// bit for bit, with three divisions fewer in each right-hand side (two for alpha).
#[derive(Clone, Copy, Debug)]
pub struct Prepared<'a, const N: usize> {
    stage: &'a Stage<N>,
    k: RhsConstants,
}

impl<const N: usize> OdeSystem<N> for Prepared<'_, N>
where
    Stage<N>: StageModel<N>,
{
    const UNIT_ROWS: &'static [(usize, usize)] = <Stage<N> as OdeSystem<N>>::UNIT_ROWS;

    #[inline]
    fn rhs(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.stage.rhs_with(&self.k, t, x)
    }

    #[inline]
    fn jacobian(&self, t: f64, x: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.stage.jacobian(t, x)
    }

    #[inline]
    fn time_derivative(&self, t: f64, x: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        self.stage.time_derivative(t, x)
    }

    #[inline]
    fn piece(&self, t: f64, x: &SVector<f64, N>) -> u32 {
        self.stage.piece(t, x)
    }
}

/// Partial derivatives of the controller force `u` with respect to `q_t`, `v_t`, `e_int`.
struct ControlSlopes {
    d_qt: f64,
    d_vt: f64,
    d_eint: f64,
}

impl<const N: usize> Stage<N>
where
    Self: StageModel<N>,
{
    /// The stage with its [`RhsConstants`] worked out, for [`crate::solver::Integrator`]'s
    /// `integrate_to`: valid while the stage is not changed (it borrows it).
    pub fn prepared(&self) -> Prepared<'_, N> {
        Prepared {
            stage: self,
            k: self.rhs_constants(),
        }
    }
}

impl<const N: usize> Stage<N> {
    pub fn new(params: Params, options: Options) -> Self {
        Self {
            params,
            options,
            input: InputSignal::default(),
        }
    }

    /// The reference at time `t`: the internal ramp `r = v_r t` or the external inputs.
    #[inline]
    pub fn reference(&self, t: f64) -> Reference {
        match self.options.reference_source {
            ReferenceSource::InternalRamp => Reference {
                r: self.params.v_r * t,
                r_dot: self.params.v_r,
                r_ddot: 0.0,
            },
            ReferenceSource::External => {
                let u = self.input.at(t);
                Reference {
                    r: u.r,
                    r_dot: u.r_dot,
                    r_ddot: u.r_ddot,
                }
            }
        }
    }

    /// `u = u_b + u_f`, docs/MODEL.md Eqs. (6) and (14):
    /// `u_b = -k_i e_int - k_p e - k_d e'`, `u_f = (m_t + m_b) r''`.
    #[inline]
    fn control_force(&self, q_t: f64, v_t: f64, e_int: f64, re: &Reference) -> f64 {
        if !self.options.use_internal_controller {
            return 0.0;
        }
        let p = &self.params;
        let u_b = -p.k_i * e_int - p.k_p * (q_t - re.r) - p.k_d * (v_t - re.r_dot);
        let u_f = if self.options.use_feedforward {
            p.m_alpha() * re.r_ddot
        } else {
            0.0
        };
        u_b + u_f
    }

    fn control_slopes(&self) -> ControlSlopes {
        if self.options.use_internal_controller {
            ControlSlopes {
                d_qt: -self.params.k_p,
                d_vt: -self.params.k_d,
                d_eint: -self.params.k_i,
            }
        } else {
            ControlSlopes {
                d_qt: 0.0,
                d_vt: 0.0,
                d_eint: 0.0,
            }
        }
    }

    /// `d u / d [r, r_dot, r_ddot]` of docs/MODEL.md Eqs. (6) and (14):
    /// `[k_p, k_d, m_alpha]` (no last term without feedforward), zero without the controller.
    fn reference_gains(&self) -> [f64; 3] {
        if !self.options.use_internal_controller {
            return [0.0; 3];
        }
        let ff = if self.options.use_feedforward {
            self.params.m_alpha()
        } else {
            0.0
        };
        [self.params.k_p, self.params.k_d, ff]
    }

    /// `d u / d [r, r_dot, r_ddot]` with respect to the inputs: the reference gains in
    /// external-reference mode, zero for the internal ramp (which ignores the inputs).
    fn control_input_slopes(&self) -> [f64; 3] {
        if self.external_reference() {
            self.reference_gains()
        } else {
            [0.0; 3]
        }
    }

    /// `d u / d t` and `d F_ext / d t` at fixed state: `f` depends on time only through the
    /// reference (the ramp's `v_r`, or the slopes of the external `r`, `r'`, `r''`) and the
    /// slope of `F_ext`, all constant over an interval. Also returns `d r / d t`.
    fn time_rates(&self) -> (f64, f64, f64) {
        let rates = self.reference_rate();
        let g = self.reference_gains();
        let du = g[0] * rates[0] + g[1] * rates[1] + g[2] * rates[2];
        (du, self.input.slope.f_ext, rates[0])
    }

    /// `d [r, r_dot, r_ddot] / d t` of the reference in use: the ramp's `v_r`, or the slopes of
    /// the external inputs (constant over an interval).
    pub fn reference_rate(&self) -> [f64; 3] {
        match self.options.reference_source {
            ReferenceSource::InternalRamp => [self.params.v_r, 0.0, 0.0],
            ReferenceSource::External => [
                self.input.slope.r,
                self.input.slope.r_dot,
                self.input.slope.r_ddot,
            ],
        }
    }

    /// `d [r, r_dot, r_ddot] / d [r, r_dot, r_ddot, F_ext]` (inputs): the identity on the
    /// reference inputs in external-reference mode, zero for the internal ramp.
    pub fn reference_input_jacobian(&self) -> SMatrix<f64, 3, 4> {
        let mut j = SMatrix::<f64, 3, 4>::zeros();
        if self.external_reference() {
            j.fixed_view_mut::<3, 3>(0, 0).fill_with_identity();
        }
        j
    }

    fn external_reference(&self) -> bool {
        self.options.reference_source == ReferenceSource::External
    }

    #[inline]
    fn lugre(&self) -> LuGre {
        LuGre::from(&self.params)
    }
}

impl OdeSystem<4> for Alpha {
    /// `q_t' = v_t`, `e_int' = q_t - r` (docs/MODEL.md Eq. (8)).
    const UNIT_ROWS: &'static [(usize, usize)] = &[
        unit_row(&ALPHA_STATES, StateVar::Qt, StateVar::Vt),
        unit_row(&ALPHA_STATES, StateVar::Eint, StateVar::Qt),
    ];

    #[inline]
    fn rhs(&self, t: f64, x: &SVector<f64, 4>) -> SVector<f64, 4> {
        self.rhs_with(&self.rhs_constants(), t, x)
    }

    fn jacobian(&self, _t: f64, x: &SVector<f64, 4>) -> SMatrix<f64, 4, 4> {
        let fr = self.lugre().eval(x[1], x[2]);
        let c = self.control_slopes();
        let m = self.params.m_alpha();
        #[rustfmt::skip]
        let j = SMatrix::<f64, 4, 4>::new(
            0.0,        1.0,                          0.0,               0.0,
            c.d_qt / m, (c.d_vt - fr.dforce_dv) / m,  -fr.dforce_dz / m, c.d_eint / m,
            0.0,        fr.dzdot_dv,                  fr.dzdot_dz,       0.0,
            1.0,        0.0,                          0.0,               0.0,
        );
        j
    }

    /// docs/MODEL.md Eq. (8) for alpha depends on `t` through `u`, `F_ext` and `e_int' = q_t - r`.
    fn time_derivative(&self, _t: f64, _x: &SVector<f64, 4>) -> Option<SVector<f64, 4>> {
        let (du, df_ext, dr) = self.time_rates();
        Some(SVector::<f64, 4>::new(
            0.0,
            (du + df_ext) / self.params.m_alpha(),
            0.0,
            -dr,
        ))
    }

    /// The sign of the sliding velocity `v_t`: `|v|` in `a_z` has its kink at `v = 0`.
    #[inline]
    fn piece(&self, _t: f64, x: &SVector<f64, 4>) -> u32 {
        sign_piece(x[1])
    }
}

/// The unit row `(row of derivative, column of state)` of `derivative' = state`.
const fn unit_row<const N: usize>(
    states: &[StateVar; N],
    derivative: StateVar,
    state: StateVar,
) -> (usize, usize) {
    (index_in(states, derivative), index_in(states, state))
}

/// `0`, `1`, `2` for a negative, zero, positive sliding velocity.
#[inline]
fn sign_piece(v: f64) -> u32 {
    u32::from(v >= 0.0) + u32::from(v > 0.0)
}

impl OdeSystem<6> for Beta {
    /// `q_t' = v_t`, `q_b' = v_b`, `e_int' = q_t - r` (docs/MODEL.md Eq. (8)).
    const UNIT_ROWS: &'static [(usize, usize)] = &[
        unit_row(&BETA_STATES, StateVar::Qt, StateVar::Vt),
        unit_row(&BETA_STATES, StateVar::Qb, StateVar::Vb),
        unit_row(&BETA_STATES, StateVar::Eint, StateVar::Qt),
    ];

    #[inline]
    fn rhs(&self, t: f64, x: &SVector<f64, 6>) -> SVector<f64, 6> {
        self.rhs_with(&self.rhs_constants(), t, x)
    }

    fn jacobian(&self, _t: f64, x: &SVector<f64, 6>) -> SMatrix<f64, 6, 6> {
        let p = &self.params;
        let fr = self.lugre().eval(x[3], x[4]);
        let c = self.control_slopes();
        let (mt, mb, k, cf) = (p.m_t, p.m_b, p.k_fi, p.c_fi);
        #[rustfmt::skip]
        let j = SMatrix::<f64, 6, 6>::from_row_slice(&[
            0.0,               0.0,     1.0,               0.0,                       0.0,               0.0,
            0.0,               0.0,     0.0,               1.0,                       0.0,               0.0,
            (c.d_qt - k) / mt, k / mt,  (c.d_vt - cf) / mt, cf / mt,                  0.0,               c.d_eint / mt,
            k / mb,            -k / mb, cf / mb,           (-cf - fr.dforce_dv) / mb, -fr.dforce_dz / mb, 0.0,
            0.0,               0.0,     0.0,               fr.dzdot_dv,               fr.dzdot_dz,       0.0,
            1.0,               0.0,     0.0,               0.0,                       0.0,               0.0,
        ]);
        j
    }

    /// docs/MODEL.md Eq. (8) for beta depends on `t` through `u`, `F_ext` (on the table) and
    /// `e_int' = q_t - r`.
    fn time_derivative(&self, _t: f64, _x: &SVector<f64, 6>) -> Option<SVector<f64, 6>> {
        let (du, df_ext, dr) = self.time_rates();
        Some(SVector::<f64, 6>::from([
            0.0,
            0.0,
            (du + df_ext) / self.params.m_t,
            0.0,
            0.0,
            -dr,
        ]))
    }

    /// The sign of the bearing velocity `v_b`, the LuGre sliding velocity of System beta.
    #[inline]
    fn piece(&self, _t: f64, x: &SVector<f64, 6>) -> u32 {
        sign_piece(x[3])
    }
}

/// What the layers above need of either system beyond the right-hand side.
pub trait StageModel<const N: usize>: OdeSystem<N> {
    const SYSTEM: System;
    /// The state vector, in order (docs/MODEL.md Eq. (7)).
    const STATES: [StateVar; N];
    /// State names in state order, as the FMU's variables are called.
    const STATE_NAMES: [&'static str; N] = state_names(Self::STATES);
    /// Index of the sliding body's velocity (`v` of the LuGre model) and of `z`.
    const V_INDEX: usize;
    const Z_INDEX: usize = index_in(&Self::STATES, StateVar::Z);

    /// What the right-hand side needs of the parameters alone.
    fn rhs_constants(&self) -> RhsConstants;

    /// The right-hand side `f(t, x)` with `k` from [`Self::rhs_constants`]: the one place of the
    /// state equations (docs/MODEL.md Eq. (8)).
    fn rhs_with(&self, k: &RhsConstants, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;

    /// Output `o` at state `x`, with `re` the reference at the same time: a get computes only
    /// the outputs it is asked for.
    fn output(&self, o: OutputVar, re: &Reference, x: &SVector<f64, N>) -> f64;

    /// The non-state outputs at `(t, x)`.
    fn outputs(&self, t: f64, x: &SVector<f64, N>) -> Outputs;

    /// `d f / d [r, r_dot, r_ddot, F_ext]` at any state (the right-hand side is linear in them).
    fn input_jacobian(&self) -> SMatrix<f64, N, 4>;

    /// Typical magnitudes of the states, for absolute tolerances and FMI `nominal` values:
    /// 1 mm for positions, 10 mm/s for velocities, `f_C / sigma_0` for `z`, 1 mm s for `e_int`.
    fn state_nominals(&self) -> SVector<f64, N>;
}

/// Every output of `s` at state `x` with the reference `re`.
fn all_outputs<const N: usize, S: StageModel<N>>(
    s: &S,
    re: &Reference,
    x: &SVector<f64, N>,
) -> Outputs {
    let y = |o| s.output(o, re, x);
    Outputs {
        r_ref: y(OutputVar::RRef),
        e: y(OutputVar::E),
        e_dot: y(OutputVar::EDot),
        e_b: y(OutputVar::EB),
        f_friction: y(OutputVar::FFriction),
        f_fi: y(OutputVar::FFi),
        f_control: y(OutputVar::FControl),
    }
}

/// `f_C / sigma_0`, kept in `[MIN_POSITIVE, 1 m]`: extreme but valid parameters (a subnormal
/// `sigma_0`) must not give an infinite or zero nominal, which importers use as a tolerance scale.
fn nominal_z(p: &Params) -> f64 {
    (p.f_c / p.sigma_0).clamp(f64::MIN_POSITIVE, 1.0)
}

impl StageModel<4> for Alpha {
    const SYSTEM: System = System::Alpha;
    const STATES: [StateVar; 4] = ALPHA_STATES;
    /// One body: the table's velocity slides.
    const V_INDEX: usize = index_in(&ALPHA_STATES, StateVar::Vt);

    #[inline]
    fn rhs_constants(&self) -> RhsConstants {
        RhsConstants {
            lugre: self.lugre(),
            inv_m_t: 1.0 / self.params.m_alpha(),
            inv_m_b: 0.0,
        }
    }

    #[inline]
    fn rhs_with(&self, k: &RhsConstants, t: f64, x: &SVector<f64, 4>) -> SVector<f64, 4> {
        let (q_t, v_t, z, e_int) = (x[0], x[1], x[2], x[3]);
        let re = self.reference(t);
        let f_ext = self.input.at(t).f_ext;
        // `u + F_ext` does not depend on the friction: only a subtraction and a multiplication
        // follow the friction force on the critical path.
        let fr = k.lugre.eval(v_t, z);
        let u = self.control_force(q_t, v_t, e_int, &re);
        SVector::<f64, 4>::new(
            v_t,
            ((u + f_ext) - fr.force) * k.inv_m_t,
            fr.z_dot,
            q_t - re.r,
        )
    }

    fn outputs(&self, t: f64, x: &SVector<f64, 4>) -> Outputs {
        all_outputs(self, &self.reference(t), x)
    }

    fn output(&self, o: OutputVar, re: &Reference, x: &SVector<f64, 4>) -> f64 {
        match o {
            OutputVar::RRef => re.r,
            OutputVar::E | OutputVar::EB => x[0] - re.r,
            OutputVar::EDot => x[1] - re.r_dot,
            OutputVar::FFriction => self.lugre().force(x[1], x[2]),
            OutputVar::FFi => 0.0,
            OutputVar::FControl => self.control_force(x[0], x[1], x[3], re),
        }
    }

    fn input_jacobian(&self) -> SMatrix<f64, 4, 4> {
        let m = self.params.m_alpha();
        let [dr, drd, drdd] = self.control_input_slopes();
        let de_dr = if self.external_reference() { -1.0 } else { 0.0 };
        #[rustfmt::skip]
        let j = SMatrix::<f64, 4, 4>::new(
            0.0,    0.0,     0.0,      0.0,
            dr / m, drd / m, drdd / m, 1.0 / m,
            0.0,    0.0,     0.0,      0.0,
            de_dr,  0.0,     0.0,      0.0,
        );
        j
    }

    fn state_nominals(&self) -> SVector<f64, 4> {
        SVector::<f64, 4>::new(1e-3, 1e-2, nominal_z(&self.params), 1e-3)
    }
}

impl StageModel<6> for Beta {
    const SYSTEM: System = System::Beta;
    const STATES: [StateVar; 6] = BETA_STATES;
    /// The bearing carries the friction.
    const V_INDEX: usize = index_in(&BETA_STATES, StateVar::Vb);

    #[inline]
    fn rhs_constants(&self) -> RhsConstants {
        RhsConstants {
            lugre: self.lugre(),
            inv_m_t: 1.0 / self.params.m_t,
            inv_m_b: 1.0 / self.params.m_b,
        }
    }

    #[inline]
    fn rhs_with(&self, k: &RhsConstants, t: f64, x: &SVector<f64, 6>) -> SVector<f64, 6> {
        let (q_t, q_b, v_t, v_b, z, e_int) = (x[0], x[1], x[2], x[3], x[4], x[5]);
        let p = &self.params;
        let re = self.reference(t);
        let f_ext = self.input.at(t).f_ext;
        let fr = k.lugre.eval(v_b, z);
        let f_fi = p.k_fi * (q_b - q_t) + p.c_fi * (v_b - v_t);
        let u = self.control_force(q_t, v_t, e_int, &re);
        SVector::<f64, 6>::from([
            v_t,
            v_b,
            (f_fi + u + f_ext) * k.inv_m_t,
            (-f_fi - fr.force) * k.inv_m_b,
            fr.z_dot,
            q_t - re.r,
        ])
    }

    fn outputs(&self, t: f64, x: &SVector<f64, 6>) -> Outputs {
        all_outputs(self, &self.reference(t), x)
    }

    fn output(&self, o: OutputVar, re: &Reference, x: &SVector<f64, 6>) -> f64 {
        let p = &self.params;
        match o {
            OutputVar::RRef => re.r,
            OutputVar::E => x[0] - re.r,
            OutputVar::EDot => x[2] - re.r_dot,
            OutputVar::EB => x[1] - re.r,
            OutputVar::FFriction => self.lugre().force(x[3], x[4]),
            OutputVar::FFi => p.k_fi * (x[1] - x[0]) + p.c_fi * (x[3] - x[2]),
            OutputVar::FControl => self.control_force(x[0], x[2], x[5], re),
        }
    }

    fn input_jacobian(&self) -> SMatrix<f64, 6, 4> {
        let m = self.params.m_t;
        let [dr, drd, drdd] = self.control_input_slopes();
        let de_dr = if self.external_reference() { -1.0 } else { 0.0 };
        let mut j = SMatrix::<f64, 6, 4>::zeros();
        j[(2, 0)] = dr / m;
        j[(2, 1)] = drd / m;
        j[(2, 2)] = drdd / m;
        j[(2, 3)] = 1.0 / m;
        j[(5, 0)] = de_dr;
        j
    }

    fn state_nominals(&self) -> SVector<f64, 6> {
        SVector::<f64, 6>::from([1e-3, 1e-3, 1e-2, 1e-2, nominal_z(&self.params), 1e-3])
    }
}

/// `d y / d x` and `d y / d [r, r_dot, r_ddot]` of the non-state outputs `y` (rows in
/// [`OutputVar::ALL`] order), with respect to the reference in use whatever its source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputJacobian<const N: usize> {
    pub dx: SMatrix<f64, { OutputVar::COUNT }, N>,
    pub dref: SMatrix<f64, { OutputVar::COUNT }, 3>,
}

impl<const N: usize> Stage<N>
where
    Stage<N>: StageModel<N>,
{
    /// The slopes of [`StageModel::outputs`] at state `x`: the outputs are linear in the states
    /// and the reference except the friction force, whose slopes are [`super::FrictionEval`]'s.
    pub fn output_jacobian(&self, x: &SVector<f64, N>) -> OutputJacobian<N> {
        let states = &<Self as StageModel<N>>::STATES;
        let at = |s: StateVar| position(states, s);
        let qt = at(StateVar::Qt).unwrap_or(0);
        let vt = at(StateVar::Vt).unwrap_or(0);
        // Alpha: table and bearing are one body.
        let qb = at(StateVar::Qb).unwrap_or(qt);
        let vb = at(StateVar::Vb).unwrap_or(vt);
        let z = <Self as StageModel<N>>::Z_INDEX;
        let ei = at(StateVar::Eint).unwrap_or(0);
        let v = <Self as StageModel<N>>::V_INDEX;
        let p = &self.params;

        let mut dx = SMatrix::<f64, { OutputVar::COUNT }, N>::zeros();
        let mut dref = SMatrix::<f64, { OutputVar::COUNT }, 3>::zeros();
        let (r, rd) = (0, 1);
        dref[(OutputVar::RRef.index(), r)] = 1.0;
        dx[(OutputVar::E.index(), qt)] = 1.0;
        dref[(OutputVar::E.index(), r)] = -1.0;
        dx[(OutputVar::EDot.index(), vt)] = 1.0;
        dref[(OutputVar::EDot.index(), rd)] = -1.0;
        dx[(OutputVar::EB.index(), qb)] = 1.0;
        dref[(OutputVar::EB.index(), r)] = -1.0;

        let fr = self.lugre().eval(x[v], x[z]);
        dx[(OutputVar::FFriction.index(), v)] = fr.dforce_dv;
        dx[(OutputVar::FFriction.index(), z)] = fr.dforce_dz;

        // f_FI = k_FI (q_b - q_t) + c_FI (v_b - v_t) (docs/MODEL.md Eq. (9)), beta only.
        if at(StateVar::Qb).is_some() {
            let o = OutputVar::FFi.index();
            dx[(o, qb)] = p.k_fi;
            dx[(o, qt)] = -p.k_fi;
            dx[(o, vb)] = p.c_fi;
            dx[(o, vt)] = -p.c_fi;
        }

        let o = OutputVar::FControl.index();
        let c = self.control_slopes();
        dx[(o, qt)] = c.d_qt;
        dx[(o, vt)] = c.d_vt;
        dx[(o, ei)] = c.d_eint;
        for (k, g) in self.reference_gains().into_iter().enumerate() {
            dref[(o, k)] = g;
        }
        OutputJacobian { dx, dref }
    }

    /// `d y / d t` of the non-state outputs along the trajectory at `(t, x)`: through the
    /// states and through the reference's rate.
    pub fn output_derivatives(
        &self,
        t: f64,
        x: &SVector<f64, N>,
    ) -> SVector<f64, { OutputVar::COUNT }> {
        let f = self.rhs(t, x);
        let s = self.output_jacobian(x);
        let rate = self.reference_rate();
        SVector::<f64, { OutputVar::COUNT }>::from_fn(|i, _| {
            let mut d = (s.dx.row(i) * f)[0];
            for (j, r) in rate.iter().enumerate() {
                d += s.dref[(i, j)] * r;
            }
            d
        })
    }
}
