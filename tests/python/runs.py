"""Reference runs shared by several test modules, computed once per session."""

from functools import lru_cache

import numpy as np

import reference as ref

CASES = {"default": {}, "limit_cycle": dict(ref.LIMIT_CYCLE_GAINS)}
T_END = 2.0
DT = 1e-3


@lru_cache(maxsize=None)
def reference_run(system: str, case: str, rtol: float = 1e-11):
    return ref.simulate(ref.Stage(system, CASES[case]), T_END, dt=DT, rtol=rtol)


def scaled_error(system, res_a, res_b, names=None, window=None):
    """max over time of |a - b| / nominal for each state, as a dict."""
    p = ref.Stage(system).params
    nom = dict(zip(ref.STATE_NAMES[system], ref.nominals(system, p)))
    names = names or ref.STATE_NAMES[system]
    if window is None:
        sel = slice(None)
    else:
        t = np.asarray(res_a["time"])
        sel = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    return {n: float(np.max(np.abs(np.asarray(res_a[n])[sel] - np.asarray(res_b[n])[sel])) / nom[n])
            for n in names}
