"""The exported fig19b archive (one orbit, 5 s steps) in FMI importers that are not ours:
ecospy (Ecos) and cofmupy, with libcosim for reference; the largest Euler-angle difference
[rad] of each against our Jacobi (zero-order hold) run of the same archive.

The importers pin other fmpy/pythonfmu versions, so they live in their own venv:

    python3.11 -m venv /tmp/importers
    /tmp/importers/bin/pip install ecospy cofmupy numpy scipy numba
    apt-get install libtbb12                      # ecospy's native library needs it
    .venv/bin/python benchmarks/compare_importers.py /tmp/importers/bin/python

Each importer runs in a fresh process of that Python (our FMUs run in its interpreter). How
each starts at t0 is what differs: our master iterates the connected inputs at t0 until they
settle, libcosim makes 3 Jacobi passes in initialization mode, Ecos reads the outputs after
initialisation and exchanges them before the first step, cofmupy sets every input to 0
before initialisation (our FMUs then start from the first step's inputs, ``fmus.facade``).
Ecos applies the archive's parameter values only when told the set's name (every set of ours
is named after the system); cofmupy 1.0 runs with ``COFMUPY_PATCH``.

Prints each largest difference beside the figure docs/ssp.md and docs/fmus.md state
(``DOCUMENTED_RAD``).
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator.cli import main as ssps  # noqa: E402
from orchestrator.ssp.format import SSD_NAME  # noqa: E402
from orchestrator.ssp.load import load_archive  # noqa: E402
from orchestrator.ssp.parse import extract, parse  # noqa: E402

FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
JACOBI = ["simulation.algorithm=jacobi", "simulation.extrapolation=zoh"]
ANGLES = ("roll", "pitch", "yaw")
STEP_S = 5.0
# the largest Euler-angle difference to our Jacobi run the docs state [rad]
DOCUMENTED_RAD = {"ecospy": 1.9e-7, "cofmupy": 7.9e-5, "libcosim": 1.2e-7}

ECOS = """
import json, sys
from ecospy import EcosSimulation
archive, set_name, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
sim = EcosSimulation(ssp_path=archive, step_size=%r)
sim.init(parameter_set=set_name)       # Ecos applies a parameter set only when named
rows = []
for _ in range(steps):
    sim.step()
    rows.append([sim.get_real(f"Attitude::{a}") for a in %r])
sim.terminate()
print(json.dumps(rows))
""" % (STEP_S, ANGLES)

# cofmupy 1.0's FMU handler sets every value with fmi2SetReal (a String parameter such as
# thermal_profile = "paper": TypeError) and reads every output with fmi2GetReal, Integer ones
# too (fmi2Error from our FMUs, as FMI 2.0 says). COFMUPY_PATCH, the whole of what the script
# changes in it: a set by the variable's own type, and the outputs narrowed to the Real ones
# (all the connected ones are Real)
COFMUPY_PATCH = """
from cofmupy import wrappers
def set_by_type(self, name, value):
    variable = self.var_name2attr[name]
    getattr(self.fmu, "set" + variable.type)([variable.valueReference], value)
wrappers.Fmu2Handler._set_variable = set_by_type
names = wrappers.Fmu2Handler.get_output_names
wrappers.Fmu2Handler.get_output_names = lambda self: [
    n for n in names(self) if self.var_name2attr[n].type == "Real"]
"""
COFMUPY = COFMUPY_PATCH + """
import json, sys
from cofmupy import Coordinator
config, steps = sys.argv[1], int(sys.argv[2])
coordinator = Coordinator()
coordinator.start(conf_path=config)
for _ in range(steps):
    coordinator.do_step(%r)
