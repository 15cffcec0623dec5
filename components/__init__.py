"""Physics of the tethered planar space structure: plain Python on numpy and scipy, with the
time step's kernels compiled by numba.

Nothing in this package knows about FMI; ``fmus/`` exposes these classes, ``orchestrator/``
couples them.
"""
