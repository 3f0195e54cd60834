#!/usr/bin/env python3
"""Regenerates the figures of the paper's Results section into docs/figures/*.png.

Stability maps and root loci come from the Rust analysis (CSV files written by
``cargo run --release --example paper_maps``); time histories and phase portraits come from the
FMUs (target/fmu/*.fmu) run through FMPy. Usually started by scripts/figures.sh.

    python examples/paper_figures.py --maps target/paper_maps --fmu-dir target/fmu --out docs/figures
    python examples/paper_figures.py ... --only pd_region,root_locus
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "figures"))
from fmu_runs import FmuRunner  # noqa: E402

# Paper defaults (Eq. standardParam, standardGain), for axis scaling and labels only.
D = dict(m_t=1.0, m_b=0.5, f_S=6.5, f_C=5.1, v_s=0.0167, sigma_0=2.2e6, sigma_1=237.0,
         sigma_2=14.2, k_FI=4e4, c_FI=2.0, k_p=2e4, k_i=1e6, k_d=200.0, v_r=0.01)
SYS = {"alpha": "System α", "beta": "System β"}
GAIN_UNITS = {"k_p": "N/m", "k_i": "N/(m·s)", "k_d": "N·s/m"}
DPI = 130


def label(name: str) -> str:
    sym = {"k_p": "$k_p$", "k_i": "$k_i$", "k_d": "$k_d$"}.get(name, name)
    return f"{sym} [{GAIN_UNITS[name]}]" if name in GAIN_UNITS else sym


# ---------------------------------------------------------------------------------------------
# CSV maps from examples/paper_maps.rs
# ---------------------------------------------------------------------------------------------

def read_family(path: str):
    """{(family_value, system): (a_values, b_values, Z[a, b])} and the column names."""
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        rows = defaultdict(list)
        for row in r:
            rows[(float(row[0]), row[1])].append((float(row[2]), float(row[3]), float(row[4])))
    out = {}
    for key, vals in rows.items():
        arr = np.array(vals)
        a = np.unique(arr[:, 0])
        b = np.unique(arr[:, 1])
        z = arr[:, 2].reshape(len(a), len(b))
        out[key] = (a, b, z)
    return out, head


def read_sweep(path: str):
    """Native sweep CSV `<a>,<b>,amplitude,lambda_max` as grids."""
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        arr = np.array([[float(x) for x in row] for row in r])
    a = np.unique(arr[:, 0])
    b = np.unique(arr[:, 1])
    amp = arr[:, 2].reshape(len(a), len(b))
    lam = arr[:, 3].reshape(len(a), len(b))
    return head, a, b, amp, lam


def stable_fill(ax, a, b, z, color="#9ecae1"):
    """Shade lambda_max < 0 and draw the boundary lambda_max = 0 in red."""
    zm = np.ma.masked_invalid(z.T)
    ax.contourf(a, b, (zm < 0).astype(float), levels=[0.5, 1.5], colors=[color])
    ax.contour(a, b, zm, levels=[0.0], colors="red", linewidths=1.6)


def plain_ticks(ax):
    """Log axes over about a decade or two: ticks at 1-2-5 as plain numbers."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        ticks = [m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 5) if lim[0] <= m * 10.0 ** e <= lim[1]]
        axis.set_major_locator(FixedLocator(ticks))
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())


def log_axes(ax, xname, yname):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(label(xname))
    ax.set_ylabel(label(yname))