results = coordinator.get_results()
print(json.dumps([results[("Attitude", a)] for a in %r]))
""" % (STEP_S, ANGLES)


def cofmupy_config(description, folder: Path) -> Path:
    """cofmupy's JSON of an extracted archive's ``description``: its FMUs, their .ssv values
    and connections, Jacobi."""
    targets: dict[tuple, list] = {}
    for c in description.connections:
        targets.setdefault((c.source_slave, c.source_variable), []).append(
            {"id": c.target_slave, "variable": c.target_variable})
    config = {"root": "", "cosim_method": "jacobi", "iterative": False,
              "fmus": [{"id": comp.name, "name": comp.name, "path": str(comp.source),
                        "initialization": dict(comp.parameters)}
                       for comp in description.components],
              "connections": [{"source": {"id": s, "variable": v}, "target": t}
                              for (s, v), t in targets.items()]}
    path = folder / "cofmupy.json"
    path.write_text(json.dumps(config, indent=1))
    return path


def run_child(python: str, code: str, *args: str) -> np.ndarray:
    done = subprocess.run([python, "-c", code, *args], capture_output=True, text=True,
                          timeout=3600, cwd=tempfile.gettempdir())
    if done.returncode != 0 and not done.stdout.strip():
        raise RuntimeError(done.stderr[-3000:])
    return np.array(json.loads(done.stdout.strip().splitlines()[-1]), float)


def libcosim_angles(archive: Path, steps: int) -> np.ndarray:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_ssp_file(str(archive), step_size=round(STEP_S * 1e9))
    index = ex.slave_index_from_instance_name("Attitude")
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    series = CosimObserver.create_time_series()
    ex.add_observer(series)
    for a in ANGLES:
        series.start_time_series(index, vr[a], CosimVariableType.REAL)
    ex.step(steps)
    return np.array([series.time_series_real_samples(index, vr[a], from_step=1,
                                                     sample_count=steps)[2] for a in ANGLES])


def upstream_first_angles(archive: Path, steps: int) -> np.ndarray:
    """cofmupy's scheme by hand, with our slaves: every input 0 before initialisation; per
    step the Environment first, its new outputs handed on at once, then the Attitude and the
    Structure together with each other's outputs of the step before (Jacobi in the loop)."""
    with load_archive(archive, JACOBI) as plan:
        system, links = plan.system, plan.system.connections
        system.apply_parameters()
        for slave in system.slaves.values():
            slave.set_inputs({n: 0.0 for n, port in slave.ports().items()
                              if port.causality == "input" and port.type == "Real"})
            slave.initialize(0.0)
        rows = []
        for k in range(steps):
            for group in (["Environment"], ["Attitude", "Structure"]):
                for name in group:
                    system.slaves[name].do_step(k * STEP_S, STEP_S)
                outputs = {name: system.slaves[name].get_outputs() for name in group}
                for c in links:
                    if c.source_slave in outputs:
                        system.slaves[c.target_slave].set_inputs(
                            {c.target_variable: outputs[c.source_slave][c.source_variable]})
            rows.append([outputs["Attitude"][a] for a in ANGLES])
        return np.array(rows).T


def main(python: str) -> None:
    with tempfile.TemporaryDirectory(prefix="compare_importers_") as work:
        work = Path(work)
        archive = work / "fig19b.ssp"
        assert ssps(["export-ssp", str(FIG19B), "-o", str(archive),
                     "--set", "simulation.orbits=1", *(x for s in JACOBI for x in ("--set", s))
                     ]) == 0
        with load_archive(archive, JACOBI) as plan:
            records = plan.simulate(progress=False).records
        ours = np.array([records[f"Attitude.{a}"] for a in ANGLES])[:, 1:]
        steps = ours.shape[1]
        extract(archive, work / "extracted")
        description = parse(work / "extracted" / SSD_NAME)
        results = {
            "ecospy": run_child(python, ECOS, str(archive), description.name, str(steps)).T,
            "cofmupy": run_child(python, COFMUPY, str(cofmupy_config(description, work)),
                                 str(steps))[:, -steps:],
            "libcosim": libcosim_angles(archive, steps),
        }
        by_hand = upstream_first_angles(archive, steps)
        print(f"cofmupy against its scheme run by hand with our slaves: "
              f"{np.abs(results['cofmupy'] - by_hand).max():.3e} rad; that scheme against "
              f"our Jacobi: {np.abs(by_hand - ours).max():.3e} rad")
        scale = np.abs(ours).max()
        print(f"our Jacobi (zoh), {steps} steps of {STEP_S} s: largest |angle| {scale:.4e} rad")
        rows = {}
        for name, theirs in results.items():
            diff = np.abs(theirs - ours)
            worst = np.unravel_index(diff.argmax(), diff.shape)
            rows[name] = {"max_diff_rad": float(diff.max()),
                          "relative": float(diff.max() / scale),
                          "angle": ANGLES[worst[0]], "at_step": int(worst[1]) + 1,
                          "diff_at_step_1_rad": float(diff[:, 0].max())}
            rows[name]["documented_rad"] = DOCUMENTED_RAD[name]
            print(f"{name:9s} largest difference {diff.max():.3e} rad (docs: "
                  f"{DOCUMENTED_RAD[name]:.1e}; {diff.max() / scale:.2e} of the largest angle; "
                  f"{ANGLES[worst[0]]} at step {worst[1] + 1}); after step 1: "
                  f"{diff[:, 0].max():.3e} rad")
        print(json.dumps(rows))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/importers/bin/python")
