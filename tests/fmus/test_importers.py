"""Our FMUs and the exported archive in importers that are not ours (slow; skipped where the
importers are not installed: their venv, see benchmarks/compare_importers.py, is
$SSPS_IMPORTERS_PYTHON, by default /tmp/importers/bin/python).

- ``benchmarks/compare_importers.py`` runs at HEAD and gives each importer's largest
  Euler-angle difference to our Jacobi run of fig19b as the documentation states it, to the
  two digits stated: the importers and our master are deterministic on one machine, so a
  changed digit is a changed behaviour (of ours, of an importer or of the text).
- Ecos's native command-line host (C++, no Python of its own) runs each FMU from a bare
  environment (``env -i PATH=/usr/bin:/bin``) and writes finite results, not all zero.
"""
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
IMPORTERS = Path(os.environ.get("SSPS_IMPORTERS_PYTHON", "/tmp/importers/bin/python"))
pytestmark = pytest.mark.slow


def importers_python() -> Path:
    """The importers' Python, or a skip naming what is missing."""
    if not IMPORTERS.is_file():
        pytest.skip(f"no importers venv at {IMPORTERS} (see benchmarks/compare_importers.py)")
    done = subprocess.run([str(IMPORTERS), "-c", "import ecospy, cofmupy"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"{IMPORTERS} lacks ecospy or cofmupy: {done.stderr.strip()[-200:]}")
    return IMPORTERS


def test_compare_importers_gives_the_documented_differences():
    pytest.importorskip("libcosimpy")
    python = importers_python()
    run = subprocess.run([sys.executable, str(REPO / "benchmarks" / "compare_importers.py"),
                          str(python)], capture_output=True, text=True, timeout=3600)
    assert run.returncode == 0, run.stderr[-3000:]
    rows = json.loads(run.stdout.strip().splitlines()[-1])
    documented = "".join(p.read_text() for p in (REPO / "docs").glob("*.md"))
    assert set(rows) == {"ecospy", "cofmupy", "libcosim"}
    for name, row in rows.items():
        stated = f"{row['documented_rad']:.1e}".replace("e-0", "e-")
        assert f"{row['max_diff_rad']:.1e}".replace("e-0", "e-") == stated, (name, row)
        assert f"{stated} rad" in documented, f"{name}: {stated} rad is not in the docs"


def ecos_binary(python: Path) -> Path:
    done = subprocess.run([str(python), "-c", "import ecospy, os; print(os.path.dirname("
                           "ecospy.__file__))"], capture_output=True, text=True, check=True)
    binary = Path(done.stdout.strip()) / "binaries" / "ecos"
    if not os.access(binary, os.X_OK):
        pytest.skip(f"{binary} is not executable")
    return binary


@pytest.mark.parametrize("name", ["Environment", "Attitude", "Structure"])
def test_ecos_native_host_runs_each_fmu_from_a_bare_environment(fmu_paths, tmp_path, name):
    """Before the build's Python was pinned in our binary, every FMU failed to start here
    ("No module named 'math'"), and Ecos segfaulted (Environment, Structure) or wrote zeros
    (Attitude) with exit 0."""
    ecos = ecos_binary(importers_python())
    if not shutil.which("ldd") or "not found" in subprocess.run(
            ["ldd", str(ecos)], capture_output=True, text=True).stdout:
        pytest.skip("Ecos's binary lacks a library (Debian: apt-get install libtbb12)")
    done = subprocess.run([str(ecos), "simulate", "--path", str(fmu_paths[name]),
                           "--stepSize", "5", "--stopTime", "1000"], cwd=tmp_path,
                          capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"},
                          timeout=900)
    assert done.returncode == 0, (done.returncode, done.stdout[-2000:], done.stderr[-2000:])
    # Ecos separates with ", " (a name such as x[2,2][REAL] holds a bare comma)
    rows = [line.split(", ") for line in (tmp_path / f"{name}.csv").read_text().splitlines()]
    header, data = rows[0], rows[1:]
    assert len(data) == 201, len(data)          # t = 0 and 200 steps
    nonzero = 0
    for column, label in enumerate(header):
        if not label.endswith("[REAL]"):
            continue
        values = [float(row[column]) for row in data]
        assert all(math.isfinite(v) for v in values), label
        nonzero += any(v != 0.0 for v in values)
    # the defaults start each model at rest (nothing need move), but its inertias, orbit
    # radius, tensions ... are not 0: the failed instance wrote zeros in every column
    assert nonzero > 0, f"{name}: every Real column is 0"
