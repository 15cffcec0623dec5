"""A run is reproducible bit for bit, whether its numba kernels are compiled in the process or
loaded from numba's cache: with ``fastmath`` on the step's small kernels (inlined into several
compiled callers, each free to reassociate their sums its own way), a compiling first run and a
cached second run of fig19b differed in the last bit at 1.13 orbits, as slack tethers switched,
and by up to 2e-5 rad in 10 orbits (components/structure/dense.py)."""
import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
# the kernels inlined into the compiled step; components/banded.py's are not and keep fastmath
INLINED_KERNELS = sorted((REPO / "components" / "structure").glob("*.py")) + \
    sorted((REPO / "components" / "coupled").glob("*.py"))


def _fastmath_kernels(path: Path) -> list[str]:
    """The functions of ``path`` decorated ``@njit(..., fastmath=...)`` (read with ast)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef):
            for deco in node.decorator_list:
                if isinstance(deco, ast.Call) and any(k.arg == "fastmath" for k in deco.keywords):
                    found.append(f"{path.relative_to(REPO)}:{node.name}")
    return found


def test_the_step_kernels_are_compiled_without_fastmath():
    assert INLINED_KERNELS, "the walk sees the step's modules"
    assert [k for p in INLINED_KERNELS for k in _fastmath_kernels(p)] == []


@pytest.mark.slow
def test_a_compiling_run_and_a_cached_run_are_the_same_bits(tmp_path):
    """fig19b through the FMUs (strong coupling) for 1.5 orbits, twice, with FMUs built for
    the test and a user cache that starts empty: the first run compiles every kernel in its
    own process (``SSPS_KERNEL_CACHE=off``: nothing read from the FMUs or the cache, about a
    minute), the second loads them from the FMUs (components/kernel_cache.py). The time
    series must be equal byte for byte: there is no tolerance because the same source and
    inputs must round the same way."""
    env = os.environ | {"XDG_CACHE_HOME": str(tmp_path / "xdg"), "OPENBLAS_NUM_THREADS": "1"}
    series = []
    for run, switch in (("compiling", {"SSPS_KERNEL_CACHE": "off"}), ("cached", {})):
        out = tmp_path / run
        done = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(FIG19B),
                               "--set", "simulation.orbits=1.5", "--set",
                               f"simulation.fmu_dir={str(tmp_path / 'fmus')!r}",
                               "--out", str(out)],
                              cwd=REPO, env=env | switch, check=True, capture_output=True,
                              text=True, timeout=1800)
        series.append((out / "timeseries.csv").read_bytes())
        assert ("compiling" in done.stderr) == (run == "compiling"), done.stderr[-2000:]
    assert series[0] == series[1]
