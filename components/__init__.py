"""Physics of the tethered planar space structure: plain Python, numpy and scipy only.

Nothing in this package knows about FMI; ``fmus/`` exposes these classes, ``orchestrator/``
couples them.
"""