def fig_pd_region(maps, out):
    m, _ = read_family(os.path.join(maps, "pd_region.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, sysname in zip(axes, ["alpha", "beta"]):
        a, b, z = m[(D["v_r"], sysname)]
        stable_fill(ax, a, b, z)
        log_axes(ax, "k_p", "k_d")
        ax.set_title(f"{SYS[sysname]}: stable PD gains ($k_i$ = 0, $v_r$ = 10 mm/s)")
        ax.text(0.03, 0.95, "shaded: stable, red: $\\lambda_{max}$ = 0", transform=ax.transAxes,
                va="top", fontsize=8)
    # Eq. (extremeSigma): alpha's k_d bound for sigma_0 -> infinity. Derived from Eq. (routhParam),
    # the Stribeck term carries a factor 2 that the printed equation drops (rho_f sigma_0 g =
    # 2 (f_S - f_C) exp(-(v/v_s)^2)); both bounds are drawn, the eigenvalue boundary follows the
    # derived one.
    v = D["v_r"]
    stribeck = v * (D["f_S"] - D["f_C"]) * math.exp(-(v / D["v_s"]) ** 2) / D["v_s"] ** 2
    kd_derived = 2.0 * stribeck - D["sigma_2"]
    kd_printed = stribeck - D["sigma_2"]
    axes[0].axhline(kd_derived, color="k", ls="--", lw=1)
    axes[0].text(2e2, kd_derived * 0.62, f"Eq. (extremeSigma), derived: $k_d$ = {kd_derived:.1f} N·s/m",
                 fontsize=8)
    axes[0].axhline(kd_printed, color="0.5", ls=":", lw=1)
    axes[0].text(2e2, kd_printed * 0.62, f"as printed: $k_d$ = {kd_printed:.1f} N·s/m", fontsize=8,
                 color="0.4")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pd_region.png"), dpi=DPI)
    plt.close(fig)


def fig_family(maps, out, csvname, pngname, family_label, fmt, red, black=None, systems=("alpha", "beta"),
               xname="k_p", yname="k_d", title="", xscale=1.0, yscale=1.0, xlab=None, ylab=None):
    """Boundaries lambda_max = 0 of one map per family value, red for the default."""
    m, head = read_family(os.path.join(maps, csvname))
    fams = sorted({k[0] for k in m})
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, len(systems), figsize=(5.2 * len(systems), 4.4), squeeze=False)
    for ax, sysname in zip(axes[0], systems):
        handles = []
        for i, fv in enumerate(fams):
            if (fv, sysname) not in m:
                continue
            a, b, z = m[(fv, sysname)]
            zm = np.ma.masked_invalid(z.T)
            if np.isclose(fv, red, rtol=1e-6, atol=0):
                col, lw = "red", 2.2
            elif black is not None and np.isclose(fv, black, rtol=1e-6, atol=0):
                col, lw = "black", 2.2
            else:
                col, lw = cmap(i / max(1, len(fams) - 1)), 1.2
            lab = fmt(fv)
            if np.nanmin(zm) < 0 < np.nanmax(zm):
                ax.contour(a * xscale, b * yscale, zm, levels=[0.0], colors=[col], linewidths=lw,
                           zorder=2 if lw > 2 else 3)
            else:
                lab += " (all stable)" if np.nanmax(zm) < 0 else " (no stable gains)"
            handles.append(plt.Line2D([], [], color=col, lw=lw, label=lab))
            if np.isclose(fv, red, rtol=1e-6, atol=0):
                ax.contourf(a * xscale, b * yscale, (zm < 0).astype(float), levels=[0.5, 1.5],
                            colors=["#fde0dd"])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlab or label(xname))
        ax.set_ylabel(ylab or label(yname))
        ax.set_title(f"{SYS[sysname]}{title}", fontsize=10)
        ax.legend(handles=handles, title=family_label, fontsize=7, title_fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(out, pngname), dpi=DPI)
    plt.close(fig)


