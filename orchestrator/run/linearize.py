"""``ssps linearize SCENARIO``: the linear model of a scenario's system about its equilibrium
(docs/linearization.md).

The components are constructed and initialised at t0 as the monolithic solve does (the
Attitude at the scenario's angles, at rest; the Structure at its static equilibrium there),
and every component that offers ``linear_model()`` gives its own about that point
(``components.linear``). This module only joins them by the system's connections: the
continuous ones first (the algebraic loop of the coupling torque and the attitude's
acceleration solved once), then — when a component is sampled (a controller with a sample
period) — the continuous part held and sampled at its period (zero-order hold) and joined
with it. A component without a linear model must be a source (the Environment): what it
feeds becomes an input of the model (δT); a linear input that nothing feeds is one too (the
attitude's external torque); the other inputs are held (the orbit rate).
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import scipy.io
import scipy.linalg

from components.coupled.monolithic import MonolithicSolver
from components.linear import LinearModel
from components.structure.linear import dof_names
from components.structure.modes import energy_shares
from orchestrator.safety import atomic
from orchestrator.safety.errors import BadInput
from orchestrator.safety.folders import check_writable, claimed
from orchestrator.scenario.file import load

_RATES = ("roll_rate0", "pitch_rate0", "yaw_rate0")


def join(models: list[LinearModel], links: list[tuple[str, str]],
         inputs: dict[str, list[str]] | None = None) -> LinearModel:
    """The models, their states, inputs and outputs named ``"component.port"``, joined by
    ``links`` (output, input): u = L y + E v, y = C x + D u solved for y (the algebraic
    loops; ValueError when singular). ``inputs``: {input of the result: the inputs it
    feeds}; without it every input no link feeds is an input of the result. Every output
    stays an output. All models continuous, or all sampled at one period."""
    periods = {m.dt for m in models}
    if len(periods) > 1:
        raise ValueError(f"join: models of different periods {sorted(periods)} s")
    a, b, c, d = (_diagonal([getattr(m, k) for m in models]) for k in "ABCD")
    states = sum((m.states for m in models), ())
    ins, outs = sum((m.inputs for m in models), ()), sum((m.outputs for m in models), ())
    where_in, where_out = {n: i for i, n in enumerate(ins)}, {n: i for i, n in enumerate(outs)}
    fed = np.zeros((len(ins), len(outs)))
    for source, target in links:
        fed[where_in[target], where_out[source]] = 1.0
    if inputs is None:
        linked = set(t for _, t in links)
        inputs = {n: [n] for n in ins if n not in linked}
    given = np.zeros((len(ins), len(inputs)))
    for k, targets in enumerate(inputs.values()):
        for target in targets:
            given[where_in[target], k] = 1.0
    try:
        w = np.linalg.solve(np.eye(len(outs)) - d @ fed, np.hstack([c, d @ given]))
    except np.linalg.LinAlgError:
        raise ValueError("join: the algebraic loop of the connections is singular") from None
    wc, wde = w[:, :c.shape[1]], w[:, c.shape[1]:]
    u0 = np.concatenate([m.u0 for m in models])
    first = [where_in[t[0]] for t in inputs.values()]
    return LinearModel(a + b @ fed @ wc, b @ (fed @ wde + given), wc, wde, states,
                       tuple(inputs), outs, models[0].dt,
                       np.concatenate([m.x0 for m in models]), u0[first], np.concatenate([m.y0 for m in models]),
                       np.concatenate([m.dx0 for m in models]))


def system_model(components: dict, links: list[tuple[str, str]]) -> LinearModel:
    """The linear model of ``components`` ({name: component, initialised}) joined by ``links``
    ("A.output", "B.input") (module docstring): every output of the linearised components;
    inputs the linear inputs nothing linear feeds — under the name of the source output that
    feeds them, if any. ValueError when a component without a linear model reads one with."""
    models = {n: named(c.linear_model(), n) for n, c in components.items()
              if hasattr(c, "linear_model")}
    if not models:
        raise ValueError("no component of the system has a linear model")
    for source, target in links:
        reader = _component(target)
        if _component(source) in models and reader not in models:
            raise ValueError(f"{reader} has no linear model but reads {source}: the system "
                             "cannot be linearised")
    ins = {i for m in models.values() for i in m.inputs}
    outs = {o for m in models.values() for o in m.outputs}
    inner = [(s, t) for s, t in links if s in outs and t in ins]
    fed = {t for _, t in inner}
    outer: dict[str, list[str]] = {}
    for source, target in links:
        if target in ins and target not in fed:
            outer.setdefault(source, []).append(target)
    taken = {t for targets in outer.values() for t in targets}
    outer |= {i: [i] for m in models.values() for i in m.inputs
              if i not in fed and i not in taken}
    continuous = {n for n, m in models.items() if not m.dt}
    within = [(s, t) for s, t in inner
              if _component(s) in continuous and _component(t) in continuous]
    if len(continuous) == len(models):
        return join(list(models.values()), within, outer)
    periods = {m.dt for m in models.values() if m.dt}
    if len(periods) > 1:
        raise ValueError(f"sampled components of different periods {sorted(periods)} s")
    parts = [models[n] for n in models if n not in continuous]
    if continuous:
        plant = join([models[n] for n in models if n in continuous], within)
        parts.insert(0, plant.discretized(periods.pop()))
    return join(parts, [link for link in inner if link not in within], outer)


def _component(endpoint: str) -> str:
    return endpoint.partition(".")[0]


def select(model: LinearModel, outputs: list[str]) -> LinearModel:
    """The model with only ``outputs`` (in that order); KeyError naming an unknown one."""
    index = {n: i for i, n in enumerate(model.outputs)}
    missing = [n for n in outputs if n not in index]
    if missing:
        raise KeyError(f"no output {missing[0]!r} in the linear model (outputs: "
                       f"{', '.join(model.outputs[:12])}, …)")
    rows = [index[n] for n in outputs]
    return replace(model, C=model.C[rows], D=model.D[rows], outputs=tuple(outputs),
                   y0=model.y0[rows])


def named(model: LinearModel, component: str) -> LinearModel:
    """``model`` with its names prefixed by ``component.``."""
    prefix = lambda names: tuple(f"{component}.{n}" for n in names)
    return replace(model, states=prefix(model.states), inputs=prefix(model.inputs),
                   outputs=prefix(model.outputs))


def _diagonal(blocks: list[np.ndarray]) -> np.ndarray:
    rows, cols = sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks)
    out, i, j = np.zeros((rows, cols)), 0, 0
    for block in blocks:
        out[i:i + block.shape[0], j:j + block.shape[1]] = block
        i, j = i + block.shape[0], j + block.shape[1]
    return out


# ---------------------------------------------------------------- a scenario's system

EQUILIBRIUM_TOLERANCE = 1e-6   # [rad]: how far the start may be from the equilibrium


@dataclass
class Linearization:
    """A scenario's linear ``model`` (the chosen outputs), the ``system`` it was chosen from
    (every output) and the initialised ``components`` it was taken from."""

    model: LinearModel
    system: LinearModel
    components: dict


def operating_point(scenario) -> tuple[dict, list[tuple[str, str]]]:
    """The scenario's components constructed at rest (Euler-angle rates 0: the initial rates
    of Table 2 are a disturbance of the equilibrium, not part of it) and initialised at t0
    together (``MonolithicSolver.initialize``), and the system's links."""
    description = scenario.structure()
    components = {}
    for name, element in description.elements.items():
        if element.entry is None:
            raise BadInput(f"{scenario.path}: system.components.{name}: an FMU file has "
                                "no linear model; only registered components are linearised")
        parameters = element.parameters | {k: 0.0 for k in _RATES if k in element.parameters}
        components[name] = element.entry.component(**parameters)
    links = [(c.source, c.target) for c in description.connections]
    try:
        MonolithicSolver(components, links).initialize(0.0)
    except ValueError as exc:
        raise BadInput(f"{scenario.path}: {exc}") from None
    return components, links


