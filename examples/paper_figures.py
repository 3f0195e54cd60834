#!/usr/bin/env python3
"""Regenerates the figures of the paper's Results section into docs/figures/*.png.

Stability maps and root loci come from the Rust analysis (CSV files written by
``cargo run --release -p study --example paper_maps``); time histories and phase portraits come from the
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
from matplotlib.collections import LineCollection  # noqa: E402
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
# CSV maps from study/examples/paper_maps.rs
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
        ticks = [m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 5)
                 if lim[0] * (1 - 1e-9) <= m * 10.0 ** e <= lim[1] * (1 + 1e-9)]
        axis.set_major_locator(FixedLocator(ticks))
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())


def log_axes(ax, xname, yname):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(label(xname))
    ax.set_ylabel(label(yname))


def fig_pd_region(maps, out, numbers):
    m, _ = read_family(os.path.join(maps, "pd_region.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, sysname in zip(axes, ["alpha", "beta"]):
        a, b, z = m[(D["v_r"], sysname)]
        stable_fill(ax, a, b, z)
        log_axes(ax, "k_p", "k_d")
        ax.set_title(f"{SYS[sysname]}: stable PD gains", fontsize=12)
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
    numbers["extreme_sigma"] = f"k_d > {kd_derived:.1f} N s/m (as printed: {kd_printed:.1f} N s/m)"
    axes[0].axhline(kd_derived, color="k", ls="--", lw=1)
    axes[0].text(2e2, kd_derived * 0.62, f"Eq. (extremeSigma), derived: $k_d$ = {kd_derived:.1f} N·s/m",
                 fontsize=8)
    axes[0].axhline(kd_printed, color="0.5", ls=":", lw=1)
    axes[0].text(2e2, kd_printed * 0.62, f"as printed: $k_d$ = {kd_printed:.1f} N·s/m", fontsize=8,
                 color="0.4")
    fig.suptitle("$k_i$ = 0, $v_r$ = 10 mm/s", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "pd_region.png"), dpi=DPI)
    plt.close(fig)


def _edges_open(ax, x, y, st, z, col):
    """Dashed where the stable region reaches the edge of the grid: the region is open there (the
    paper's dash-line edges)."""
    for line, xs, ys in ((st[:, -1], x, np.full_like(x, y[-1])), (st[:, 0], x, np.full_like(x, y[0])),
                         (st[-1, :], np.full_like(y, x[-1]), y), (st[0, :], np.full_like(y, x[0]), y)):
        if line.any():
            ax.plot(np.where(line, xs, np.nan), np.where(line, ys, np.nan), z, ls="--", color=col, lw=1.6)


def _pow10_label(v, _pos=None):
    """Tick label of log10 value v: 1e4, 3.2e3."""
    e = math.floor(v + 1e-9)
    m = 10 ** (v - e)
    return f"1e{e}" if abs(m - 1) < 1e-6 else f"{m:.2g}e{e}"


def fig_family_3d(maps, out, csvname, pngname, family_label, fmt, red, black=None, systems=("alpha", "beta"),
                  title="", numbers=None):
    """The paper's 3D families: one stable k_p-k_d region per family value, stacked along the
    vertical axis; each filled on its stable side, boundary solid, openings dashed; red the
    default, black the second marked value. The last panel zooms on beta's small regions."""
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401
    from matplotlib.ticker import FuncFormatter, MultipleLocator

    zoom_csv = csvname.replace(".csv", "_zoom.csv")
    panels = [(csvname, sysname, SYS[sysname]) for sysname in systems]
    panels.append((zoom_csv, "beta", f"{SYS['beta']}, zoom"))
    fig = plt.figure(figsize=(5.6 * len(panels), 5.6))
    cmap = plt.get_cmap("viridis")
    handles = {}
    for n_ax, (name, sysname, ptitle) in enumerate(panels):
        m, _ = read_family(os.path.join(maps, name))
        fams = sorted({k[0] for k in m})
        ax = fig.add_subplot(1, len(panels), n_ax + 1, projection="3d")
        if numbers is not None:
            st_of = {fv: m[(fv, sysname)][2] < 0 for fv in fams if (fv, sysname) in m}
            key = f"{pngname[:-4]}_{sysname}" + ("_zoom" if name == zoom_csv else "")
            if name == zoom_csv:
                # Nesting: what each step of the family loses and gains (cells of the zoomed grid).
                numbers[key] = "; ".join(
                    f"{fmt(f0)} → {fmt(f1)}: loses {int((st_of[f0] & ~st_of[f1]).sum())} of "
                    f"{int(st_of[f0].sum())} stable cells, gains {int((st_of[f1] & ~st_of[f0]).sum())}"
                    for f0, f1 in zip(fams, fams[1:]))
            else:
                numbers[key] = ", ".join(f"{fmt(fv)}: {100 * st.mean():.3g} %" for fv, st in st_of.items())
        for i, fv in enumerate(fams):
            if (fv, sysname) not in m:
                continue
            a, b, z = m[(fv, sysname)]
            x, y = np.log10(a), np.log10(b)
            st = z < 0
            if np.isclose(fv, red, rtol=1e-6, atol=0):
                col, lw = "red", 2.2
            elif black is not None and np.isclose(fv, black, rtol=1e-6, atol=0):
                col, lw = "black", 2.2
            else:
                col, lw = cmap(0.15 + 0.7 * i / max(1, len(fams) - 1)), 1.4
            lab = fmt(fv)
            if st.any() and not st.all():
                ax.contourf(x, y, st.T.astype(float), levels=[0.5, 1.5], zdir="z", offset=i, colors=[col], alpha=0.3)
                ax.contour(x, y, np.ma.masked_invalid(z.T), levels=[0.0], zdir="z", offset=i, colors=[col],
                           linewidths=lw)
                _edges_open(ax, x, y, st, i, col)
            elif st.all():
                lab += " (all stable)"
                ax.contourf(x, y, np.ones_like(z.T), levels=[0.5, 1.5], zdir="z", offset=i, colors=[col], alpha=0.3)
                _edges_open(ax, x, y, st, i, col)
            else:
                lab += " (none stable)"
            if n_ax == 0:
                handles[lab] = plt.Line2D([], [], color=col, lw=lw, label=lab)
        ax.set_zlim(0, len(fams) - 1)
        ax.set_zticks(range(len(fams)))
        ax.set_zticklabels([fmt(v) for v in fams], fontsize=8)
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
        span = x[-1] - x[0]
        step = 1.0 if span > 3 else 0.5
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(MultipleLocator(step))
            axis.set_major_formatter(FuncFormatter(_pow10_label))
        ax.tick_params(labelsize=8)
        ax.set_xlabel("$k_p$ [N/m]", labelpad=6)
        ax.set_ylabel("$k_d$ [N·s/m]", labelpad=6)
        ax.set_zlabel(family_label, labelpad=8)
        ax.view_init(elev=24, azim=-58)
        ax.set_title(ptitle, fontsize=12)
    fig.legend(handles=list(handles.values()), title=family_label + "  (filled: stable side; dashed: open edge)",
               loc="lower center", ncol=len(handles), fontsize=9, title_fontsize=9, frameon=False)
    if title:
        fig.suptitle(title, fontsize=12)
    fig.tight_layout(rect=(0, 0.08, 1, 0.97))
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
            other = "$k_d$ = 200 N·s/m" if yname == "k_p" else "$k_p$ = 2e4 N/m"
            ax.set_title(f"{SYS[sysname]}, {other}", fontsize=11)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in ["#ffe44d", "#ff9933", "#4a78c2", "#999999"]]
    fig.legend(handles, ["stable at 10 mm/s and for $|v_r| \\gg v_s$", "unstable at 10 mm/s, stable for $|v_r| \\gg v_s$",
                         "unstable in both", "stable at 10 mm/s only"], loc="lower center", ncol=2, fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(os.path.join(out, "pid_comparison.png"), dpi=DPI)
    plt.close(fig)


def a_z(v):
    g = (D["f_C"] + (D["f_S"] - D["f_C"]) * math.exp(-(v / D["v_s"]) ** 2)) / D["sigma_0"]
    return abs(v) / g


# Mode of an eigenvalue: the group of states with the largest participation factor
# p_k = |w_k v_k| (left and right eigenvector components, summed over the group's states). The
# factors do not depend on the units of the states, so absolute coordinates are fine.
MODE_OF_STATE = {"q_t": "table", "v_t": "table", "q_b": "bearing", "v_b": "bearing", "z": "bristle",
                 "e_int": "integral"}
# Colours as in the paper's Fig. locusAlpha: the alpha-like pair in blue and red (here: the table
# pair blue, the integral mode red), the pair that beta adds in green.
MODE_COLOR = {"table": "tab:blue", "integral": "tab:red", "bearing": "tab:green", "bristle": "0.5"}


def modes_of(jac, states):
    """Eigenvalues of the Jacobian and the mode name of each (largest participation)."""
    w, v = np.linalg.eig(jac)
    left = np.linalg.inv(v)
    part = np.abs(left.T * v)  # part[k, i] = |w_ik v_ki|
    part /= part.sum(axis=0, keepdims=True)
    groups = sorted(set(MODE_OF_STATE[x] for x in states))
    names = []
    for i in range(len(w)):
        score = {g: sum(part[k, i] for k, x in enumerate(states) if MODE_OF_STATE[x] == g) for g in groups}
        names.append(max(score, key=score.get))
    return w, names, part[states.index("z")]


def locus_branches(rows, jac_rows, sysname, path):
    """Eigenvalues / omega_n along one path without lambda_z (the bristle mode), ordered into
    continuous branches, with the mode of every point. The eigenvalues are the crate's (root_locus.csv);
    each is matched to numpy's eigen-decomposition of the crate's Jacobian for its mode."""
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
    jac = {}
    for row in jac_rows:
        if row["system"] == sysname and row["path"] == path:
            states = row["states"].split()
            n = len(states)
            jac[float(row[path])] = (np.array([float(x) for x in row["jacobian_row_major"].split()]).reshape(n, n),
                                     states)
    keys = sorted(pts)
    branches, modes, stab = [], [], []
    for kk in keys:
        evs = np.array(pts[kk])
        w, names, z_part = modes_of(*jac[kk])
        # Pair the crate's eigenvalues with numpy's (they agree to rounding).
        cost = np.abs(np.subtract.outer(evs, w))
        _, perm = linear_sum_assignment(cost)
        scale = np.max(np.abs(evs))
        assert np.max(cost[np.arange(len(evs)), perm]) <= 1e-6 * scale, (sysname, path, kk)
        mode = [names[j] for j in perm]
        # Leave out lambda_z: the eigenvalue with the largest participation of the bristle state z.
        iz = int(np.argmax(z_part[perm]))
        keep = [i for i in range(len(evs)) if i != iz]
        e = [evs[i] / wn_of[kk] for i in keep]
        m = [mode[i] for i in keep]
        if branches:
            c = np.abs(np.subtract.outer(np.array(branches[-1]), np.array(e)))
            _, order = linear_sum_assignment(c)
            e = [e[j] for j in order]
            m = [m[j] for j in order]
        branches.append(e)
        modes.append(m)
        stab.append(stable[kk])
    return np.array(keys), np.array(branches), np.array(modes), np.array(stab)


def locus_crossings(keys, br, modes):
    """(parameter value, mode, direction) where a branch with Im >= 0 crosses the imaginary axis;
    the parameter is interpolated in log10 between the two samples."""
    out = []
    for j in range(br.shape[1]):
        x = br[:, j].real
        for i in range(len(keys) - 1):
            if np.sign(x[i]) != np.sign(x[i + 1]) and br[i, j].imag >= 0 and br[i + 1, j].imag >= 0:
                f = x[i] / (x[i] - x[i + 1])
                k = 10 ** (np.log10(keys[i]) + f * (np.log10(keys[i + 1]) - np.log10(keys[i])))
                y = br[i, j].imag + f * (br[i + 1, j].imag - br[i, j].imag)
                out.append((k, modes[i][j] if f < 0.5 else modes[i + 1][j],
                            "stabilizes" if x[i] > 0 else "destabilizes", y, j))
    return sorted(out)


UNIT = {"k_p": "N/m", "k_d": "N·s/m"}


def fig_root_locus(maps, out, numbers):
    with open(os.path.join(maps, "root_locus.csv")) as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(maps, "root_locus_jacobian.csv")) as f:
        jac_rows = list(csv.DictReader(f))
    for sysname in ["alpha", "beta"]:
        fig, axes = plt.subplots(2, 2, figsize=(11, 9))
        summary = []
        for col, (path, desc) in enumerate([
            ("k_p", "$k_p$ 1e3 → 1e7 N/m"),
            ("k_d", "$k_d$ 1 → 1e4 N·s/m"),
        ]):
            keys, br, modes, stab = locus_branches(rows, jac_rows, sysname, path)
            cross = locus_crossings(keys, br, modes)
            for zoom, ax in zip([False, True], axes[:, col]):
                for j in range(br.shape[1]):
                    x, y = br[:, j].real, br[:, j].imag
                    # Segments coloured by the mode of their points; dotted where unstable.
                    segs = np.stack([np.c_[x[:-1], y[:-1]], np.c_[x[1:], y[1:]]], axis=1)
                    for ok, ls in ((True, "-"), (False, ":")):
                        sel = stab[:-1] == ok
                        ax.add_collection(LineCollection(
                            segs[sel], colors=[MODE_COLOR[modes[i][j]] for i in np.nonzero(sel)[0]],
                            linestyles=ls, linewidths=1.8))
                    ax.plot(x[0], y[0], "x", color=MODE_COLOR[modes[0][j]], ms=8, mew=1.5)
                    ax.plot(x[-1], y[-1], "+", color=MODE_COLOR[modes[-1][j]], ms=11, mew=2)
                ax.autoscale_view()
                ax.axvline(0, color="k", lw=0.9)
                ax.set_xlabel("Re(λ)/$\\omega_n$ [-]")
                ax.set_ylabel("Im(λ)/$\\omega_n$ [-]")
                ax.grid(alpha=0.25)
                for k, mode, how, y, _ in cross:
                    ax.plot(0, y, "o", mfc="none", mec="k", ms=9, mew=1.4)
                if zoom:
                    top = max([2.0] + [1.15 * c[3] for c in cross])
                    ax.set_xlim(-0.3, 0.3)
                    ax.set_ylim(-0.1, top)
                    ax.text(0.005, 0.96 * top, "Im.", fontsize=9)
                    sym = f"$k_{path[2]}$"
                    for n_c, (k, mode, how, y, _) in enumerate(cross):
                        right = n_c % 2 == 0
                        near = sum(abs(y - c[3]) < 0.08 * top for c in cross[:n_c])
                        ax.annotate(f"{mode}: {sym} = {k:.3g}", (0, y), xytext=(10 if right else -10, 6 - 16 * near),
                                    textcoords="offset points", fontsize=9, ha="left" if right else "right",
                                    bbox=dict(fc="white", ec="none", alpha=0.8, pad=1))
                    ax.set_title("zoom near the imaginary axis (o: crossings)", fontsize=10)
                else:
                    ax.set_title(f"{SYS[sysname]}: {desc}", fontsize=11)
            summary.append((path, cross))
            numbers[f"root_locus_{sysname}_{path}"] = "; ".join(
                f"{mode} pair {how} at {path} = {k:.3g} {UNIT[path]}" for k, mode, how, _, _ in cross) or "none"
        handles = [plt.Line2D([], [], color=MODE_COLOR[m], lw=2, label=f"{m} mode") for m in ("table", "bearing", "integral")
                   if sysname == "beta" or m != "bearing"]
        handles += [plt.Line2D([], [], color="k", ls="-", label="stable"), plt.Line2D([], [], color="k", ls=":", label="unstable"),
                    plt.Line2D([], [], color="k", marker="x", ls="", label="start"),
                    plt.Line2D([], [], color="k", marker="+", ls="", ms=10, label="end")]
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
        fig.suptitle(f"{SYS[sysname]}: root locus λ/$\\omega_n$ without $\\lambda_z$ "
                     "($k_i$ = 1e6 N/(m·s), $v_r$ = 10 mm/s)", fontsize=11)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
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
    axes[0].set_title("System β: $k_{FI}$-$c_{FI}$ (default gains)", fontsize=11)
    axes[1].set_title("System β: $m_t$-$m_b$ (default gains)", fontsize=11)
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
    axes[0].set_title("System β: along $k_i$ (shaded: default)", fontsize=11)
    axes[1].set_title("System β: along $\\mu_c$ (shaded: default)", fontsize=11)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "mass_evolution.png"), dpi=DPI)
    plt.close(fig)