def fig_pid_comparison(maps, out):
    """Yellow: stable at v_r = 10 mm/s and decoupled; orange: only decoupled; blue: neither."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for col, (csvname, yname) in enumerate([("pid_ki_kp.csv", "k_p"), ("pid_ki_kd.csv", "k_d")]):
        m, _ = read_family(os.path.join(maps, csvname))
        fams = sorted({k[0] for k in m})
        v10, vfar = fams[0], fams[-1]
        for row, sysname in enumerate(["alpha", "beta"]):
            ax = axes[row, col]
            a, b, z10 = m[(v10, sysname)]
            _, _, zfar = m[(vfar, sysname)]
            s10 = z10 < 0
            sfar = zfar < 0
            cat = np.full(z10.shape, np.nan)
            cat[s10 & sfar] = 0
            cat[~s10 & sfar] = 1
            cat[~s10 & ~sfar] = 2
            cat[s10 & ~sfar] = 3
            cmap = ListedColormap(["#ffe44d", "#ff9933", "#4a78c2", "#999999"])
            ax.pcolormesh(a, b, cat.T, cmap=cmap, vmin=-0.5, vmax=3.5, shading="nearest")
            if sysname == "alpha":
                # Decoupled criterion k_p (k_d + sigma_2) > k_i m_alpha.
                ma = D["m_t"] + D["m_b"]
                if yname == "k_p":
                    ax.plot(a, a * ma / (D["k_d"] + D["sigma_2"]), "k--", lw=1.2,
                            label="$k_p(k_d+\\sigma_2) = k_i m_\\alpha$")
                else:
                    ax.plot(a, a * ma / D["k_p"] - D["sigma_2"], "k--", lw=1.2,
                            label="$k_p(k_d+\\sigma_2) = k_i m_\\alpha$")
                ax.legend(fontsize=7, loc="upper left")
            ax.set_xlim(a[0], a[-1])
            ax.set_ylim(b[0], b[-1])
            log_axes(ax, "k_i", yname)
            other = "k_d = 200 N·s/m" if yname == "k_p" else "k_p = 2e4 N/m"
            ax.set_title(f"{SYS[sysname]} ({other})", fontsize=10)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in ["#ffe44d", "#ff9933", "#4a78c2", "#999999"]]
    fig.legend(handles, ["stable at 10 mm/s and for $|v_r| \\gg v_s$", "unstable at 10 mm/s, stable for $|v_r| \\gg v_s$",
                         "unstable in both", "stable at 10 mm/s only"], loc="lower center", ncol=2, fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(os.path.join(out, "pid_comparison.png"), dpi=DPI)
    plt.close(fig)


def a_z(v):
    g = (D["f_C"] + (D["f_S"] - D["f_C"]) * math.exp(-(v / D["v_s"]) ** 2)) / D["sigma_0"]
    return abs(v) / g


def locus_branches(rows, sysname, path):
    """Eigenvalues / omega_n along one path without lambda_z, ordered into continuous branches."""
    from scipy.optimize import linear_sum_assignment

    pts = defaultdict(list)
    stable, wn_of = {}, {}
    for row in rows:
        if row["system"] != sysname or row["path"] != path:
            continue
        key = float(row[path])
        pts[key].append(complex(float(row["re"]), float(row["im"])))
        stable[key] = row["stable"] == "1"
        wn_of[key] = float(row["omega_n"])
    keys = sorted(pts)
    lz = -a_z(D["v_r"])
    branches, stab = [], []
    for kk in keys:
        evs = pts[kk]
        # Leave out lambda_z: the real eigenvalue nearest -a_z(v_r) (the bristle mode).
        iz = min(range(len(evs)), key=lambda i: abs(evs[i] - lz) + 1e12 * (abs(evs[i].imag) > 1e-9))
        evs = [e / wn_of[kk] for i, e in enumerate(evs) if i != iz]
        if branches:
            cost = np.abs(np.subtract.outer(np.array(branches[-1]), np.array(evs)))
            _, perm = linear_sum_assignment(cost)
            evs = [evs[j] for j in perm]
        branches.append(evs)
        stab.append(stable[kk])
    return np.array(keys), np.array(branches), np.array(stab)


def fig_root_locus(maps, out):
    with open(os.path.join(maps, "root_locus.csv")) as f:
        rows = list(csv.DictReader(f))
    colors = plt.get_cmap("tab10")
    for sysname in ["alpha", "beta"]:
        fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
        for col, (path, desc) in enumerate([
            ("k_p", "$k_p$ = 1e3 → 1e7 N/m ($k_d$ = 200 N·s/m)"),
            ("k_d", "$k_d$ = 1 → 1e4 N·s/m ($k_p$ = 2e4 N/m)"),
        ]):
            keys, br, stab = locus_branches(rows, sysname, path)
            for zoom, ax in zip([False, True], axes[:, col]):
                for j in range(br.shape[1]):
                    c = colors(j)
                    x, y = br[:, j].real, br[:, j].imag
                    ax.plot(np.where(~stab, x, np.nan), y, ":", color=c, lw=1.6)
                    ax.plot(np.where(stab, x, np.nan), y, "-", color=c, lw=1.6)
                    ax.plot(x[0], y[0], "x", color=c, ms=8)
                    ax.plot(x[-1], y[-1], "+", color=c, ms=10, mew=2)
                ax.axvline(0, color="k", lw=0.8)
                ax.set_xlabel("Re($\\lambda$)/$\\omega_n$ [-]")
                ax.set_ylabel("Im($\\lambda$)/$\\omega_n$ [-]")
                if zoom:
                    ax.set_xlim(-0.3, 0.3)
                    ax.set_ylim(-2.0, 2.0)
                    ax.text(0.02, 0.96, "zoom near the imaginary axis (black line: Im.)",
                            transform=ax.transAxes, va="top", fontsize=8)
                else:
                    ax.set_title(f"{SYS[sysname]}: locus over {desc}", fontsize=10)
            # Where the verdict changes along the path.
            flips = [f"{keys[i + 1]:.3g}" for i in range(len(stab) - 1) if stab[i] != stab[i + 1]]
            axes[0, col].text(0.02, 0.03, "stability changes at " + (", ".join(flips) if flips else "none"),
                              transform=axes[0, col].transAxes, fontsize=8)
        fig.suptitle(f"{SYS[sysname]}: non-dimensional root locus ($\\lambda/\\omega_n$, $\\lambda_z$ left out; "
                     "$k_i$ = 1e6 N/(m·s), $v_r$ = 10 mm/s); x start, + end, dotted: unstable, solid: stable",
                     fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, f"root_locus_{sysname}.png"), dpi=DPI)
        plt.close(fig)


def fig_design_maps(maps, out):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.3))
    for ax, (csvname, xs, ys, xl, yl) in zip(axes, [
        ("design_kc.csv", D["k_FI"], D["c_FI"], "$\\mu_k = k_{FI}/k_{FI,0}$ [-]", "$\\mu_c = c_{FI}/c_{FI,0}$ [-]"),
        ("design_mass.csv", D["m_t"], D["m_b"], "$\\mu_t = m_t/m_{t,0}$ [-]", "$\\mu_b = m_b/m_{b,0}$ [-]"),
    ]):
        m, _ = read_family(os.path.join(maps, csvname))
        (a, b, z), = m.values()
        a, b = a / xs, b / ys
        im = ax.pcolormesh(a, b, np.clip(z.T, -50, 50), cmap="RdBu_r", vmin=-50, vmax=50, shading="nearest")
        ax.contour(a, b, np.ma.masked_invalid(z.T), levels=[0.0], colors="red", linewidths=1.8)
        ax.plot(1, 1, "k*", ms=10, label="defaults")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.legend(fontsize=8, loc="lower right")
        plain_ticks(ax)
        fig.colorbar(im, ax=ax, label="$\\lambda_{max}$ [1/s] (clipped at ±50)")
    axes[0].set_title("System β: $k_{FI}$-$c_{FI}$ design map (default gains)", fontsize=10)
    axes[1].set_title("System β: $m_t$-$m_b$ design map (default gains)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "design_maps.png"), dpi=DPI)
    plt.close(fig)


def fig_mass_evolution(maps, out):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    cmap = plt.get_cmap("viridis")
    for ax, (csvname, fam, red, fmt) in zip(axes, [
        ("mass_ki.csv", "$k_i$ [N/(m·s)]", D["k_i"], lambda v: f"{v:.0e}"),
        ("mass_mu_c.csv", "$\\mu_c$ [-]", 1.0, lambda v: f"{v:g}"),
    ]):
        m, _ = read_family(os.path.join(maps, csvname))
        fams = sorted(k[0] for k in m)
        handles = []
        for i, fv in enumerate(fams):
            a, b, z = m[(fv, "beta")]
            a, b = a / D["m_t"], b / D["m_b"]
            zm = np.ma.masked_invalid(z.T)
            is_red = np.isclose(fv, red)
            col = "red" if is_red else cmap(i / max(1, len(fams) - 1))
            if is_red:
                ax.contourf(a, b, (zm < 0).astype(float), levels=[0.5, 1.5], colors=["#fde0dd"])
            lab = fmt(fv)
            if np.nanmin(zm) < 0 < np.nanmax(zm):
                ax.contour(a, b, zm, levels=[0.0], colors=[col], linewidths=2.2 if is_red else 1.2,
                           zorder=2 if is_red else 3)
            else:
                lab += " (all stable)" if np.nanmax(zm) < 0 else " (none stable)"
            handles.append(plt.Line2D([], [], color=col, label=lab))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("$\\mu_t = m_t/m_{t,0}$ [-]")
        ax.set_ylabel("$\\mu_b = m_b/m_{b,0}$ [-]")
        plain_ticks(ax)
        ax.legend(handles=handles, title=fam, fontsize=7, title_fontsize=8, loc="upper right")
    axes[0].set_title("System β: stable $\\mu_t$-$\\mu_b$ region vs $k_i$ (shaded: default)", fontsize=10)
    axes[1].set_title("System β: stable $\\mu_t$-$\\mu_b$ region vs $\\mu_c$ (shaded: default)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "mass_evolution.png"), dpi=DPI)
    plt.close(fig)


def fig_numerical_validation(maps, out, amp_threshold):
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    for row, name in enumerate(["numval_ki_kp.csv", "numval_ki_kd.csv"]):
        head, a, b, amp, lam = read_sweep(os.path.join(maps, name))
        yname = head[1]
        ax = axes[row, 0]
        im = ax.pcolormesh(a, b, np.clip(lam.T, -100, 100), cmap="RdBu_r", vmin=-100, vmax=100, shading="nearest")
        ax.contour(a, b, np.ma.masked_invalid(lam.T), levels=[0.0], colors="red", linewidths=1.8)
        fig.colorbar(im, ax=ax, label="$\\lambda_{max}$ [1/s] (clipped at ±100)")
        log_axes(ax, "k_i", yname)
        ax.set_title("analytic: $\\lambda_{max}$ of $A_{\\beta,i}$, red: boundary", fontsize=10)
        ax = axes[row, 1]
        a_um = np.where(np.isfinite(amp), amp, np.nan) * 1e6
        shown = np.clip(a_um, 1e-6, 1e3)
        im = ax.pcolormesh(a, b, shown.T, norm=LogNorm(1e-6, 1e3), cmap="magma", shading="nearest")
        fig.colorbar(im, ax=ax, label="steady-state peak-to-peak of e [µm]")
        ax.contour(a, b, np.ma.masked_invalid(lam.T), levels=[0.0], colors="red", linewidths=1.8)
        conv = np.where(np.isnan(amp), np.nan, (amp < amp_threshold).astype(float))
        ax.contour(a, b, conv.T, levels=[0.5], colors="cyan", linewidths=1.4, linestyles="--")
        log_axes(ax, "k_i", yname)
        ax.set_title(f"simulated; cyan dashed: encloses amplitude < {amp_threshold * 1e9:g} nm; "
                     "white: diverged (|e| > 1 m)", fontsize=9)
    fig.suptitle("Numerical validation, System β ($k_d$ = 200 N·s/m top, $k_p$ = 2e4 N/m bottom; other values default)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "numerical_validation.png"), dpi=DPI)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# Time-domain figures through the FMUs
# ---------------------------------------------------------------------------------------------

def omega_n(system: str, p: dict) -> float:
    m = (p.get("m_t", D["m_t"]) + p.get("m_b", D["m_b"])) if system == "alpha" else p.get("m_t", D["m_t"])
    return math.sqrt(p.get("k_p", D["k_p"]) / m)


GAIN_CASES = [
    ("(1) default gains", {}, "green", "-"),
    ("(2) $k_i$ = 4.5e6 N/(m·s)", {"k_i": 4.5e6}, "red", ":"),
    ("(3) $k_i$ = 1e5 N/(m·s), $k_d$ = 20 N·s/m", {"k_i": 1e5, "k_d": 20.0}, "blue", "-."),
    ("(4) $k_d$ = 1e3 N·s/m", {"k_d": 1e3}, "black", "--"),
]
MU_KC_CASES = [
    ("(1) $\\mu_k$ = 0.1", {"k_FI": 0.1 * D["k_FI"]}, "green", "-"),
    ("(2) $\\mu_k$ = 10", {"k_FI": 10 * D["k_FI"]}, "red", ":"),
    ("(3) $\\mu_k$ = 0.1, $\\mu_c$ = 100", {"k_FI": 0.1 * D["k_FI"], "c_FI": 100 * D["c_FI"]}, "blue", "-."),
    ("(4) $\\mu_k$ = 3, $\\mu_c$ = 0.25", {"k_FI": 3 * D["k_FI"], "c_FI": 0.25 * D["c_FI"]}, "black", "--"),
]
MU_TB_CASES = [
    ("(1) $\\mu_b$ = 2", {"m_b": 2 * D["m_b"]}, "green", "-"),
    ("(2) $\\mu_t$ = 2", {"m_t": 2 * D["m_t"]}, "red", ":"),
    ("(3) $\\mu_b$ = 0.5", {"m_b": 0.5 * D["m_b"]}, "blue", "-."),
    ("(4) $\\mu_t$ = 0.5", {"m_t": 0.5 * D["m_t"]}, "black", "--"),
]
T_N_END = 300.0  # non-dimensional time span of the velocity-error figures


class Fmus:
    def __init__(self, fmu_dir):
        self.dir = fmu_dir
        self.runners = {}

    def get(self, system):
        if system not in self.runners:
            name = "MotionStageAlpha.fmu" if system == "alpha" else "MotionStageBeta.fmu"
            self.runners[system] = FmuRunner(os.path.join(self.dir, name), instance_name=system)
        return self.runners[system]

    def run(self, system, params, t_end, dt=1e-4, **kw):
        return self.get(system).run(params, t_end, dt, **kw)

    def close(self):
        for r in self.runners.values():
            r.close()


def plot_velocity_cases(ax, fmus, system, cases, signal, ylim, t_n_end=T_N_END, log_ax=None):
    """Velocity error [mm/s] over t_n; on `log_ax` also |error| on a log scale, where a slowly
    growing small oscillation and a decaying one are told apart."""
    for name, p, c, ls in cases:
        wn = omega_n(system, p)
        t_end = t_n_end / wn
        run = fmus.run(system, p, t_end, divergence_limit=10.0)
        y = run["e_dot"] if signal == "e_dot" else run["v_b"] - D["v_r"]
        lab = name + ("" if run.ok else " (diverged)")
        ax.plot(run.t * wn, y * 1e3, color=c, ls=ls, lw=1.1, label=lab)
        if log_ax is not None:
            log_ax.semilogy(run.t * wn, np.maximum(np.abs(y) * 1e3, 1e-9), color=c, ls=ls, lw=0.9, label=lab)
    ax.set_ylim(*ylim)
    ax.set_xlim(0, t_n_end)
    ax.set_xlabel("$t_n = \\omega_n t$ [-]")
    if log_ax is not None:
        log_ax.set_xlim(0, t_n_end)
        log_ax.set_ylim(1e-7, 1e2)
        log_ax.set_xlabel("$t_n = \\omega_n t$ [-]")


def fig_velocity_gains(fmus, out):
    fig, axes = plt.subplots(3, 1, figsize=(9, 10))
    plot_velocity_cases(axes[0], fmus, "alpha", GAIN_CASES, "e_dot", (-40, 40))
    axes[0].set_ylabel("$\\dot\\epsilon$ [mm/s]")
    axes[0].set_title("System α: velocity error $\\dot\\epsilon = \\dot q_t - v_r$", fontsize=10)
    plot_velocity_cases(axes[1], fmus, "beta", GAIN_CASES, "e_dot", (-40, 40))
    axes[1].set_ylabel("$\\dot\\epsilon$ [mm/s]")
    axes[1].set_title("System β: table velocity error $\\dot\\epsilon = \\dot q_t - v_r$", fontsize=10)
    plot_velocity_cases(axes[2], fmus, "beta", GAIN_CASES, "e_b_dot", (-40, 40))
    axes[2].set_ylabel("$\\dot\\epsilon_b$ [mm/s]")
    axes[2].set_title("System β: bearing velocity error $\\dot\\epsilon_b = \\dot q_b - v_r$", fontsize=10)
    for ax in axes:
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle("Velocity errors for the gain cases ($v_r$ = 10 mm/s), FMUs via FMPy", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "velocity_error_gains.png"), dpi=DPI)
    plt.close(fig)


def fig_velocity_scaling(fmus, out):
    fig, axes = plt.subplots(2, 2, figsize=(14, 7.5))
    plot_velocity_cases(axes[0, 0], fmus, "beta", MU_KC_CASES, "e_dot", (-40, 40), log_ax=axes[0, 1])
    axes[0, 0].set_title("System β, isolator scaling $\\mu_k$, $\\mu_c$", fontsize=10)
    plot_velocity_cases(axes[1, 0], fmus, "beta", MU_TB_CASES, "e_dot", (-40, 40), log_ax=axes[1, 1])
    axes[1, 0].set_title("System β, mass scaling $\\mu_t$, $\\mu_b$ ($\\omega_n$ uses each case's $m_t$)",
                         fontsize=10)
    for ax in axes[:, 0]:
        ax.set_ylabel("$\\dot\\epsilon$ [mm/s]")
    for ax in axes[:, 1]:
        ax.set_ylabel("$|\\dot\\epsilon|$ [mm/s], log scale")
        ax.set_title("the same, log scale: decaying cases fall to the floor", fontsize=10)
    for ax in axes.flat:
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle("Velocity errors for the scaling cases ($v_r$ = 10 mm/s, default gains), FMUs via FMPy", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "velocity_error_scaling.png"), dpi=DPI)
    plt.close(fig)


LC = {"k_p": 6.5e5, "k_i": 1e6, "k_d": 20.0}


def fig_phase_portraits(fmus, out, t_end=3.0):
    cases = [
        ("(1) System α, limit cycle", "alpha", LC, "e"),
        ("(2) System β, limit cycle", "beta", LC, "e"),
        ("(3) System β, chaotic-looking: $k_i$ = 8e6", "beta", {"k_i": 8e6}, "e"),
        ("(4) System β, bearing $\\epsilon_b$: $k_i$ = 1e7", "beta", {"k_i": 1e7}, "e_b"),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5))
    for ax, (title, system, p, sig) in zip(axes.flat, cases):
        run = fmus.run(system, p, t_end, dt=5e-5)
        x = run["e"] if sig == "e" else run["e_b"]
        v = run["e_dot"] if sig == "e" else run["v_b"] - D["v_r"]
        tail = run.t >= t_end - 0.5
        ax.plot(x * 1e6, v * 1e3, color="0.7", lw=0.5, label="transient")
        ax.plot(x[tail] * 1e6, v[tail] * 1e3, color="red", lw=1.2, label="last 0.5 s")
        sub = "b" if sig == "e_b" else ""
        ax.set_xlabel(f"$\\epsilon_{{{sub}}}$ [µm]" if sub else "$\\epsilon$ [µm]")
        ax.set_ylabel(f"$\\dot\\epsilon_{{{sub}}}$ [mm/s]" if sub else "$\\dot\\epsilon$ [mm/s]")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Phase portraits (FMUs via FMPy); (1),(2): $k_p$ = 6.5e5 N/m, $k_i$ = 1e6 N/(m·s), "
                 "$k_d$ = 20 N·s/m; (3),(4): default $k_p$, $k_d$", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "phase_portraits.png"), dpi=DPI)
    plt.close(fig)


def fig_limit_cycle_comparison(fmus, out, t_end=2.0, span=0.1):
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for system, style, c in [("alpha", ":", "blue"), ("beta", "-", "red")]:
        run = fmus.run(system, LC, t_end, dt=2e-5, t_record=t_end - span)
        axes[0].plot((run.t - run.t[0]) * 1e3, run["e"] * 1e6, ls=style, color=c, lw=1.4, label=SYS[system])
        axes[1].plot((run.t - run.t[0]) * 1e3, run["e_dot"] * 1e3, ls=style, color=c, lw=1.4, label=SYS[system])
    axes[0].set_ylabel("$\\epsilon$ [µm]")
    axes[1].set_ylabel("$\\dot\\epsilon$ [mm/s]")
    axes[1].set_xlabel(f"t − {t_end - span:g} s [ms]")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title("Limit cycles at $k_p$ = 6.5e5 N/m, $k_i$ = 1e6 N/(m·s), $k_d$ = 20 N·s/m (FMUs via FMPy)",
                      fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "limit_cycle_comparison.png"), dpi=DPI)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--maps", default="target/paper_maps", help="CSV directory written by paper_maps")
    ap.add_argument("--fmu-dir", default="target/fmu")
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--only", default="", help="comma-separated figure names")
    ap.add_argument("--amp-threshold", type=float, default=1e-8,
                    help="peak-to-peak [m] below which a simulated cell counts as converged")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    m = args.maps
    vs2 = D["v_s"] / math.sqrt(2)
    figures = {
        "numerical_validation": lambda f: fig_numerical_validation(m, args.out, args.amp_threshold),
        "pd_region": lambda f: fig_pd_region(m, args.out),
        "pd_region_vr": lambda f: fig_family(
            m, args.out, "pd_region_vr.csv", "pd_region_vr.png", "$v_r$ [mm/s]", lambda v: f"{v * 1e3:.3g}",
            red=D["v_r"], black=vs2, title=": stable PD region ($k_i$ = 0) vs $v_r$ (red 10 mm/s, black $v_s/\\sqrt{2}$)"),
        "pid_comparison": lambda f: fig_pid_comparison(m, args.out),
        "pid_region_ki": lambda f: fig_family(
            m, args.out, "pid_region_ki.csv", "pid_region_ki.png", "$k_i$ [N/(m·s)]", lambda v: f"{v:.0e}",
            red=D["k_i"], title=": stable $k_p$-$k_d$ region vs $k_i$ (red: default)"),
        "root_locus": lambda f: fig_root_locus(m, args.out),
        "fi_mu_k": lambda f: fig_family(
            m, args.out, "fi_mu_k.csv", "fi_mu_k.png", "$\\mu_k$ [-]", lambda v: f"{v:g}", red=1.0,
            systems=("beta",), title=": stable $k_p$-$k_d$ region vs $\\mu_k$ ($k_{FI} = \\mu_k$ 4e4 N/m)"),
        "fi_mu_c": lambda f: fig_family(
            m, args.out, "fi_mu_c.csv", "fi_mu_c.png", "$\\mu_c$ [-]", lambda v: f"{v:g}", red=1.0,
            systems=("beta",), title=": stable $k_p$-$k_d$ region vs $\\mu_c$ ($c_{FI} = \\mu_c$ 2 N·s/m)"),
        "design_maps": lambda f: fig_design_maps(m, args.out),
        "mass_evolution": lambda f: fig_mass_evolution(m, args.out),
        "velocity_error_gains": lambda f: fig_velocity_gains(f, args.out),
        "velocity_error_scaling": lambda f: fig_velocity_scaling(f, args.out),
        "phase_portraits": lambda f: fig_phase_portraits(f, args.out),
        "limit_cycle_comparison": lambda f: fig_limit_cycle_comparison(f, args.out),
    }
    only = [s for s in args.only.split(",") if s]
    unknown = [s for s in only if s not in figures]
    if unknown:
        ap.error(f"unknown figure(s) {unknown}; known: {', '.join(figures)}")
    fmus = Fmus(args.fmu_dir)
    try:
        for name, fn in figures.items():
            if only and name not in only:
                continue
            t0 = time.time()
            fn(fmus)
            print(f"paper_figures: {name}.png ({time.time() - t0:.1f} s)", flush=True)
    finally:
        fmus.close()


if __name__ == "__main__":
    main()