def linearize(scenario, nodes: list[tuple[int, int]] | None = None,
              outputs: tuple[str, ...] = ()) -> Linearization:
    """The linear model of a simulate ``scenario``'s system about its start at rest, with
    the outputs: the rigid body's Euler angles and rates, the panel's w and tension at
    ``nodes`` (default: the centre, a corner and the middle of two edges), every output of
    the other linearised components (a controller's torque) and ``outputs`` by name.
    BadInput if the start is not an equilibrium (``EQUILIBRIUM_TOLERANCE``)."""
    components, links = operating_point(scenario)
    try:
        system = system_model(components, links)
    except ValueError as exc:
        raise BadInput(f"{scenario.path}: {exc}") from None
    chosen = default_outputs(components, system, nodes) + [o for o in outputs]
    try:
        model = select(system, list(dict.fromkeys(chosen)))
    except KeyError as exc:
        raise BadInput(f"{scenario.path}: --output: {exc.args[0]}") from None
    offset = angle_offset(system, components)
    if offset > EQUILIBRIUM_TOLERANCE:
        raise BadInput(f"{scenario.path}: the start is not an equilibrium: its "
                            f"equilibrium is {offset:.3g} rad away (set the initial angles "
                            "there, system.parameters)")
    return Linearization(model, system, components)


