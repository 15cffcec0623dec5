"""Caps that fit the machine: how long a run, how many sweep points, how large a mesh and how
long a text a scenario may ask for, each with the reason for its value.

The machine: 2 cores shared with other work and 24 GiB of memory. A scenario over a cap is bad
input (``BadInput``: exit 2, nothing written) whose message gives the estimate that broke
it. The archive limits are in ``orchestrator.safety.archive``, the numeric ranges beside the ports
(``components.ports``) and the keys (``orchestrator.scenario.file``).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from components.structure.mesh import dof_count
from components.structure.params import StructureParams

MIB, GIB = 2 ** 20, 2 ** 30


def physical_memory() -> int:
    """The memory this process may use [bytes]: the machine's, or its cgroup's if lower."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
    except OSError:
        return total
    return min(total, int(limit)) if limit.isdigit() else total


# One run (or one sweep point) may take a third of the memory: a sweep's two workers then
# hold two thirds and the rest of the machine keeps the last (8 GiB each on this machine).
MEMORY_BUDGET = physical_memory() // 3

# Communication steps of one simulation: ~25 minutes at the 700 steps/s of the fig19b
# co-simulation on this machine (the paper's longest run is 11,340 steps), and ~5 GB of
# records. The master keeps every scalar output, the step's residuals and interface defects
# as Python objects: 4.3 kB a step measured on the default system (36 scalars, the fields
# every 12 steps; peak RSS of 568 against 16,463 steps).
MAX_STEPS = 1_000_000
BYTES_PER_STEP = 5_000          # recorded per step besides the fields [bytes], rounded up

# Points of a sweep or a grid: a modes point takes 0.1-0.5 s, so 10,000 points are ~15 min
# on the two workers; their validation (a scenario each) takes ~10 s. A 10^7-point grid spent
# 120 s and 2.9 GB validating before this cap.
MAX_SWEEP_POINTS = 10_000

# Members of an ensemble: each is a whole run (fig19b's co-simulation, ~10 s: 1000 members
# are ~1.5 h on two workers) and keeps its Euler angles (~270 kB for 10 orbits at 5 s).
MAX_MEMBERS = 1000

# Text: any string key at most PATH_MAX (4096, the longest path Linux opens); the description,
# a figure's title line, at most 500 (matplotlib lays a title out glyph by glyph: a 200 kB one
# took 5.6 GB and 5 MB hung); a scenario file at most 1 MiB (ours are < 1 kB, a 10^4-value
# sweep is ~200 kB).
MAX_TEXT_CHARS = 4096
MAX_DESCRIPTION_CHARS = 500
MAX_SCENARIO_BYTES = 1 * MIB

# Components of one system: each FMU is extracted (at most archive.FMU_LIMITS, 256 MiB) and
# instantiated in this process; 32 keep that within 8 GiB of /tmp. The paper's system has 3.
MAX_COMPONENTS = 32

# The statics' memory per panel DOF [bytes]: the sparse LDLᵀ factor and ARPACK's vectors
# (benchmarks/bench_scale.py: 10.4 kB per DOF at 41k DOFs, 11 kB at 107k, the fill per DOF
# growing as n^0.28), and the interpreter with numpy and scipy loaded.
STATIC_BYTES_PER_DOF = 16_000
BASE_BYTES = 256 * MIB


def structure_bytes(params: StructureParams, dynamic: bool) -> int:
    """Estimated peak memory [bytes] of the Structure of ``params``: its equilibrium and modes,
    and (``dynamic``) its time step: the step matrix's responses to a pull at each of the m
    tethers, for all of them slack and all taut, (m + 4) × n each, two more while one is
    built (4 × 8 × 1.25 bytes a term with a quarter for the rest, measured 115 MB against
    102 MB at n = 2,697, m = 899), and six band matrices n × w, w ≈ 3 DOFs per node of the
    shorter side (9 when pinned)."""
    n = dof_count(params)
    estimate = BASE_BYTES + STATIC_BYTES_PER_DOF * n
    if dynamic:
        m = (params.nx + 1) * (params.ny + 1)
        per_node = 3 if params.joints == "continuous" else 9
        width = per_node * (min(params.nx, params.ny) * params.elements_per_subpanel + 2)
        estimate += 40 * (m + 4) * n + 48 * n * width + 16 * m * m
    return estimate


