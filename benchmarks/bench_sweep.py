"""A modes sweep of six LEO tether diameters (Fig. 7's 4.6e-4 … 1e-2 m, modes.count = 10),
serially and on a 2-worker LocalCluster, measured in the same run; prints the speed-up
(ideal 2 on 2 cores) with and without the cluster's start and the workers' first imports.
Other processes on the machine share its cores: the load average is printed with the times.
Run by hand: python benchmarks/bench_sweep.py [elements_per_subpanel]"""
import os
import sys
import time

from orchestrator.engine import cluster as distributed
from orchestrator.report.reproduce import PAPER_SCENARIOS
from orchestrator.run.folder import _sweep_entries
from orchestrator.scenario.file import load

SCENARIO = PAPER_SCENARIOS / "fig07_diameter_sweep_leo.toml"
VALUES = "[0.0004642, 0.0006813, 0.001, 0.002154, 0.004642, 0.01]"


def timed(what: str, scenario) -> tuple[float, list]:
    started = time.perf_counter()
    points = _sweep_entries(scenario)
    wall = time.perf_counter() - started
    print(f"{what:>34s}: {wall:7.2f} s wall (load average {os.getloadavg()[0]:.1f})")
    return wall, points


if __name__ == "__main__":
    elements = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    scenario = load(SCENARIO, [f"sweep.values={VALUES}",
                               f"panel.elements_per_subpanel={elements}"])
    print(f"modes sweep, 6 tether diameters at LEO, elements_per_subpanel = {elements}")
    with distributed.Engine():
        serial, reference = timed("serial", scenario)
    started = time.perf_counter()
    with distributed.DaskEngine() as engine:
        start = time.perf_counter() - started
        print(f"{'LocalCluster start':>34s}: {start:7.2f} s")
        cold, points = timed("2 workers, first sweep", scenario)
        warm, again = timed("2 workers, second sweep", scenario)
    assert points == reference == again, "the Dask sweep must give the serial points"
    print(f"speed-up, serial / (start + first sweep): {serial / (start + cold):5.2f} (ideal 2)")
    print(f"speed-up, serial / second sweep         : {serial / warm:5.2f} (ideal 2)")
