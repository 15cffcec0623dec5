"""Bad input: the one error type that means "the input is wrong, nothing was run or written".

Every check of a scenario file, an ``--set`` value, an SSP archive, an FMU file, a results
folder or a scheduler address raises ``BadInput`` with a message that names the key (or the
file, the archive member, the option) and the value, cut to about 100 characters; the ``ssps``
command reports it with exit status 2 (``orchestrator.cli``).
"""
from __future__ import annotations

from components.ports import shown


class BadInput(ValueError):
    """Bad input: the message names the dotted key (or the file) and the value."""


def named(key: str) -> str:
    """A key as a message names it: as given, cut to about 100 characters."""
    return key if len(key) <= 100 else shown(key)