# Panel DOFs: the statics' sparse factorization is measured up to 107k DOFs (above); beyond,
# the estimate is extrapolated and, on an elongated mesh (panel.nx = 10000: 450k DOFs), the
# symmetric LDLᵀ failed after 53 s and the inertia's dense fallback asked for 1.5 TiB.
MAX_DOFS = 200_000


def structure_complaint(params: StructureParams, dynamic: bool) -> str | None:
    """Why the Structure of ``params`` does not fit in ``MEMORY_BUDGET``, or has more than
    ``MAX_DOFS``, or None."""
    n, need = dof_count(params), structure_bytes(params, dynamic)
    mesh = f"the {params.nx} x {params.ny} panel of {params.elements_per_subpanel}² elements"
    if need > MEMORY_BUDGET:
        return (f"{mesh} per sub-panel ({n:,} DOFs) needs ~{need / GIB:.1f} GiB "
                f"{'to simulate' if dynamic else 'for its equilibrium and modes'}, more than "
                f"the {MEMORY_BUDGET / GIB:.1f} GiB a run may take on this machine")
    if n > MAX_DOFS:
        return (f"{mesh} per sub-panel has {n:,} DOFs, more than the {MAX_DOFS:,} its solves "
                "are measured to hold on this machine")
    return None


def run_complaint(steps: int, fields_every: int, field_values: int) -> str | None:
    """Why a simulation of ``steps`` steps recording ``field_values`` field outputs (w and
    tension per tether node) every ``fields_every`` steps is beyond the machine, or None."""
    if steps > MAX_STEPS:
        return f"{steps:.3g} steps, more than the {MAX_STEPS:,} one run may take"
    need = steps * (BYTES_PER_STEP + 8 * field_values / fields_every)
    if need > MEMORY_BUDGET:
        return (f"{steps:,} steps recording {field_values:,} field values every "
                f"{fields_every} steps need ~{need / GIB:.1f} GiB, more than the "
                f"{MEMORY_BUDGET / GIB:.1f} GiB a run may take")
    return None


def components_complaint(count: int) -> str | None:
    """Why a system of ``count`` components is too large, or None."""
    if count <= MAX_COMPONENTS:
        return None
    return f"{count} components, more than the {MAX_COMPONENTS} a system may have"


# The Thermal's periodic initial state integrates orbit after orbit (2-4 at LEO, at most 200)
# at its sub-step, every node at every sub-step: ~5 µs a node-step (measured 4.8-6 µs from 20
# to 1000 nodes; 12 µs at the default 4); 10^7 node-steps are ~50 s an orbit.
MAX_THERMAL_NODE_STEPS_PER_ORBIT = 10_000_000
SECONDS_PER_THERMAL_NODE_STEP = 5e-6


def thermal_complaint(core_layers: int, max_substep: float, period: float) -> str | None:
    """Why one orbit of the Thermal's periodic initial state — ``period`` / ``max_substep``
    sub-steps of ``core_layers`` + 2 nodes — is too long, or None."""
    substeps = math.ceil(period / max_substep)
    work = substeps * (core_layers + 2)
    if work <= MAX_THERMAL_NODE_STEPS_PER_ORBIT:
        return None
    return (f"its periodic initial state integrates {substeps:,} sub-steps of {core_layers + 2} "
            f"nodes an orbit ({period:.6g} s / max_substep = {max_substep!r} s), "
            f"~{work * SECONDS_PER_THERMAL_NODE_STEP:.0f} s an orbit for 2 to 200 orbits: more "
            f"than the {MAX_THERMAL_NODE_STEPS_PER_ORBIT:,} node-steps an orbit may take; "
            "give a longer max_substep, fewer core_layers or initial_temperatures = 'steady'")
