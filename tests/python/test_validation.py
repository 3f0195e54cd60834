"""The FMUs pass FMPy's validation and the FMU Manipulation Toolbox's checker, and carry the
checked-in model descriptions."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

from conftest import MODEL_IDS, REPO, SYSTEMS, fmu_file


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmpy_validation_reports_no_problem(system):
    problems = validate_fmu(str(fmu_file(system)))
    assert problems == []


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmutool_check_exits_zero(system):
    # fmutool (fmu-manipulation-toolbox 2.0) runs the XSD and the semantic checkers with -check
    # and exits non-zero (ExitCode.CHECK_FAILED) when any checker logged an error.
    fmutool = Path(sys.executable).parent / "fmutool"
    proc = subprocess.run(
        [str(fmutool), "-input", str(fmu_file(system)), "-check"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "ERROR" not in proc.stdout + proc.stderr


@pytest.mark.parametrize("system", SYSTEMS)
def test_archive_layout_and_checked_in_model_description(system):
    mid = MODEL_IDS[system]
    with zipfile.ZipFile(fmu_file(system)) as z:
        names = z.namelist()
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{mid}.so" in names
        assert "documentation/index.html" in names
        for n in names:
            assert not n.startswith(("/", ".")) and "\\" not in n, n
        packed = z.read("modelDescription.xml")
    checked_in = (REPO / "modelDescription" / f"{mid}.xml").read_bytes()
    assert packed == checked_in
