"""Independent SciPy implementation of the motion-stage equations.

Written from the paper (friction-isolator-motion-stage.tex, Modeling section) and its reading
notes (NOTES.md, which win where they disagree); it does not call the Rust code.

- LuGre: z' = v - a_z(v) z (NOTES slip 1), a_z = |v| / g(v),
  g(v) = (f_C + (f_S - f_C) exp(-(v/v_s)^2)) / sigma_0, f_f = sigma_0 z + sigma_1 z' + sigma_2 v.
- System alpha, x = [q_t, v_t, z, e_int]: one body m_t + m_b, friction on it, v = v_t.
- System beta, x = [q_t, q_b, v_t, v_b, z, e_int]: table m_t and bearing m_b coupled by
  f_FI = k_FI (q_b - q_t) + c_FI (v_b - v_t); friction on the bearing (v = v_b), actuator on the
  table.
- Controller (Eq. linearPIDStructure, Eq. fullController): u = u_b + u_f,
  u_b = -k_i e_int - k_p e - k_d e', e = q_t - r, e_int = integral of e dt, u_f = (m_t + m_b) r''.
- Reference: internal ramp r = v_r t, or any r(t), r'(t), r''(t) supplied by the caller.
- F_ext adds to the force on the table; in plant-only mode u = 0 and F_ext is the whole actuator
  force (e_int still integrates q_t - r).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np
from scipy.integrate import solve_ivp

# Eq. (standardParam), Eq. (standardGain), v_r = 10 mm/s.
DEFAULTS = dict(
    m_t=1.0,
    m_b=0.5,
    f_S=6.5,
    f_C=5.1,
    v_s=0.0167,
    sigma_0=2.2e6,
    sigma_1=237.0,
    sigma_2=14.2,
    k_FI=4e4,
    c_FI=2.0,
    k_p=2e4,
    k_i=1e6,
    k_d=200.0,
    v_r=0.01,
)

LIMIT_CYCLE_GAINS = dict(k_p=6.5e5, k_i=1e6, k_d=20.0)

STATE_NAMES = {
    "alpha": ["q_t", "v_t", "z", "e_int"],
    "beta": ["q_t", "q_b", "v_t", "v_b", "z", "e_int"],
}

OUTPUT_NAMES = ["r_ref", "e", "e_dot", "e_b", "F_friction", "F_FI", "F_control"]


def nominals(system: str, params: dict) -> np.ndarray:
    """Typical state magnitudes: 1 mm, 10 mm/s, f_C / sigma_0 for z, 1 mm s for e_int."""
    zn = params["f_C"] / params["sigma_0"]
    by_name = dict(q_t=1e-3, q_b=1e-3, v_t=1e-2, v_b=1e-2, z=zn, e_int=1e-3)
    return np.array([by_name[n] for n in STATE_NAMES[system]])


Signal = Callable[[float], float]


@dataclass
class Stage:
    """One of the two systems with its parameters and structural options.

    `reference` is None for the internal ramp, else a function t -> (r, r_dot, r_ddot).
    `f_ext` is None for zero, else a function t -> F_ext. Both are evaluated inside the
    right-hand side, so piecewise definitions must be integrated piece by piece
    (see `integrate_pieces`).
    """

    system: str = "alpha"
    params: dict = field(default_factory=dict)
    use_internal_controller: bool = True
    use_feedforward: bool = True
    reference: Optional[Callable[[float], tuple]] = None
    f_ext: Optional[Signal] = None

    def __post_init__(self):
        if self.system not in STATE_NAMES:
            raise ValueError(self.system)
        unknown = set(self.params) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"unknown parameters {unknown}")
        self.params = dict(DEFAULTS, **self.params)

    @property
    def n(self) -> int:
        return len(STATE_NAMES[self.system])

    def ref(self, t: float) -> tuple:
        if self.reference is None:
            v_r = self.params["v_r"]
            return v_r * t, v_r, 0.0
        return self.reference(t)

    def force_ext(self, t: float) -> float:
        return 0.0 if self.f_ext is None else self.f_ext(t)

    # LuGre friction (Modeling section, with NOTES slip 1).
    def friction(self, v: float, z: float) -> tuple:
        p = self.params
        g = (p["f_C"] + (p["f_S"] - p["f_C"]) * math.exp(-((v / p["v_s"]) ** 2))) / p["sigma_0"]
        z_dot = v - abs(v) / g * z
        f_f = p["sigma_0"] * z + p["sigma_1"] * z_dot + p["sigma_2"] * v
        return z_dot, f_f

    def control(self, t: float, q_t: float, v_t: float, e_int: float) -> float:
        if not self.use_internal_controller:
            return 0.0
        p = self.params
        r, r_dot, r_ddot = self.ref(t)
        u_b = -p["k_i"] * e_int - p["k_p"] * (q_t - r) - p["k_d"] * (v_t - r_dot)
        u_f = (p["m_t"] + p["m_b"]) * r_ddot if self.use_feedforward else 0.0
        return u_b + u_f

    def rhs(self, t: float, x: Sequence[float]) -> list:
        p = self.params
        r = self.ref(t)[0]
        fe = self.force_ext(t)
        if self.system == "alpha":
            q_t, v_t, z, e_int = x
            z_dot, f_f = self.friction(v_t, z)
            u = self.control(t, q_t, v_t, e_int)
            return [v_t, (-f_f + u + fe) / (p["m_t"] + p["m_b"]), z_dot, q_t - r]
        q_t, q_b, v_t, v_b, z, e_int = x
        z_dot, f_f = self.friction(v_b, z)
        f_fi = p["k_FI"] * (q_b - q_t) + p["c_FI"] * (v_b - v_t)
        u = self.control(t, q_t, v_t, e_int)
        return [v_t, v_b, (f_fi + u + fe) / p["m_t"], (-f_fi - f_f) / p["m_b"], z_dot, q_t - r]

    def outputs(self, t: float, x: Sequence[float]) -> dict:
        """The non-state outputs at one instant, named as the FMU names them."""
        p = self.params
        r, r_dot, _ = self.ref(t)
        if self.system == "alpha":
            q_t, v_t, z, e_int = x
            q_b, v_b = q_t, v_t
            f_fi = 0.0
            v = v_t
        else:
            q_t, q_b, v_t, v_b, z, e_int = x
            f_fi = p["k_FI"] * (q_b - q_t) + p["c_FI"] * (v_b - v_t)
            v = v_b
        return dict(
            r_ref=r,
            e=q_t - r,
            e_dot=v_t - r_dot,
            e_b=q_b - r,
            F_friction=self.friction(v, z)[1],
            F_FI=f_fi,
            F_control=self.control(t, q_t, v_t, e_int),
        )

    def x0(self) -> np.ndarray:
        """Default scenario: at rest at the origin, z = 0, integral 0 (NOTES, Conventions)."""
        return np.zeros(self.n)

    def integrate(self, t0, t1, x0, t_eval=None, rtol=1e-11, method="DOP853"):
        """solve_ivp from t0 to t1. atol = rtol * nominals (mirrors the FMU's and CVode's scaling)."""
        atol = rtol * nominals(self.system, self.params)
        sol = solve_ivp(
            self.rhs,
            (t0, t1),
            np.asarray(x0, dtype=float),
            method=method,
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
            dense_output=False,
        )
        if not sol.success:
            raise RuntimeError(sol.message)
        return sol


def simulate(stage: Stage, t_end: float, dt: float = 1e-3, x0=None, rtol=1e-11, method="DOP853"):
    """Run from 0 to t_end and sample every dt. Returns a dict name -> array (with 'time')."""
    n = int(round(t_end / dt))
    t = np.linspace(0.0, n * dt, n + 1)
    x0 = stage.x0() if x0 is None else x0
    sol = stage.integrate(0.0, t[-1], x0, t_eval=t, rtol=rtol, method=method)
    return to_result(stage, sol.t, sol.y.T)


def to_result(stage: Stage, t: np.ndarray, xs: np.ndarray) -> dict:
    res = {"time": np.asarray(t)}
    for i, name in enumerate(STATE_NAMES[stage.system]):
        res[name] = xs[:, i]
    outs = [stage.outputs(ti, xi) for ti, xi in zip(t, xs)]
    for name in OUTPUT_NAMES:
        res[name] = np.array([o[name] for o in outs])
    return res


def integrate_pieces(stage: Stage, grid: np.ndarray, before_piece, x0=None, rtol=1e-11,
                     method="DOP853"):
    """Integrate over each interval [grid[k], grid[k+1]] separately, calling
    `before_piece(k, t_k, x_k, stage)` first so it can change the stage (held inputs, gains).

    Restarting at every boundary keeps the solver from stepping across the discontinuities of
    sampled inputs. Returns the states at the grid points, shape (len(grid), n).
    """
    x = stage.x0() if x0 is None else np.asarray(x0, dtype=float)
    xs = [x]
    for k in range(len(grid) - 1):
        before_piece(k, grid[k], x, stage)
        sol = stage.integrate(grid[k], grid[k + 1], x, t_eval=None, rtol=rtol, method=method)
        x = sol.y[:, -1]
        xs.append(x)
    return np.array(xs)


def s_curve(distance: float, duration: float, t_start: float = 0.0):
    """A smooth point-to-point move (quintic, zero velocity and acceleration at both ends):
    r = D s(tau), s = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - t_start) / T clipped to [0, 1].
    Returns a function t -> (r, r_dot, r_ddot)."""

    def f(t: float) -> tuple:
        tau = (t - t_start) / duration
        if tau <= 0.0:
            return 0.0, 0.0, 0.0
        if tau >= 1.0:
            return distance, 0.0, 0.0
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2
        dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        return distance * s, distance * ds / duration, distance * dds / duration**2

    return f


def s_curve_jerk(distance: float, duration: float, t_start: float = 0.0):
    """Third derivative of `s_curve`, for first-order interpolation of r_ddot."""

    def f(t: float) -> float:
        tau = (t - t_start) / duration
        if tau <= 0.0 or tau >= 1.0:
            return 0.0
        return distance * 60.0 * (1.0 - 6.0 * tau + 6.0 * tau**2) / duration**3

    return f
