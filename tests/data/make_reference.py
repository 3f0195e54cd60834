"""Reference solutions of the paper's closed loops (Systems alpha and beta) with SciPy.

Written from the paper's text (Modeling section: LuGre model, Eq. originalSS, Eq.
linearPIDStructure, Eq. fullController, Eq. standardParam/standardGain) and NOTES.md
(z' = v - a_z(v) z; the integral state is int(q_t - r) dt), not from the Rust code.

State order, absolute coordinates:
  alpha: [q_t, v_t, z, e_int]           (one body of mass m_t + m_b, v = v_t)
  beta:  [q_t, q_b, v_t, v_b, z, e_int] (friction on the bearing, v = v_b)
Reference r = v_r t; initial state: at rest at the origin, z = 0, e_int = 0.

Usage: python make_reference.py   (writes the CSV files next to this script)
Needs numpy and scipy (tested with numpy 2.3, scipy 1.16).
"""

import os

import numpy as np
from scipy.integrate import solve_ivp

DEFAULTS = dict(
    m_t=1.0, m_b=0.5, f_S=6.5, f_C=5.1, v_s=16.7e-3, sigma_0=2.2e6, sigma_1=237.0,
    sigma_2=14.2, k_FI=4e4, c_FI=2.0, k_p=2e4, k_i=1e6, k_d=200.0, v_r=10e-3,
)
LIMIT_CYCLE = dict(DEFAULTS, k_p=6.5e5, k_i=1e6, k_d=20.0)

T_END = 2.0
DT = 1e-3
RTOL = 1e-12


def lugre(p, v, z):
    """Bristle rate z' and friction force f_f of the LuGre model."""
    g = (p["f_C"] + (p["f_S"] - p["f_C"]) * np.exp(-(v / p["v_s"]) ** 2)) / p["sigma_0"]
    zdot = v - abs(v) / g * z
    f_f = p["sigma_0"] * z + p["sigma_1"] * zdot + p["sigma_2"] * v
    return zdot, f_f


def controller(p, t, q_t, v_t, e_int):
    """u = u_b + u_f with u_b = -k_i int(e) - k_p e - k_d e', u_f = (m_t + m_b) r''."""
    r, r_dot, r_ddot = p["v_r"] * t, p["v_r"], 0.0
    u_b = -p["k_i"] * e_int - p["k_p"] * (q_t - r) - p["k_d"] * (v_t - r_dot)
    return u_b + (p["m_t"] + p["m_b"]) * r_ddot, r


def alpha(p):
    m = p["m_t"] + p["m_b"]

    def f(t, x):
        q_t, v_t, z, e_int = x
        zdot, f_f = lugre(p, v_t, z)
        u, r = controller(p, t, q_t, v_t, e_int)
        return [v_t, (-f_f + u) / m, zdot, q_t - r]

    return f, np.array([1e-3, 1e-2, p["f_C"] / p["sigma_0"], 1e-3])


def beta(p):
    def f(t, x):
        q_t, q_b, v_t, v_b, z, e_int = x
        zdot, f_f = lugre(p, v_b, z)
        f_fi = p["k_FI"] * (q_b - q_t) + p["c_FI"] * (v_b - v_t)
        u, r = controller(p, t, q_t, v_t, e_int)
        return [v_t, v_b, (f_fi + u) / p["m_t"], (-f_fi - f_f) / p["m_b"], zdot, q_t - r]

    return f, np.array([1e-3, 1e-3, 1e-2, 1e-2, p["f_C"] / p["sigma_0"], 1e-3])


def solve(system, p, method):
    f, nominals = system(p)
    t_eval = np.arange(0, round(T_END / DT) + 1) * DT
    sol = solve_ivp(f, (0.0, T_END), np.zeros(len(nominals)), method=method, t_eval=t_eval,
                    rtol=RTOL, atol=RTOL * nominals)
    assert sol.success, sol.message
    return sol.t, sol.y


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    cases = [
        ("alpha_default", alpha, DEFAULTS, ["q_t", "v_t", "z", "e_int"]),
        ("beta_default", beta, DEFAULTS, ["q_t", "q_b", "v_t", "v_b", "z", "e_int"]),
        ("alpha_limit_cycle", alpha, LIMIT_CYCLE, ["q_t", "v_t", "z", "e_int"]),
        ("beta_limit_cycle", beta, LIMIT_CYCLE, ["q_t", "q_b", "v_t", "v_b", "z", "e_int"]),
    ]
    for name, system, p, names in cases:
        t, y = solve(system, p, "DOP853")
        # Independent check of the reference itself: a second method at a looser tolerance.
        _, y2 = solve(system, p, "Radau") if name.endswith("default") else (None, None)
        if y2 is not None:
            rng = y.max(axis=1) - y.min(axis=1)
            print(name, "DOP853 vs Radau, max |diff| / range:",
                  np.max(np.abs(y - y2).max(axis=1) / rng))
        path = os.path.join(here, f"scipy_{name}.csv")
        with open(path, "w") as out:
            out.write("# " + ", ".join(f"{k}={v}" for k, v in p.items()) + "\n")
            out.write("t," + ",".join(names) + "\n")
            for i, ti in enumerate(t):
                out.write(f"{ti:.3f}," + ",".join(f"{v:.12e}" for v in y[:, i]) + "\n")
        print("wrote", path, os.path.getsize(path), "bytes")


if __name__ == "__main__":
    main()