def read_verdicts(path):
    """Verdict CSV of sweep::write_verdict_csv as grids (a, b, verdict, amplitude, t, lambda)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    head = list(rows[0].keys())
    a = np.unique([float(r[head[0]]) for r in rows])
    b = np.unique([float(r[head[1]]) for r in rows])
    shape = (len(a), len(b))
    verdict = np.array([r["verdict"] for r in rows]).reshape(shape)
    amp = np.array([float(r["amplitude"]) for r in rows]).reshape(shape)
    t = np.array([float(r["t_decided"]) for r in rows]).reshape(shape)
    lam = np.array([float(r["lambda_max"]) for r in rows]).reshape(shape)
    certain = np.array([r["certain"] == "1" for r in rows]).reshape(shape)
    return head, a, b, verdict, amp, t, lam, certain


def read_agreement(maps):
    """{map CSV name: (share, compared)} from paper_maps (sweep::agreement: the share of cells
    outside a one-cell band around the analytic boundary where the verdicts agree)."""
    with open(os.path.join(maps, "numval_agreement.csv")) as f:
        return {r["map"]: (float(r["agreement"]), int(r["compared"])) for r in csv.DictReader(f)}


def fig_numerical_validation(maps, out, numbers):
    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    shares = read_agreement(maps)
    for row, name in enumerate(["numval_ki_kp.csv", "numval_ki_kd.csv"]):
        head, a, b, verdict, amp, t, lam, certain = read_verdicts(os.path.join(maps, name))
        yname = head[1]
        share, compared = shares[name]
        wrong = compared - round(share * compared)
        other = "$k_d$ = 200 N·s/m" if yname == "k_p" else "$k_p$ = 2e4 N/m"
        ax = axes[row, 0]
        im = ax.pcolormesh(a, b, np.clip(lam.T, -20, 20), cmap="RdBu_r", vmin=-20, vmax=20, shading="nearest")
        ax.contour(a, b, np.ma.masked_invalid(lam.T), levels=[0.0], colors="red", linewidths=2)
        fig.colorbar(im, ax=ax, label="$\\lambda_{max}$ [1/s] (clipped at ±20)")
        log_axes(ax, "k_i", yname)
        ax.set_title(f"analytic $\\lambda_{{max}}$ ({other})", fontsize=11)
        ax = axes[row, 1]
        a_um = np.where(verdict == "decays", np.nan, np.where(np.isfinite(amp), amp, np.nan)) * 1e6
        im = ax.pcolormesh(a, b, np.clip(a_um, 1e-3, 1e3).T, norm=LogNorm(1e-3, 1e3), cmap="magma", shading="nearest")
        fig.colorbar(im, ax=ax, label="oscillation peak-to-peak of ε [µm]")
        settled = np.where(verdict == "invalid", np.nan, (verdict == "decays").astype(float))
        ax.contourf(a, b, settled.T, levels=[0.5, 1.5], colors=["#c6dbef"])
        ax.contour(a, b, settled.T, levels=[0.5], colors="red", linewidths=2.2)
        ax.contour(a, b, np.ma.masked_invalid(lam.T), levels=[0.0], colors="k", linewidths=1.3, linestyles="--")
        log_axes(ax, "k_i", yname)
        ax.set_title(f"simulated until certain ({other})", fontsize=11)
        ax.text(0.03, 0.04, f"agreement {share * 100:.2f} %\n({compared - wrong} of {compared} cells)",
                transform=ax.transAxes, fontsize=10, bbox=dict(fc="white", ec="0.5", alpha=0.9))
        numbers[f"numval_{yname}"] = (
            f"{share * 100:.2f} % ({compared - wrong} of {compared} cells outside the one-cell band agree); "
            f"{len(a)} x {len(b)} cells; settled {int((verdict == 'decays').sum())}, "
            f"persists {int((verdict == 'persists').sum())}, grows {int((verdict == 'grows').sum())}, "
            f"not certain at the cap {int((~certain).sum())}; settled cells simulated up to {np.nanmax(np.where(verdict == 'decays', t, np.nan)):.1f} s, "
            f"{int(((verdict == 'decays') & (t > 4.0)).sum())} of them beyond 4 s")
    handles = [plt.Rectangle((0, 0), 1, 1, color="#c6dbef"), plt.Line2D([], [], color="red", lw=2.2),
               plt.Line2D([], [], color="k", ls="--", lw=1.3), plt.Rectangle((0, 0), 1, 1, fc="white", ec="0.5")]
    fig.legend(handles, ["settled to the fixed point", "red: encloses the settled cells",
                         "analytic boundary $\\lambda_{max}$ = 0", "white: diverged (|ε| > 1 m)"],
               loc="lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle("Numerical validation, System β", fontsize=12)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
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
    """Table velocity errors of both systems, then beta's bearing velocity error one case per row
    (the four bearing traces overlap when drawn together)."""
    fig = plt.figure(figsize=(9, 11.5))
    gs = fig.add_gridspec(6, 1, height_ratios=[3, 3, 1.2, 1.2, 1.2, 1.2], hspace=0.45)
    ax_a, ax_b = fig.add_subplot(gs[0]), fig.add_subplot(gs[1])
    plot_velocity_cases(ax_a, fmus, "alpha", GAIN_CASES, "e_dot", (-40, 40))
    ax_a.set_ylabel("$\\dot\\epsilon$ [mm/s]")
    ax_a.set_title("System α: velocity error $\\dot\\epsilon = \\dot q_t - v_r$", fontsize=11)
    plot_velocity_cases(ax_b, fmus, "beta", GAIN_CASES, "e_dot", (-40, 40))
    ax_b.set_ylabel("$\\dot\\epsilon$ [mm/s]")
    ax_b.set_title("System β: table velocity error $\\dot\\epsilon$", fontsize=11)
    for ax in (ax_a, ax_b):
        ax.grid(alpha=0.3)
        ax.set_xlabel("")  # the bottom row carries the t_n label
    ax_a.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.12), ncol=2, frameon=False)
    bearing = [fig.add_subplot(gs[2 + i]) for i in range(4)]
    for i, (ax, case) in enumerate(zip(bearing, GAIN_CASES)):
        plot_velocity_cases(ax, fmus, "beta", [case], "e_b_dot", (-15, 25))
        ax.grid(alpha=0.3)
        ax.text(0.005, 0.93, case[0], transform=ax.transAxes, fontsize=8, va="top",
                bbox=dict(fc="white", ec="none", alpha=0.8))
        ax.set_ylabel("$\\dot\\epsilon_b$", fontsize=9)
        if i < 3:
            ax.set_xlabel("")
            ax.tick_params(labelbottom=False)
    bearing[0].set_title("System β: bearing velocity error $\\dot\\epsilon_b = \\dot q_b - v_r$ [mm/s]", fontsize=11)
    fig.suptitle("Velocity errors for the gain cases ($v_r$ = 10 mm/s)", fontsize=12, y=0.995)
    fig.subplots_adjust(top=0.9, bottom=0.05, left=0.1, right=0.97)
    fig.savefig(os.path.join(out, "velocity_error_gains.png"), dpi=DPI)
    plt.close(fig)


def fig_velocity_scaling(fmus, out):
    fig, axes = plt.subplots(2, 2, figsize=(14, 7.5))
    plot_velocity_cases(axes[0, 0], fmus, "beta", MU_KC_CASES, "e_dot", (-40, 40), log_ax=axes[0, 1])
    axes[0, 0].set_title("System β, isolator scaling $\\mu_k$, $\\mu_c$", fontsize=11)
    plot_velocity_cases(axes[1, 0], fmus, "beta", MU_TB_CASES, "e_dot", (-40, 40), log_ax=axes[1, 1])
    axes[1, 0].set_title("System β, mass scaling $\\mu_t$, $\\mu_b$ ($\\omega_n$ of each case's $m_t$)",
                         fontsize=11)
    for ax in axes[:, 0]:
        ax.set_ylabel("$\\dot\\epsilon$ [mm/s]")
    for ax in axes[:, 1]:
        ax.set_ylabel("$|\\dot\\epsilon|$ [mm/s], log scale")
        ax.set_title("the same, log scale", fontsize=11)
    # One legend per row, in the empty lower half of the linear panel.
    for ax in axes[:, 0]:
        ax.legend(fontsize=8, loc="lower right")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle("Velocity errors for the scaling cases (default gains)", fontsize=12)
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
    fig.suptitle("Phase portraits; (1), (2): $k_p$ = 6.5e5 N/m, $k_i$ = 1e6 N/(m·s), $k_d$ = 20 N·s/m; "
                 "(3), (4): default $k_p$, $k_d$", fontsize=11)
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
        ax.grid(alpha=0.3)
    # One legend above the axes, where it covers no trace.
    axes[0].legend(fontsize=10, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False)
    fig.suptitle("Limit cycles, $k_p$ = 6.5e5 N/m, $k_i$ = 1e6 N/(m·s), $k_d$ = 20 N·s/m", fontsize=12)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "limit_cycle_comparison.png"), dpi=DPI)
    plt.close(fig)


def write_numbers(docs, numbers):
    """Writes each measured number into the `docs` between `<!-- gen:KEY -->` and
    `<!-- /gen:KEY -->`, so that the figures and the text quote one computation. A key that no
    doc marks is an error."""
    import re

    found = set()
    for doc in docs:
        with open(doc) as f:
            text = f.read()
        for key, value in numbers.items():
            pat = re.compile(f"(<!-- gen:{re.escape(key)} -->).*?(<!-- /gen:{re.escape(key)} -->)", re.S)
            if pat.search(text):
                found.add(key)
                text = pat.sub(lambda mo: mo.group(1) + value + mo.group(2), text)
        with open(doc, "w") as f:
            f.write(text)
    missing = sorted(set(numbers) - found)
    if missing:
        raise SystemExit(f"paper_figures: no <!-- gen:KEY --> marker in {docs} for {missing}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--maps", default="target/paper_maps", help="CSV directory written by paper_maps")
    ap.add_argument("--fmu-dir", default="target/fmu")
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--only", default="", help="comma-separated figure names")
    ap.add_argument("--doc", action="append",
                    help="markdown file whose <!-- gen:KEY --> sections receive the measured numbers; repeat for "
                         "several (default: docs/FIGURES.md and README.md; '' for none)")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    m = args.maps
    vs2 = D["v_s"] / math.sqrt(2)
    numbers = {}
    figures = {
        "numerical_validation": lambda f: fig_numerical_validation(m, args.out, numbers),
        "pd_region": lambda f: fig_pd_region(m, args.out, numbers),
        "pd_region_vr": lambda f: fig_family_3d(
            m, args.out, "pd_region_vr.csv", "pd_region_vr.png", "$v_r$ [mm/s]", lambda v: f"{v * 1e3:.3g}",
            red=D["v_r"], black=vs2,
            title="Stable PD region ($k_i$ = 0) along $v_r$ (red: 10 mm/s, black: $v_s/\\sqrt{2}$)", numbers=numbers),
        "pid_comparison": lambda f: fig_pid_comparison(m, args.out),
        "pid_region_ki": lambda f: fig_family_3d(
            m, args.out, "pid_region_ki.csv", "pid_region_ki.png", "$k_i$ [N/(m·s)]", lambda v: "0" if v == 0 else f"{v:.0e}",
            red=D["k_i"], title="Stable $k_p$-$k_d$ region along $k_i$ (red: default)", numbers=numbers),
        "root_locus": lambda f: fig_root_locus(m, args.out, numbers),
        "fi_mu_k": lambda f: fig_family_3d(
            m, args.out, "fi_mu_k.csv", "fi_mu_k.png", "$\\mu_k$ [-]", lambda v: f"{v:g}", red=1.0,
            systems=("beta",), title="Along $\\mu_k$ ($k_{FI} = \\mu_k$ · 4e4 N/m)", numbers=numbers),
        "fi_mu_c": lambda f: fig_family_3d(
            m, args.out, "fi_mu_c.csv", "fi_mu_c.png", "$\\mu_c$ [-]", lambda v: f"{v:g}", red=1.0,
            systems=("beta",), title="Along $\\mu_c$ ($c_{FI} = \\mu_c$ · 2 N·s/m)", numbers=numbers),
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
    for key, value in numbers.items():
        print(f"paper_figures: {key}: {value}")
    docs = [d for d in (args.doc if args.doc is not None else ["docs/FIGURES.md", "README.md"]) if d]
    if docs and numbers:
        write_numbers(docs, numbers)
        print(f"paper_figures: numbers written into {', '.join(docs)}")


if __name__ == "__main__":
    main()
