"""The files of compiled kernels (``components.kernel_cache``): their format, and whether a
folder or file may be read at all. Standard library only.

A kernel file is ``MAGIC``, the SHA-256 of the payload and the payload (numba's pickled
compile result). A pickle runs code when it is read, so nothing is unpickled before:

- the file is a regular file (opened without following a link) owned by this user and not
  writable by anybody else, in a folder owned by this user that nobody else can write, under
  folders each owned by this user or root and writable by others only when sticky (``/tmp``):
  a cache another user could write is never read (``untrusted`` says why); an FMU's kernels
  may be root's too (``shared``: an FMU installed by root, whose code runs anyway);
- its payload's SHA-256 is the one in its header, its size within ``MAX_BYTES``: a truncated
  or corrupted file is ``Corrupt`` (the kernel cache drops it and compiles again).

Files are written to a temporary name carrying the writer's pid and renamed, so none is ever
half written; ``sweep`` removes what a killed writer left.
"""
from __future__ import annotations

import hashlib
import os
import re
import stat
from pathlib import Path

MAGIC = b"SSPSKRN1"
HEADER = len(MAGIC) + 32
MAX_BYTES = 256 * 2**20      # a kernel's compile result is ~0.05-2 MB; a bound on what is read
SUFFIX = ".nbk"
_TEMPORARY = re.compile(r"\.tmp-(\d+)-[0-9a-f]{8}$")


class Corrupt(ValueError):
    """A kernel file that is not what it says (truncated, changed, not ours)."""


def encode(payload: bytes) -> bytes:
    """The file content of ``payload``."""
    return MAGIC + hashlib.sha256(payload).digest() + payload


def decode(data: bytes) -> bytes:
    """The payload of the file content ``data``; Corrupt if its header does not match it."""
    if len(data) < HEADER or not data.startswith(MAGIC):
        raise Corrupt("not a kernel file (no header)")
    payload = data[HEADER:]
    if hashlib.sha256(payload).digest() != data[len(MAGIC):HEADER]:
        raise Corrupt("its content does not match its SHA-256 (truncated or changed)")
    return payload


def _mode_problem(path: Path, info: os.stat_result, own: bool, sticky: bool) -> str | None:
    """Why ``path`` is not safe to read from, or None: it must be this user's (``own``) or
    this user's or root's, and nobody else may write it (but in a sticky folder, with
    ``sticky``)."""
    ours = info.st_uid == os.geteuid()
    if own and not ours:
        return f"{path} is owned by uid {info.st_uid}, not by this user"
    if not ours and info.st_uid != 0:
        return f"{path} is owned by uid {info.st_uid}, neither this user nor root"
    others_write = info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
    if others_write and not (sticky and info.st_mode & stat.S_ISVTX):
        return f"{path} is writable by other users (mode {stat.filemode(info.st_mode)})"
    return None


def untrusted(folder: Path, shared: bool = False) -> str | None:
    """Why the kernel files of ``folder`` may not be read, or None when they may; ``shared``:
    root's may be read too (an FMU installed by root, whose code runs anyway). ``folder``
    is a resolved path (``os.path.realpath``): a link on the way is checked where it leads,
    and read from there."""
    folder = Path(folder)
    try:
        info = os.lstat(folder)
        if not stat.S_ISDIR(info.st_mode):
            return f"{folder} is not a folder"
        problem = _mode_problem(folder, info, own=not shared, sticky=False)
        for parent in folder.parents:
            problem = problem or _mode_problem(parent, os.lstat(parent), own=False,
                                               sticky=True)
    except OSError as error:
        return f"{folder} cannot be checked: {error.strerror or error}"
    return problem


def read(path: Path, shared: bool = False) -> bytes | None:
    """The payload of the kernel file ``path``; None if there is none. Corrupt for a file
    that is not a regular file of this user's (or root's, ``shared``), that others can write,
    is too large or whose content does not match its header. The folder is the caller's to
    check (``untrusted``)."""
    try:
        handle = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        return None
    except OSError as error:
        raise Corrupt(f"cannot be opened ({error.strerror})") from error
    with os.fdopen(handle, "rb") as file:
        info = os.fstat(file.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise Corrupt("not a regular file")
        problem = _mode_problem(path, info, own=not shared, sticky=False)
        if problem:
            raise Corrupt(problem)
        if info.st_size > MAX_BYTES:
            raise Corrupt(f"{info.st_size} bytes, over the {MAX_BYTES} a kernel may have")
        return decode(file.read(MAX_BYTES + 1))


def write(folder: Path, name: str, payload: bytes) -> None:
    """Write the kernel file ``folder/name`` whole (temporary name, then renamed), creating
    ``folder``, not its parents, for this user only; OSError (a full disk, say) leaves
    nothing behind."""
    folder.mkdir(mode=0o700, exist_ok=True)
    temporary = folder / f"{name}.tmp-{os.getpid()}-{os.urandom(4).hex()}"
    try:
        with open(temporary, "xb") as file:
            os.fchmod(file.fileno(), 0o600)
            file.write(encode(payload))
        os.replace(temporary, folder / name)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True                        # another user's process: alive
    return True


def sweep(folder: Path) -> list[Path]:
    """Remove the temporary files of writers that died (kill -9 while writing); the removed."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        match = _TEMPORARY.search(name)
        if match and not _alive(int(match.group(1))):
            try:
                os.unlink(folder / name)
                removed.append(folder / name)
            except OSError:
                pass
    return removed
