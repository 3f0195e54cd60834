"""The README's FMPy snippet and examples/cosim_fmpy.py run as documented."""

import re
import subprocess
import sys

from conftest import REPO, fmu_dir


def test_cosim_example_runs():
    proc = subprocess.run([sys.executable, str(REPO / "examples" / "cosim_fmpy.py")],
                          capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "System alpha: default run" in out and "System beta: default run" in out
    # The point-to-point move ends at 5 mm (last line of the table, q_t in mm).
    last = [line for line in out.splitlines() if line.strip().startswith("t = 0.60 s")][-1]
    q_t = float(re.search(r"q_t =\s*([-\d.]+) mm", last).group(1))
    assert abs(q_t - 5.0) < 0.01


def test_readme_snippet_runs():
    readme = (REPO / "README.md").read_text()
    section = readme.split("## Co-simulation with FMPy", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    code = code.replace('"target/fmu/', f'"{fmu_dir()}/')
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    t_end, e_end = map(float, proc.stdout.split())
    # It prints the end time and the tracking error of beta's small limit cycle (< 10 um).
    assert t_end == 2.0 and abs(e_end) < 1e-5
