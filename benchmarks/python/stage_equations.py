"""Systems alpha and beta written from the paper, for SciPy (independent of the Rust code).

State equations: Eq. (originalSS) with the LuGre model of the Modeling section, the PID of
Eq. (linearPIDStructure) and the feedforward of Eq. (fullController), with the fixes of
NOTES.md: z' = v - a_z(v) z, e_int = integral of (q_t - r) (so epsilon_i = k_i e_int), the
feedforward uses m_alpha = m_t + m_b for both systems. Reference: r = v_r t (so r'' = 0).

alpha: x = [q_t, v_t, z, e_int], one body of mass m_alpha, friction at v = v_t.
beta:  x = [q_t, q_b, v_t, v_b, z, e_int], f_FI = k_FI (q_b - q_t) + c_FI (v_b - v_t),
       friction on the bearing at v = v_b, actuator on the table.
"""

import math

import numpy as np

DEFAULTS = {
    "m_t": 1.0,
    "m_b": 0.5,
    "f_S": 6.5,
    "f_C": 5.1,
    "v_s": 0.0167,
    "sigma_0": 2.2e6,
    "sigma_1": 237.0,
    "sigma_2": 14.2,
    "k_FI": 4e4,
    "c_FI": 2.0,
    "k_p": 2e4,
    "k_i": 1e6,
    "k_d": 200.0,
    "v_r": 0.01,
}

STATE_NAMES = {
    "alpha": ["q_t", "v_t", "z", "e_int"],
    "beta": ["q_t", "q_b", "v_t", "v_b", "z", "e_int"],
}


def params(overrides):
    p = dict(DEFAULTS)
    p.update(overrides)
    return p


def nominals(system, p):
    """Typical magnitudes: 1 mm, 10 mm/s, f_C/sigma_0 for z, 1 mm s (atol = rtol * nominal)."""
    zn = p["f_C"] / p["sigma_0"]
    if system == "alpha":
        return np.array([1e-3, 1e-2, zn, 1e-3])
    return np.array([1e-3, 1e-3, 1e-2, 1e-2, zn, 1e-3])


def _sgn(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


def _lugre(p):
    f_s, f_c, v_s = p["f_S"], p["f_C"], p["v_s"]
    s0, s1, s2 = p["sigma_0"], p["sigma_1"], p["sigma_2"]

    def friction(v, z):
        """(z', f_f, dz'/dv, dz'/dz, df/dv, df/dz) at (v, z)."""
        e = math.exp(-((v / v_s) ** 2))
        g = (f_c + (f_s - f_c) * e) / s0
        dg = (f_s - f_c) / s0 * e * (-2.0 * v / (v_s * v_s))
        a = abs(v) / g
        da = _sgn(v) / g - abs(v) * dg / (g * g)
        zd = v - a * z
        f = s0 * z + s1 * zd + s2 * v
        dzd_dv = 1.0 - z * da
        return zd, f, dzd_dv, -a, s1 * dzd_dv + s2, s0 - s1 * a

    return friction


def make(system, p):
    """(rhs(t, x), jac(t, x)) for SciPy's solve_ivp."""
    fr = _lugre(p)
    m_t, m_b = p["m_t"], p["m_b"]
    m_a = m_t + m_b
    k_p, k_i, k_d, v_r = p["k_p"], p["k_i"], p["k_d"], p["v_r"]
    k, c = p["k_FI"], p["c_FI"]

    if system == "alpha":

        def rhs(t, x):
            q, v, z, ei = x.tolist()
            r = v_r * t
            zd, f, *_ = fr(v, z)
            u = -k_i * ei - k_p * (q - r) - k_d * (v - v_r)
            return np.array([v, (-f + u) / m_a, zd, q - r])

        def jac(t, x):
            q, v, z, ei = x.tolist()
            _, _, dzv, dzz, dfv, dfz = fr(v, z)
            return np.array(
                [
                    [0.0, 1.0, 0.0, 0.0],
                    [-k_p / m_a, (-k_d - dfv) / m_a, -dfz / m_a, -k_i / m_a],
                    [0.0, dzv, dzz, 0.0],
                    [1.0, 0.0, 0.0, 0.0],
                ]
            )

        return rhs, jac

    def rhs(t, x):
        qt, qb, vt, vb, z, ei = x.tolist()
        r = v_r * t
        zd, f, *_ = fr(vb, z)
        f_fi = k * (qb - qt) + c * (vb - vt)
        u = -k_i * ei - k_p * (qt - r) - k_d * (vt - v_r)
        return np.array([vt, vb, (f_fi + u) / m_t, (-f_fi - f) / m_b, zd, qt - r])

    def jac(t, x):
        qt, qb, vt, vb, z, ei = x.tolist()
        _, _, dzv, dzz, dfv, dfz = fr(vb, z)
        return np.array(
            [
                [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                [(-k_p - k) / m_t, k / m_t, (-k_d - c) / m_t, c / m_t, 0.0, -k_i / m_t],
                [k / m_b, -k / m_b, c / m_b, (-c - dfv) / m_b, -dfz / m_b, 0.0],
                [0.0, 0.0, 0.0, dzv, dzz, 0.0],
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ]
        )

    return rhs, jac


def x0(system):
    """At rest at the origin, z = 0, integral 0 (Result1 section)."""
    return np.zeros(4 if system == "alpha" else 6)
