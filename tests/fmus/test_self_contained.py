"""An FMU copied to an empty folder loads and steps in a Python without this project."""
import shutil
import subprocess
import sys

from fmi_driver import FOREIGN_HOST

SCRIPT = FOREIGN_HOST + """
from fmpy import simulate_fmu
r = simulate_fmu('Attitude.fmu', stop_time=50.0, step_size=5.0, output_interval=5.0,
                 start_values={'pitch0': 1e-3})
print(len(r), r['pitch'][-1])
"""


def test_fmu_runs_without_the_repository(fmu_paths, tmp_path):
    shutil.copy(fmu_paths["Attitude"], tmp_path)
    done = subprocess.run([sys.executable, "-I", "-c", SCRIPT],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    count, pitch = done.stdout.split()
    assert int(count) == 11 and 0.0 < float(pitch) < 1e-3, done.stdout
