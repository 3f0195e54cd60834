"""Checked-in files that a script generates are what the script writes today."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["exp_table", "ln_table"])
def test_math_table_is_the_generators_output(name):
    out = subprocess.run([sys.executable, str(REPO / "scripts" / f"{name}.py")],
                         check=True, capture_output=True, text=True).stdout
    checked_in = (REPO / "src" / "math" / f"{name}.rs").read_text()
    assert out == checked_in, f"src/math/{name}.rs differs: python3 scripts/{name}.py > src/math/{name}.rs"
