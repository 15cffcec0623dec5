"""Mesh convergence (issue 5): the first frequencies and the max tether tension at LEO with the
default (Table 1) tethers as the plate mesh is refined, ``elements_per_subpanel`` = e, tethers
still at the sub-panel corners. Undamped modes (the paper's definition), δT = 0. Then the
dynamics of the main job at e = 2 beside e = 1 over the predictable window
(``mesh_dynamics``)."""
from __future__ import annotations

from pathlib import Path

from components.structure.equilibrium import solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.modes import natural_modes
from components.orbit import DEFAULT_ALTITUDE, CircularOrbit
from components.structure.params import StructureParams
from orchestrator.report import mesh_dynamics
from orchestrator.results.labels import NAMED, labelled_frequencies
from orchestrator.scenario.file import Scenario

MODE_COUNT = 20                # enough to hold yaw, pitch, roll and two bending modes


def mesh_convergence(e_values=(1, 2, 4), params: StructureParams | None = None,
                     altitude: float = DEFAULT_ALTITUDE) -> list[dict]:
    """One row per e: {"e", "n_dofs", "yaw", "pitch", "roll", "bending1", "bending2" [Hz],
    "max_tension_N"}; a name not found among the lowest modes is None."""
    base = params or StructureParams()
    rate = CircularOrbit.from_altitude(altitude).rate
    rows = []
    for e in e_values:
        model = FloatingFrameModel(base.with_(elements_per_subpanel=int(e)), rate)
        eq = solve_equilibrium(model)
        modes = natural_modes(model, eq, "undamped", MODE_COUNT)
        named = labelled_frequencies([m.to_dict() for m in modes])
        rows.append({"e": int(e), "n_dofs": model.n_dofs,
                     **{name: named.get(name) for name in NAMED},
                     "max_tension_N": eq.summary()["max_tension_N"]})
    return rows


def render_convergence(rows: list[dict]) -> list[str]:
    """Markdown lines: the table, then the change of each column from the previous e."""
    cols = (*NAMED, "max_tension_N")
    head = ["e", "DOFs", *(f"{c} [Hz]" for c in NAMED), "max tension [N]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["e"]), str(r["n_dofs"])] + [_num(r[c]) for c in cols]
        lines.append("| " + " | ".join(cells) + " |")
    if len(rows) > 1:
        lines += ["", "Relative change from the previous mesh:", "",
                  "| e | " + " | ".join(cols) + " |", "|" + "---|" * (len(cols) + 1)]
        for prev, r in zip(rows, rows[1:]):
            lines.append(f"| {prev['e']} → {r['e']} | " + " | ".join(
                _change(prev[c], r[c]) for c in cols) + " |")
    return lines


def convergence_section(main_job: Scenario | None = None, out: Path | None = None,
                        e_values=(1, 2, 4)) -> list[str]:
    """The ``ssps reproduce`` report section: the statics at ``e_values``, then — given the
    main job's scenario and the report's folder ``out`` where it ran — its dynamics at e = 2
    beside it (``mesh_dynamics``)."""
    lines = ["## Mesh convergence", "",
             f"LEO ({DEFAULT_ALTITUDE / 1e3:g} km), Table 1 tethers, δT = 0, undamped modes; each "
             "sub-panel split into e × e plate elements, tethers at the sub-panel corners "
             "(`orchestrator/report/convergence.py`).", ""]
    try:
        lines += render_convergence(mesh_convergence(e_values)) + [""]
    except Exception as exc:          # the report still gets written
        lines += [f"**Failed:** {type(exc).__name__}: {exc}", ""]
    return lines + (mesh_dynamics.section(main_job, out) if main_job is not None else [])


def _num(v) -> str:
    return "—" if v is None else f"{v:.5g}"


def _change(a, b) -> str:
    if a is None or b is None or a == 0:
        return "—"
    return f"{b / a - 1:+.2e}"
