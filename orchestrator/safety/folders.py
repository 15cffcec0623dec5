"""The results folder of a run: checked writable before any work is done, then created and
claimed with a lock file, so that two runs never write into one folder.

The lock is an ``flock`` on ``.ssps.lock`` in the folder, which the kernel releases when its
process ends however it ends (kill -9 included: a stale lock cannot block the next run). The
file holds the owner's pid for the message, and is removed when the run ends; a run that
locked a file just removed opens the new one again.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from pathlib import Path
from typing import Iterator

from orchestrator.safety.errors import BadInput, named

LOCK_NAME = ".ssps.lock"
NAME_MAX = 255           # bytes of one path component (Linux)


def check_writable(path: Path, option: str = "--out") -> None:
    """BadInput unless ``path`` is, or can be made, a folder this process writes in:
    not under a file, not on a read-only mount, not in /proc or /sys. The nearest existing
    folder is probed by creating and removing a folder in it, so nothing is left."""
    where = f"{option} {named(str(path))}"
    if any(len(part.encode()) > NAME_MAX for part in path.parts):
        raise BadInput(f"{where}: a name longer than {NAME_MAX} bytes")
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        what = "exists and is not a folder" if existing == path else \
            f"lies under the file {named(str(existing))}"
        raise BadInput(f"{where}: {what}")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".ssps-probe-", dir=existing))
    except OSError as exc:
        raise BadInput(f"{where}: cannot write in {named(str(existing))} "
                       f"({exc.strerror})") from None


@contextlib.contextmanager
def claimed(path: Path, option: str = "--out") -> Iterator[Path]:
    """``path`` created (parents too) and locked for the block; BadInput, before
    anything is written, when it cannot be or another run holds it."""
    path = Path(path)
    check_writable(path, option)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"{option} {named(str(path))}: cannot be created "
                       f"({exc.strerror})") from None
    lock = path / LOCK_NAME
    fd = _locked(lock, f"{option} {named(str(path))}")
    try:
        yield path
    finally:
        lock.unlink(missing_ok=True)          # still locked: nobody else holds this file
        os.close(fd)


def _locked(lock: Path, where: str) -> int:
    """An open descriptor holding the flock of the file now at ``lock``."""
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise BadInput(f"{where}: in use by another run (pid {owner}); give "
                           "another folder or wait for it") from None
        try:
            current = os.stat(lock).st_ino
        except FileNotFoundError:
            current = None
        if current == os.fstat(fd).st_ino:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)                          # its owner removed it as we locked: again
