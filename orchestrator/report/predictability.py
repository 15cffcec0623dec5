"""The report's predictability (docs/predictability.md): a line per dynamics run with its
twin's exponents and horizons, and the section that sets them beside the paper's conclusion
(ii) — every run's exponent and horizon, the ensembles of ``scenarios/ensembles/`` (fig19b's
deterministic numbers within its horizon, distributions beyond), the co-simulation against
the monolithic solve over the predictable window, and what "bit for bit" holds for."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.report.markdown import EMPTY, fmt, table
from orchestrator.results.histories import read_timeseries
from orchestrator.results.records import AXES as ANGLES
from orchestrator.run import ensemble

ENSEMBLE_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "ensembles"
CONCLUSION = ("(ii) The periodic thermal input could lead to divergent tendencies of the "
              "attitude motion, especially with respect to roll and yaw angles.")
# the ensemble of a paper run: the same run with its members (and solved monolithically)
ENSEMBLE_OF = {"fig19b_ensemble": "fig19b_dynamics_leo_thermal",
               "fig22_ensemble": "fig22_dynamics_leo_pinned_thermal"}


def scenario_paths() -> list[Path]:
    return sorted(ENSEMBLE_SCENARIOS.glob("*.toml"))


def twin(scenario) -> list[str]:
    """The override that runs a simulation with its twin (``ensemble.members = 2``) unless
    it is an ensemble already, so that its summary carries its exponents and horizons."""
    alone = scenario.kind == "simulate" and scenario.values["ensemble.members"] == 1
    return ["ensemble.members=2"] if alone else []


def twin_lines(summary: dict) -> list[str]:
    """A run's predictability in one paragraph (nothing without an ``ensemble`` entry)."""
    e = summary.get("ensemble")
    if not e or not e.get("angles"):
        return []
    cells = [f"{a} λ = {_exponent(e['angles'][a])} per orbit, horizon "
             f"{_horizon(e['angles'][a])}" + (" orbits" if e["angles"][a]["horizon_orbits"]
                                              else "") for a in ANGLES]
    return [f"Predictability ({e['finished']} members, {_nudges(e)}; horizon: the spread "
            f"first beyond {e['fraction']:g} of the amplitude): " + "; ".join(cells) + ".", ""]


def section(runs: dict[str, dict], ensembles: dict[str, tuple[Any, dict]], out: Path
            ) -> list[str]:
    """The section's lines: ``runs`` {name: summary} (the paper's, the Sun's and the control
    runs, with their twins), ``ensembles`` {name: (scenario, summary)}, folders under ``out``."""
    lines = ["## Predictability: the paper's conclusion (ii)", "", f"> {CONCLUSION}", "",
             "Measured as sensitivity to the initial conditions (docs/predictability.md): each "
             "run beside its twin, or an ensemble, whose initial rates are nudged; the spread "
             "of an angle (max − min over the members) grows by e^λ an orbit over its growth "
             "window, and the *horizon* is where it first exceeds a fraction f of the angle's "
             "amplitude. Before it a number is deterministic; after it, only a distribution "
             "is. ln 10 = 2.30 per orbit; ≤ 0.1 per orbit is no growth.", ""]
    rows = [[name, e["finished"], *(_exponent(e["angles"][a]) for a in ANGLES),
             *(_horizon(e["angles"][a]) for a in ANGLES)]
            for name, e in ((n, s.get("ensemble")) for n, s in
                            [*runs.items(), *((n, s) for n, (_, s) in ensembles.items())])
            if e and e.get("angles")]
    lines += table(["run", "members", *(f"λ {a} [1/orbit]" for a in ANGLES),
                    *(f"horizon {a} [orbits]" for a in ANGLES)], rows) + [""]
    for name, (_, summary) in ensembles.items():
        lines += _ensemble_lines(name, summary, runs.get(ENSEMBLE_OF.get(name, "")), out)
    lines += ["\"Bit for bit\" holds for one machine and one build: the same inputs, kernels "
              "and libraries give the same bytes. Another machine or library that rounds one "
              "operation differently nudges a run by a few units of its last bit, which fig19b "
              "grows past its horizon in about 11–13 orbits (docs/predictability.md §2): its "
              "10-orbit maxima then agree to a few digits, not to the last.", ""]
    return lines


