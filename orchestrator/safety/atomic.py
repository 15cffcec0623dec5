"""Result files written whole or not at all.

Each file is written to a temporary name in its own folder (``.NAME.XXXXXXXX.part``), flushed
to the disk and then renamed over its name, which a POSIX rename does in one step within a
file system: a reader, a full disk, a second Ctrl-C or a crash finds the previous file or the
new one, never half of one. A failed write removes its temporary file and raises.
"""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import IO, Any, Callable, Iterator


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
    fd, part = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        os.fchmod(fd, FILE_MODE)
        with (os.fdopen(fd, "wb") if binary else
              os.fdopen(fd, "w", encoding="utf-8", newline="")) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(part, path)
    except BaseException:
        Path(part).unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    """``path`` holds ``text`` (UTF-8), whole."""
    with replacing(path) as handle:
        handle.write(text)


def write_json(path: Path, data: Any, default: Callable | None = None) -> None:
    """``path`` holds ``data`` as indented JSON, whole."""
    write_text(path, json.dumps(data, indent=2, default=default) + "\n")


def write_with(path: Path, writer: Callable[[IO], None], binary: bool = True) -> None:
    """``writer(handle)`` writes ``path`` whole (a figure's savefig, numpy's savez)."""
    with replacing(path, binary) as handle:
        writer(handle)
