"""Result files written whole or not at all.

Each file is written to a temporary name in its own folder (``.NAME.XXXXXXXX.part``), flushed
to the disk and then renamed over its name, which a POSIX rename does in one step within a
file system: a reader, a full disk, a second Ctrl-C or a crash finds the previous file or the
new one, never half of one. A failed write removes its temporary file and raises.

A file can also be ``reserve``d: written at once at ``RESERVE_BYTES`` (or the process's file
size limit, ``ulimit -f``, if lower), so that its blocks are the run's before anything fills
the disk; ``overwrite_reserved`` later writes a text of at most that size in place, into the
blocks it holds, when a whole write no longer finds room (summary.json on a full disk).
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import resource
import tempfile
from pathlib import Path
from typing import IO, Any, Callable, Iterator

import numpy as np


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# the mode an ordinary open() would give the file (mkstemp creates it 0600)
FILE_MODE = 0o666 & ~_umask()


@contextlib.contextmanager
def replacing(path: Path, binary: bool = False) -> Iterator[IO]:
    """A file open for writing that becomes ``path`` when the block ends without an error
    (text: UTF-8, universal newlines off, as csv wants), and is removed otherwise."""
    path = Path(path)
    try:
        fd, part = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:                      # no room for a new file: name the one meant
        raise _for(exc, path) from None
    try:
        os.fchmod(fd, FILE_MODE)
        with (os.fdopen(fd, "wb") if binary else
              os.fdopen(fd, "w", encoding="utf-8", newline="")) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(part, path)
    except BaseException as exc:
        Path(part).unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.filename in (None, part):
            raise _for(exc, path) from None
        raise


def _for(exc: OSError, path: Path) -> OSError:
    """``exc`` naming ``path``, the file the failed write was for."""
    return type(exc)(exc.errno, exc.strerror, str(path))


def write_text(path: Path, text: str) -> None:
    """``path`` holds ``text`` (UTF-8), whole."""
    with replacing(path) as handle:
        handle.write(text)


def plain(value: Any) -> Any:
    """numpy scalars and arrays as plain Python for JSON (``json.dumps(..., default=plain)``)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(path: Path, data: Any, default: Callable | None = None) -> None:
    """``path`` holds ``data`` as indented JSON, whole."""
    write_text(path, json.dumps(data, indent=2, default=default) + "\n")


def write_with(path: Path, writer: Callable[[IO], None], binary: bool = True) -> None:
    """``writer(handle)`` writes ``path`` whole (a figure's savefig, numpy's savez)."""
    with replacing(path, binary) as handle:
        writer(handle)


# summary.json's reserve: a simulation's summary is ~2.5 kB, a sweep's ~0.2 kB a point
RESERVE_BYTES = 16 * 1024


def reserve_size() -> int:
    """``RESERVE_BYTES``, or the file size limit of this process if it is lower [bytes]."""
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    return RESERVE_BYTES if limit == resource.RLIM_INFINITY else min(RESERVE_BYTES, limit)


def reserve(path: Path, *texts: str) -> None:
    """``path`` holds the first of ``texts`` (UTF-8) shorter than ``reserve_size()`` bytes,
    padded with spaces to that size, whole and on the disk; OSError if none is that short
    or the disk has no room."""
    size = reserve_size()
    data = next((t.encode() for t in texts if len(t.encode()) < size), None)
    if data is None:
        raise OSError(errno.EFBIG, f"a file size limit of {size:,} bytes")
    write_with(path, lambda handle: handle.write(data.ljust(size - 1) + b"\n"))


def overwrite_reserved(path: Path, text: str) -> None:
    """Write ``text`` over the reserved ``path`` in place (padded to its size with spaces:
    it takes no new block); ValueError if it is longer than the reserve."""
    data = text.encode()
    fd = os.open(path, os.O_WRONLY | os.O_NOFOLLOW)
    try:
        size = os.fstat(fd).st_size
        if len(data) >= size:
            raise ValueError(f"{len(data):,} bytes do not fit the {size:,} reserved")
        os.pwrite(fd, data.ljust(size - 1) + b"\n", 0)
        os.fsync(fd)
    finally:
        os.close(fd)
