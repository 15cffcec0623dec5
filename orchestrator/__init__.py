"""The master: scenarios from TOML, runs of the analysis, results folders, the paper report.

``scenario`` validates a scenario file and maps it onto the physics inputs; ``run`` executes it
and writes ``summary.json``, CSV tables (``tables``) and PNG figures (``figures``); ``report``
reproduces the paper; ``cli`` is the ``ssps`` command.
"""
