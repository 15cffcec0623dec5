"""Physics of the tethered planar space structure: plain Python on numpy and scipy, with the
time step's kernels compiled by numba.

Nothing in this package knows about FMI; ``fmus/`` exposes these classes, ``orchestrator/``
couples them.
"""
from pathlib import Path as _Path

from components.kernel_cache import renew as _renew

_renew(_Path(__file__).resolve().parent)      # before any kernel is compiled: kernel_cache.py
