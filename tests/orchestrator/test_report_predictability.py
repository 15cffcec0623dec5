"""The report's predictability section against an ensemble whose answer is known: members of
a saddle beside an oscillation (the spread grows as sinh λt), and a 'co-simulated' run that
differs from member 0 by a known drift."""
from __future__ import annotations

import csv

import numpy as np

from orchestrator.report import predictability as report
from orchestrator.report.markdown import fmt
from orchestrator.results.histories import History
from orchestrator.run import ensemble

PERIOD, LAM = 5000.0, 2.0 / 5000.0          # [s], [1/s]: 2 per orbit
NUDGES = np.array([0.0, 1.0, -0.4, 0.7])


def members(t: np.ndarray) -> np.ndarray:
    """(m, n, 3): roll, pitch, yaw = a cos ωt + z 3e-8 sinh(λt) (pitch: 6e-8, yaw: none)."""
    base = 1e-2 * np.cos(2 * np.pi * t / 3000.0)
    growth = 3e-8 * np.sinh(LAM * t)
    return np.stack([np.column_stack([base + z * growth, base + 2 * z * growth, base])
                     for z in NUDGES])


def test_the_section_sets_deterministic_numbers_beside_distributions(tmp_path):
    t = np.arange(0.0, 6 * PERIOD + 1.0, 10.0)
    x = members(t)
    name = "toy_ensemble"
    (tmp_path / name).mkdir()
    entry = {"members": 4, "seed": 1, "relative": {"toy.rate": 1e-3}, "absolute": {},
             "fraction": 0.1, "nudged": [], "failed": [], "finished": 4, "orbit_s": PERIOD,
             "complete": True, "angles": ensemble.analyse((t, x), PERIOD, 0.1)}
    ensemble.write(entry, [History(t, m) for m in x], tmp_path / name, "toy")
    paper = "toy_paper"
    report.ENSEMBLE_OF[name] = paper
    (tmp_path / paper).mkdir()
    drift = 1e-12 * t / PERIOD                 # the 'co-simulation' against member 0
    with open(tmp_path / paper / "timeseries.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time_s", "Attitude.roll", "Attitude.pitch", "Attitude.yaw"])
        w.writerows([[repr(float(a)), *(repr(float(v + d)) for v in row)]
                     for a, row, d in zip(t, x[0], drift)])
    try:
        lines = report.section({paper: {"ensemble": entry}}, {name: (None, {"ensemble": entry})},
                               tmp_path)
    finally:
        del report.ENSEMBLE_OF[name]
    text = "\n".join(lines)
    angles = entry["angles"]
    horizon = angles["roll"]["horizon_s"]
    assert horizon is not None and angles["yaw"]["horizon_s"] is None
    # pitch grows twice as fast in size, so it crosses first: the predictable window
    earliest = min(angles["roll"]["horizon_s"], angles["pitch"]["horizon_s"])
    within = np.abs(x[0, t <= horizon, 0]).max()
    row = next(line for line in lines if line.startswith("| roll | "))
    assert f"| {fmt(float(within))} ± " in row, row
    dist = angles["roll"]["max_abs_rad"]
    assert f"{fmt(dist['median'])} [{fmt(dist['min'])}, {fmt(dist['max'])}]" in row
    assert f"at most {fmt(float(drift[t <= earliest].max()))} rad apart within the " \
        f"predictable window ({earliest / PERIOD:.3g} orbits)" in text
    assert f"| {paper} | 4 | " in text and f"| {name} | 4 | " in text
    assert f"![{name} predictability]({name}/predictability.png)" in text


def test_a_run_alone_has_no_predictability_line():
    assert report.twin_lines({"simulate": {}}) == []
    assert report.twin_lines({"ensemble": {"angles": None}}) == []
