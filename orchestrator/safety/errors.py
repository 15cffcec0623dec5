"""Bad input: the one error type that means "the input is wrong, nothing was run or written".

Every check of a scenario file, an ``--set`` value, an SSP archive, an FMU file, a results
folder or a scheduler address raises ``BadInput`` with a message that names the key (or the
file, the archive member, the option) and the value, cut to about 100 characters; the ``ssps``
command reports it with exit status 2 (``orchestrator.cli``).

``MachineFailure`` is the other side: the input may be fine, the machine failed it — a full
disk, the file size limit (``ulimit -f``), no memory or file descriptors left — and the
command reports it with exit status 1, without a traceback.
"""
from __future__ import annotations

import errno

from components.ports import shown


class BadInput(ValueError):
    """Bad input: the message names the dotted key (or the file) and the value."""


def named(key: str) -> str:
    """A key as a message names it: as given, cut to about 100 characters."""
    return key if len(key) <= 100 else shown(key)


class MachineFailure(RuntimeError):
    """The machine failed the run (a full disk, ``ulimit -f``, …): exit status 1."""


# errors of the machine, not of the input: no space, quota, file size limit, I/O, no memory,
# no file descriptors, a read-only file system
MACHINE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.ENOMEM,
                            errno.EMFILE, errno.ENFILE, errno.EROFS})


def of_the_machine(exc: BaseException) -> bool:
    """Whether ``exc`` is an OSError of the machine (``MACHINE_ERRNOS``)."""
    return isinstance(exc, OSError) and exc.errno in MACHINE_ERRNOS
