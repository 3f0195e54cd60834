"""Checked-in files that a script generates are what the script writes today."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_exp_table_is_the_generators_output():
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "exp_table.py")],
                         check=True, capture_output=True, text=True).stdout
    checked_in = (REPO / "src" / "math" / "exp_table.rs").read_text()
    assert out == checked_in, "src/math/exp_table.rs differs: python3 scripts/exp_table.py > src/math/exp_table.rs"