def _ensemble_lines(name: str, summary: dict, paper: dict | None, out: Path) -> list[str]:
    """An ensemble's numbers within its horizon (deterministic) and beyond it (distributions
    over the members), and its paper run (co-simulated) against its member 0 (monolithic)."""
    e = summary.get("ensemble") or {}
    lines = [f"### {name}", ""]
    path = out / name / ensemble.HISTORIES
    if not e.get("angles") or not path.is_file():
        return lines + [f"Not computed ({summary.get('error', 'no finished ensemble')}).", ""]
    with np.load(path, allow_pickle=False) as z:
        times, members = z["time_s"], z["euler_angles_rad"]
    period, rows = e["orbit_s"], []
    for k, a in enumerate(ANGLES):
        angle = e["angles"][a]
        before = times <= (angle["horizon_s"] if angle["horizon_s"] is not None else np.inf)
        within = np.abs(members[:, before, k]).max(axis=1)
        dist = angle["max_abs_rad"]
        rows.append([a, _horizon(angle), f"{fmt(float(within[0]))} ± "
                     f"{fmt(float(np.ptp(within)))}",
                     f"{fmt(dist['median'])} [{fmt(dist['min'])}, {fmt(dist['max'])}]"])
    lines += [f"{e['finished']} members ({_nudges(e)}, seed {e['seed']}), "
              f"{times[-1] / period:.3g} orbits. Within the horizon the largest angle is one "
              "number (± the members' spread of it); over the whole run it is a distribution "
              "(median [min, max] over the members).", ""]
    lines += table(["angle", "horizon [orbits]", "max abs(θ) within the horizon [rad]",
                    "max abs(θ) over the run [rad]"], rows) + [""]
    if paper is not None:
        lines += _cosim_lines(out / ENSEMBLE_OF[name] / "timeseries.csv", times, members[0],
                              e, period)
    figure = f"{name}/{ensemble.FIGURE}"
    if (out / figure).is_file():
        lines += [f"![{name} predictability]({figure})", ""]
    return lines


def _cosim_lines(path: Path, times: np.ndarray, monolithic: np.ndarray, e: dict,
                 period: float) -> list[str]:
    """The co-simulated paper run against the ensemble's member 0, the monolithic solve of
    the same scenario: their largest difference within the earliest horizon and after it."""
    if not path.is_file():
        return []
    cosim = read_timeseries(path)
    n = min(len(cosim.times), len(times))
    if n == 0 or not np.allclose(cosim.times[:n], times[:n], rtol=1e-9, atol=0.0):
        return []
    horizons = [e["angles"][a]["horizon_s"] for a in ANGLES if e["angles"][a]["horizon_s"]]
    end = min(horizons) if horizons else np.inf
    difference = np.abs(cosim.angles[:n] - monolithic[:n]).max(axis=1)
    within = times[:n] <= end
    window = f"{end / period:.3g} orbits" if horizons else "the whole run: no horizon"
    after = f"; after it {fmt(float(difference[~within].max()))} rad, a draw like any " \
        "member's" if (~within).any() else ""
    return [f"The co-simulation (the paper run) against the monolithic solve (member 0): at "
            f"most {fmt(float(difference[within].max()))} rad apart within the predictable "
            f"window ({window}){after}.", ""]


def _exponent(angle: dict) -> str:
    rate, error = angle["exponent_per_orbit"], angle["exponent_error_per_orbit"]
    if rate is None:
        return EMPTY
    return f"{rate:.2f}" + (f" ± {error:.2f}" if error is not None else "")


def _horizon(angle: dict) -> str:
    return "none" if angle["horizon_orbits"] is None else f"{angle['horizon_orbits']:.2f}"


def _nudges(e: dict) -> str:
    parts = [f"{k} × (1 + {v:g} z)" for k, v in e["relative"].items()]
    parts += [f"{k} + {v:g} z" for k, v in e["absolute"].items()]
    return ", ".join(parts)
