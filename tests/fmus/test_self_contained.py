"""An FMU copied to an empty folder loads and steps in a Python without this project."""
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

# the venv lives inside the repository and holds an editable install of the project: keep its
# site-packages (numpy, scipy, fmpy) but drop the repository itself and the editable finder
SCRIPT = """
import importlib.util, os, sys
repo, venv = {repo!r}, os.path.join({repo!r}, '.venv')
sys.path[:] = [p for p in sys.path
               if p and (not p.startswith(repo) or p.startswith(venv + os.sep))]
sys.meta_path[:] = [f for f in sys.meta_path if '__editable__' not in str(f)]
assert importlib.util.find_spec('components') is None, 'the project is importable'
from fmpy import simulate_fmu
r = simulate_fmu('Attitude.fmu', stop_time=50.0, step_size=5.0, output_interval=5.0,
                 start_values={{'pitch0': 1e-3}})
print(len(r), r['pitch'][-1])
"""


def test_fmu_runs_without_the_repository(fmu_paths, tmp_path):
    shutil.copy(fmu_paths["Attitude"], tmp_path)
    done = subprocess.run([sys.executable, "-I", "-c", SCRIPT.format(repo=str(REPO))],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    count, pitch = done.stdout.split()
    assert int(count) == 11 and 0.0 < float(pitch) < 1e-3, done.stdout
