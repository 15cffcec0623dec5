"""``ssps reproduce``: every paper and Sun scenario run, and report.md setting the paper's
numbers beside ours (sweeps, the thermally induced angles, the Sun, mesh convergence, its own
wall times)."""
