//! Partial derivatives of the outputs, for `fmi2GetDirectionalDerivative` and
//! `fmi2GetRealOutputDerivatives`. The state Jacobian and the input Jacobian come from the model;
//! the outputs are linear in the states except the friction force, whose slopes are the model's
//! [`crate::model::FrictionEval`].

use nalgebra::{SMatrix, SVector};

use super::variables::{OutputVar, StateVar};
use crate::model::{LuGre, Stage, StageModel};

pub const NO: usize = OutputVar::COUNT;

/// `d y / d x` and `d y / d [r, r_dot, r_ddot]` (the reference in use, whatever its source).
pub struct OutputSlopes<const N: usize> {
    pub dx: SMatrix<f64, NO, N>,
    pub dref: SMatrix<f64, NO, 3>,
}

/// The output slopes of `stage` at state `x`.
pub fn output_slopes<const N: usize>(stage: &Stage<N>, x: &SVector<f64, N>) -> OutputSlopes<N>
where
    Stage<N>: StageModel<N>,
{
    let sys = <Stage<N> as StageModel<N>>::SYSTEM;
    let p = &stage.params;
    let at = |s: StateVar| s.index(sys);
    let qt = at(StateVar::Qt).unwrap_or(0);
    let vt = at(StateVar::Vt).unwrap_or(0);
    // Alpha: table and bearing are one body.
    let qb = at(StateVar::Qb).unwrap_or(qt);
    let vb = at(StateVar::Vb).unwrap_or(vt);
    let z = at(StateVar::Z).unwrap_or(0);
    let ei = at(StateVar::Eint).unwrap_or(0);
    let v = <Stage<N> as StageModel<N>>::V_INDEX;

    let mut dx = SMatrix::<f64, NO, N>::zeros();
    let mut dref = SMatrix::<f64, NO, 3>::zeros();
    let (r, rd, rdd) = (0, 1, 2);

    dref[(OutputVar::RRef.index(), r)] = 1.0;

    dx[(OutputVar::E.index(), qt)] = 1.0;
    dref[(OutputVar::E.index(), r)] = -1.0;

    dx[(OutputVar::EDot.index(), vt)] = 1.0;
    dref[(OutputVar::EDot.index(), rd)] = -1.0;

    dx[(OutputVar::EB.index(), qb)] = 1.0;
    dref[(OutputVar::EB.index(), r)] = -1.0;

    let fr = LuGre::from(p).eval(x[v], x[z]);
    dx[(OutputVar::FFriction.index(), v)] = fr.dforce_dv;
    dx[(OutputVar::FFriction.index(), z)] = fr.dforce_dz;

    if at(StateVar::Qb).is_some() {
        let o = OutputVar::FFi.index();
        dx[(o, qb)] = p.k_fi;
        dx[(o, qt)] = -p.k_fi;
        dx[(o, vb)] = p.c_fi;
        dx[(o, vt)] = -p.c_fi;
    }

    if stage.options.use_internal_controller {
        let o = OutputVar::FControl.index();
        dx[(o, qt)] = -p.k_p;
        dx[(o, vt)] = -p.k_d;
        dx[(o, ei)] = -p.k_i;
        dref[(o, r)] = p.k_p;
        dref[(o, rd)] = p.k_d;
        if stage.options.use_feedforward {
            dref[(o, rdd)] = p.m_alpha();
        }
    }
    OutputSlopes { dx, dref }
}
