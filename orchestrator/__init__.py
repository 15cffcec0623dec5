"""The orchestrator: it couples the components' FMUs and records them; no physics here.

Layers, bottom to top (each imports only itself and those below: ``tests/test_architecture.py``):
``safety`` (bad input, archives, files written whole, results folders, signals, caps),
``master`` (slaves, system, exchange, algorithms, execution, observers — libcosim's roles),
``scenario`` (TOML files, schema, the component registry, the system structure as data),
``engine`` (Dask, progress bars), ``results`` (summary figures, files, figures),
``run`` (the run plan and the one folder protocol), ``ssp`` (SSP 1.0 archives → a run plan),
``report`` (``ssps reproduce``) and ``cli`` (the ``ssps`` command and its exit statuses).
See ``orchestrator/README.md`` and ``docs/architecture.md``.
"""
