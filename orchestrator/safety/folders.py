"""The results folder of a run: checked writable before any work is done, then created and
claimed with a lock file, so that two runs never write into one folder.

The lock is an ``flock`` on ``.ssps.lock`` in the folder, which the kernel releases when its
process ends however it ends (kill -9 included: a stale lock cannot block the next run). The
file holds the owner's pid for the message, and is removed when the run ends; a run that
locked a file just removed opens the new one again. It is opened without following a link
and must be a regular file: a ``.ssps.lock`` linked to another file made the run truncate
that file and write its pid there; a FIFO or a folder of that name is bad input too.

``clear_outputs`` removes what an earlier run wrote, refusing (bad input, before any work) a
name that is not a file: a folder ``summary.json`` failed the run after all its work.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import stat
import tempfile
from pathlib import Path
from typing import Iterable, Iterator

from orchestrator.safety.errors import BadInput, named

LOCK_NAME = ".ssps.lock"
NAME_MAX = 255           # bytes of one path component (Linux)


def check_writable(path: Path, option: str = "--out", outputs: Iterable[str] = ()) -> None:
    """BadInput unless ``path`` is, or can be made, a folder this process writes in:
    not under a file, not on a read-only mount, not in /proc or /sys, and holding none of
    the files ``outputs`` as something else than a file (``check_outputs``). The nearest
    existing folder is probed by creating and removing a folder in it, so nothing is left."""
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
    if existing == path:
        check_outputs(path, outputs, option)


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


def clear_outputs(folder: Path, names: Iterable[str], option: str = "--out") -> None:
    """Remove the files ``names`` an earlier run left in ``folder`` (a link is removed, not
    what it points to); BadInput, before anything is removed, for one that is not a file or
    a link (``check_outputs``)."""
    names = list(names)
    check_outputs(folder, names, option)
    for name in names:
        (folder / name).unlink(missing_ok=True)


def check_outputs(folder: Path, names: Iterable[str], option: str = "--out") -> None:
    """BadInput if ``folder`` holds one of the files ``names`` as something a run cannot
    replace (a folder, a FIFO, a device), or a ``LOCK_NAME`` that is not a regular file."""
    where = f"{option} {named(str(folder))}"
    for name in [LOCK_NAME, *names]:
        try:
            mode = os.lstat(folder / name).st_mode
        except (FileNotFoundError, NotADirectoryError):
            continue
        if name == LOCK_NAME and not stat.S_ISREG(mode):
            raise BadInput(_lock_complaint(where, _kind(mode)))
        if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
            raise BadInput(f"{where}: {name} is {_kind(mode)}, not a file: a run writes its "
                           "result there; remove it or give another folder")


def _lock_complaint(where: str, what: str) -> str:
    return (f"{where}: its lock file {LOCK_NAME} is {what}, not a regular file (as ssps makes "
            "it); remove it")


def _kind(mode: int) -> str:
    """What a file of ``mode`` is, for a message."""
    return ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
            "a symbolic link" if stat.S_ISLNK(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a file")


def _open_lock(lock: Path, where: str) -> int:
    """``lock`` opened for reading and writing, created if missing, never through a link
    (O_NOFOLLOW) nor blocking on a FIFO (O_NONBLOCK); BadInput unless it is a regular file."""
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(lock, flags, 0o644)
    except OSError as exc:
        try:
            mode = os.lstat(lock).st_mode
        except OSError:
            mode = None
        what = _kind(mode) if mode is not None else exc.strerror
        raise BadInput(_lock_complaint(where, what)) from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise BadInput(_lock_complaint(where, _kind(mode)))
    return fd


def _locked(lock: Path, where: str) -> int:
    """An open descriptor holding the flock of the regular file now at ``lock``."""
    while True:
        fd = _open_lock(lock, where)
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