def _role(components: dict, role: str) -> str | None:
    return next((n for n, c in components.items()
                 if getattr(c, "coupling_role", None) == role), None)


def default_outputs(components: dict, system: LinearModel,
                    nodes: list[tuple[int, int]] | None) -> list[str]:
    """The outputs ``linearize`` gives by default (its docstring)."""
    body, panel = _role(components, "rigid_body"), _role(components, "panel")
    chosen = [f"{body}.{a}{s}" for s in ("", "_rate") for a in ("roll", "pitch", "yaw")]
    if panel is not None:
        nx, ny = components[panel].dynamics.model.tethers.stiffness.shape
        nodes = nodes or [(nx // 2, ny // 2), (0, 0), (nx // 2, 0), (0, ny // 2)]
        for i, j in nodes:
            if not (0 <= i < nx and 0 <= j < ny):
                raise BadInput(f"--node {i},{j}: not a tether node (0..{nx - 1}, "
                                    f"0..{ny - 1})")
        chosen += [f"{panel}.{q}[{i},{j}]" for q in ("w", "tension") for i, j in nodes]
    core = {body, panel}
    return chosen + [o for o in system.outputs if _component(o) not in core]


def angle_offset(system: LinearModel, components: dict) -> float:
    """max |Δθ| [rad]: how far the equilibrium of the linear model is from its operating
    point, x_eq = −A⁻¹ dx0 (continuous) or (I − A)⁻¹ dx0 (sampled)."""
    body = _role(components, "rigid_body")
    matrix = system.A if not system.dt else np.eye(len(system.states)) - system.A
    rhs = -system.dx0 if not system.dt else system.dx0
    shift = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    rows = [system.states.index(f"{body}.{a}") for a in ("roll", "pitch", "yaw")]
    return float(np.max(np.abs(shift[rows])))


# ---------------------------------------------------------------- poles and files

def poles(lin: Linearization, outputs: list[str] | None = None) -> list[dict]:
    """Every pole of the model as continuous-time s [1/s] (a sampled model's ln z / T), one
    per complex pair, slowest first: frequency [Hz], damping ratio −Re s / |s| [1], and the
    mode's label and kinetic-energy shares (``structure.modes.energy_shares``) when the
    system has the panel and the rigid body; with ``outputs`` (names of the system's), its
    ``shape`` C φ there too (complex, for a modal filter; not JSON)."""
    model = lin.system
    z, vectors = np.linalg.eig(model.A)
    s = np.log(z.astype(complex)) / model.dt if model.dt else z
    keep = [k for k in np.argsort(np.abs(s)) if s[k].imag >= 0.0]
    share_of = _sharer(lin)
    rows = [model.outputs.index(o) for o in outputs or ()]
    out = []
    for k in keep:
        entry = {"frequency_Hz": float(abs(s[k].imag) / (2.0 * np.pi)),
                 "natural_frequency_rad_s": float(abs(s[k])),
                 "damping_ratio": float(-s[k].real / abs(s[k])) if s[k] else 0.0,
                 "real_rad_s": float(s[k].real), "imag_rad_s": float(s[k].imag)}
        if share_of is not None:
            entry["shares"], entry["label"] = share_of(vectors[:, k])
        if rows:
            entry["shape"] = model.C[rows] @ vectors[:, k]
        out.append(entry)
    return out


def _sharer(lin: Linearization):
    """vector ↦ (shares, label) of a state vector's positions in Eq. (2)'s order, or None."""
    body, panel = _role(lin.components, "rigid_body"), _role(lin.components, "panel")
    if body is None or panel is None:
        return None
    states = {name: k for k, name in enumerate(lin.system.states)}
    dynamics = lin.components[panel].dynamics
    rows = ([states[f"{body}.{a}"] for a in ("roll", "pitch", "yaw")]
            + [states[f"{panel}.{n}"] for n in dof_names(dynamics)])
    return lambda v: energy_shares(dynamics.model, v[rows])


def arrays(model: LinearModel) -> dict[str, np.ndarray]:
    """The model as arrays only (names as unicode string arrays): what the .npz holds."""
    return {"A": model.A, "B": model.B, "C": model.C, "D": model.D,
            "dt": np.array(model.dt), "states": np.array(model.states, dtype=str),
            "inputs": np.array(model.inputs, dtype=str),
            "outputs": np.array(model.outputs, dtype=str), "x0": model.x0, "u0": model.u0,
            "y0": model.y0}


def write(lin: Linearization, out_dir, summary: dict) -> None:
    """linear_model.npz (``arrays``; np.load(..., allow_pickle=False)), linear_model.mat (the
    same, names as cell arrays of strings: scipy.io.savemat), poles.csv and
    linearization.json (``summary``), each file whole."""
    out_dir = Path(out_dir)
    data = arrays(lin.model)
    atomic.write_with(out_dir / "linear_model.npz", lambda f: np.savez_compressed(f, **data))
    mat = {k: (np.array(list(v), dtype=object) if v.dtype.kind == "U" else v)
           for k, v in data.items()}
    atomic.write_with(out_dir / "linear_model.mat", lambda f: scipy.io.savemat(f, mat))
    with atomic.replacing(out_dir / "poles.csv") as f:
        writer = csv.writer(f)
        shares = ("roll", "pitch", "yaw", "panel")
        writer.writerow(["frequency_Hz", "damping_ratio", "real_rad_s", "imag_rad_s", "label",
                         *(f"share_{s}" for s in shares)])
        for p in summary["poles"]:
            writer.writerow([repr(p["frequency_Hz"]), repr(p["damping_ratio"]),
                             repr(p["real_rad_s"]), repr(p["imag_rad_s"]), p.get("label", ""),
                             *(repr(p["shares"][s]) if "shares" in p else "" for s in shares)])
    atomic.write_json(out_dir / "linearization.json", summary)


def load_state_space(path):
    """The model of a linear_model.npz as a ``control.StateSpace`` (python-control, if
    installed: ImportError otherwise), its states, inputs and outputs named — "A.b" as
    "A_b", since python-control keeps the dot for its own subsystems."""
    import control                # optional: python-control where it is installed

    def names(key):
        return [str(n).replace(".", "_") for n in f[key]]

    with np.load(path, allow_pickle=False) as f:
        return control.ss(f["A"], f["B"], f["C"], f["D"], float(f["dt"]),
                          states=names("states"), inputs=names("inputs"),
                          outputs=names("outputs"))


def command(scenario_path, out, overrides, nodes, outputs) -> int:
    """``ssps linearize``: the model of the scenario into ``out`` (default
    results/<name>_linear); exit status 0."""
    scenario = load(scenario_path, overrides)
    if scenario.kind != "simulate":
        raise BadInput(f"{scenario.path}: scenario.kind = {scenario.kind!r}: linearize "
                            "takes a simulate scenario (its system and its start)")
    out = Path(out) if out else Path("results") / f"{scenario.name}_linear"
    check_writable(out)
    lin = linearize(scenario, nodes, tuple(outputs))
    summary = {"scenario": scenario.name, "file": str(scenario.path), "dt_s": lin.model.dt,
               "states": len(lin.model.states), "inputs": list(lin.model.inputs),
               "outputs": list(lin.model.outputs),
               "equilibrium_offset_rad": angle_offset(lin.system, lin.components),
               "poles": poles(lin)}
    with claimed(out):
        write(lin, out, summary)
    print(f"ssps: {scenario.name}: linear model ({len(lin.model.states)} states, "
          f"{len(lin.model.inputs)} inputs, {len(lin.model.outputs)} outputs) in {out}")
    return 0


def response(model: LinearModel, u: np.ndarray, h: float | None = None) -> np.ndarray:
    """The outputs (k + 1, p) [deviations] of ``model`` from rest under the input samples
    ``u`` (k + 1, m) every ``h`` [s]: a sampled model's recursion (h its period), a
    continuous one's trapezoidal rule — the Newmark average acceleration every component
    steps with, exactly, on a linear system (docs/linearization.md §4)."""
    u = np.asarray(u, float)
    n = len(model.states)
    x, states = np.zeros(n), [np.zeros(n)]
    if model.dt:
        for k in range(len(u) - 1):
            x = model.A @ x + model.B @ u[k]
            states.append(x)
    else:
        left = np.eye(n) - 0.5 * h * model.A
        lu = scipy.linalg.lu_factor(left)
        right = np.eye(n) + 0.5 * h * model.A
        for k in range(len(u) - 1):
            x = scipy.linalg.lu_solve(lu, right @ x + 0.5 * h * model.B @ (u[k] + u[k + 1]))
            states.append(x)
    return np.array(states) @ model.C.T + u @ model.D.T
