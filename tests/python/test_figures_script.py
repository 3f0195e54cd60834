"""The figure pipeline end to end on coarse grids: paper_maps writes every CSV the figures read,
and paper_figures turns them and the FMU runs into one PNG per Results figure."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = Path(os.environ.get("MOTION_STAGE_FMU_DIR", REPO / "target" / "fmu"))
PNGS = ["numerical_validation", "pd_region", "pd_region_vr", "pid_comparison", "pid_region_ki",
        "root_locus_alpha", "root_locus_beta", "fi_mu_k", "fi_mu_c", "design_maps", "mass_evolution",
        "velocity_error_gains", "velocity_error_scaling", "phase_portraits", "limit_cycle_comparison"]


def test_every_figure_is_written(tmp_path):
    for name in ("MotionStageAlpha.fmu", "MotionStageBeta.fmu"):
        if not (FMU_DIR / name).is_file():
            pytest.fail(f"{FMU_DIR / name} is missing: build it with `cargo run --release -p fmu-build`")
    maps, out = tmp_path / "maps", tmp_path / "figures"
    subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "study", "--example", "paper_maps", "--",
                    "--out", str(maps), "--grid", "24", "--sim-grid", "6"],
                   cwd=REPO, check=True)
    csvs = sorted(p.name for p in maps.iterdir())
    assert len(csvs) == 20, csvs
    doc = tmp_path / "FIGURES.md"
    shutil.copy(REPO / "docs" / "FIGURES.md", doc)
    subprocess.run([sys.executable, str(REPO / "examples" / "paper_figures.py"), "--maps", str(maps),
                    "--fmu-dir", str(FMU_DIR), "--out", str(out), "--doc", str(doc)], cwd=REPO, check=True)
    # The measured numbers went into every generated section of the copy.
    text = doc.read_text()
    sections = re.findall(r"<!-- gen:(\S+) -->(.*?)<!-- /gen:\1 -->", text, re.S)
    assert {k for k, _ in sections} >= {"numval_k_p", "numval_k_d", "root_locus_beta_k_p"}, sections
    got = dict(sections)
    assert re.match(r"\d+\.\d\d % \(\d+ of \d+ cells", got["numval_k_p"]), got["numval_k_p"]
    assert "6 x 6 cells" in got["numval_k_p"]
    assert "bearing" in got["root_locus_beta_k_p"]
    for name in PNGS:
        png = out / f"{name}.png"
        assert png.is_file(), name
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, (name, len(data))
