"""Zip archives from somebody else — SSP archives and FMUs — checked and extracted bounded.

Before anything is written, from the end-of-central-directory record and the central
directory: the number of members, each member's uncompressed size and the total, the
compression ratio of each large member, its name (absolute, a drive letter, ``..``, a part
longer than NAME_MAX, a name twice, a member under a file member), its kind (a symlink, a
device or a FIFO is refused) and flags (encrypted, an unknown compression). While inflating,
the bytes are counted against the header again and the CRC is checked, so that a header
that lies about a member's size cannot get past (zipfile also stops at the declared size).
Any problem raises ``ArchiveError`` naming the archive, the member and the limit; the caller
removes its own extraction folder.

An archive that passes is only bounded, not trusted: an FMU is code, and running it runs it.
"""
from __future__ import annotations

import os
import stat
import struct
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from orchestrator.safety.errors import BadInput, MachineFailure, of_the_machine

MIB = 2 ** 20
CHUNK = MIB                    # bytes inflated at a time
NAME_MAX = 255                 # bytes of one path component (Linux)
MAX_NAME_CHARS = 1024          # of a member's whole name: its path stays within PATH_MAX
RATIO_FLOOR = MIB              # members smaller than this may compress as well as they like
METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA)


class ArchiveError(BadInput):
    """An archive over a limit or malformed: bad input, the message names the member."""


@dataclass(frozen=True)
class ZipLimits:
    """What one archive may hold: ``members`` entries, ``member_bytes`` uncompressed each
    and ``total_bytes`` in all [bytes], and members above ``RATIO_FLOOR`` compressed at most
    ``ratio`` : 1."""

    kind: str
    members: int
    member_bytes: int
    total_bytes: int
    ratio: float


# Ours: an FMU of at most 112 members, 10.7 MB uncompressed (the Structure with the compiled
# kernels it carries, its build compiling them; 84 and 5.2 MB when they were in the store),
# the largest member 1.75 MB, the highest ratio 28 : 1 (the Structure's modelDescription.xml);
# the fig19b SSP archive: 7 members, 3.2 MB.
# A C FMU with binaries for three platforms is tens of MB, a Python FMU bundling its
# packages up to a few hundred MB in thousands of files. Deflate reaches 1032 : 1 on
# repeated bytes, XML and binaries stay under 50 : 1. An SSP run extracts its archive and
# then each FMU in it: at most 512 MiB + 32 components × 256 MiB on /tmp.
SSP_LIMITS = ZipLimits("SSP archive", members=1_000, member_bytes=256 * MIB,
                       total_bytes=512 * MIB, ratio=100.0)
FMU_LIMITS = ZipLimits("FMU", members=10_000, member_bytes=128 * MIB, total_bytes=256 * MIB,
                       ratio=100.0)


def check(archive: Path, limits: ZipLimits) -> list[zipfile.ZipInfo]:
    """The members of the zip ``archive`` after every check that its headers allow;
    ArchiveError naming the first member (or the archive) that breaks one."""
    label = f"{archive}"
    try:
        with open(archive, "rb") as handle:
            declared = _declared_entries(handle)
            if declared is not None and declared > limits.members:
                raise ArchiveError(f"{label}: {declared:,} members, more than the "
                                   f"{limits.members:,} an {limits.kind} may have")
            with zipfile.ZipFile(handle) as zf:
                members = zf.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError) as exc:
        if isinstance(exc, ArchiveError):
            raise
        raise ArchiveError(f"{label}: not a readable {limits.kind} (zip) ({exc})") from None
    if len(members) > limits.members:
        raise ArchiveError(f"{label}: {len(members):,} members, more than the "
                           f"{limits.members:,} an {limits.kind} may have")
    files = {str(_path(m)) for m in members if not m.is_dir()}
    seen: set[str] = set()
    total = 0
    for member in members:
        _check_member(label, member, limits, files, seen)
        total += member.file_size
        if total > limits.total_bytes:
            raise ArchiveError(f"{label}: member {_name(member)} takes the uncompressed total "
                               f"beyond the {limits.total_bytes:,} bytes an {limits.kind} "
                               f"may hold")
    return members


def _check_member(label: str, member: zipfile.ZipInfo, limits: ZipLimits, files: set[str],
                  seen: set[str]) -> None:
    """One member's name, kind, flags and size against ``limits``."""
    name, where, pure = member.filename, f"{label}: member {_name(member)}", _path(member)
    if pure.is_absolute() or (pure.parts and ":" in pure.parts[0]):
        raise ArchiveError(f"{where} has an absolute path: refused")
    if ".." in pure.parts:
        raise ArchiveError(f"{where} escapes the extraction folder (zip slip): refused")
    if len(name) > MAX_NAME_CHARS or any(len(part.encode()) > NAME_MAX for part in pure.parts):
        raise ArchiveError(f"{where}: a name longer than {MAX_NAME_CHARS} characters or with "
                           f"a part longer than {NAME_MAX} bytes: refused")
    key = str(pure)
    if key in seen:
        raise ArchiveError(f"{where} appears twice: refused")
    seen.add(key)
    for parent in pure.parents:
        if str(parent) in files:
            raise ArchiveError(f"{where} lies under the file member {str(parent)!r}: refused")
    mode = member.external_attr >> 16
    if stat.S_IFMT(mode) not in (0, stat.S_IFREG, stat.S_IFDIR):
        kind = "a symlink" if stat.S_ISLNK(mode) else "not a regular file"
        raise ArchiveError(f"{where} is {kind}: refused")
    if member.flag_bits & 0x1:
        raise ArchiveError(f"{where} is encrypted: refused")
    if member.compress_type not in METHODS:
        raise ArchiveError(f"{where} uses compression method {member.compress_type}: refused")
    if member.file_size > limits.member_bytes:
        raise ArchiveError(f"{where}: {member.file_size:,} bytes uncompressed, more than the "
                           f"{limits.member_bytes:,} a member of an {limits.kind} may have")
    if member.file_size > RATIO_FLOOR and \
            member.file_size > limits.ratio * max(member.compress_size, 1):
        raise ArchiveError(f"{where}: compressed "
                           f"{member.file_size / max(member.compress_size, 1):.0f} : 1, more "
                           f"than the {limits.ratio:.0f} : 1 allowed (a zip bomb?)")


def check_fmu(path: Path) -> None:
    """``check`` the FMU ``path`` within ``FMU_LIMITS`` and that it has a
    modelDescription.xml at its top; ArchiveError otherwise."""
    if not any(m.filename == "modelDescription.xml" for m in check(path, FMU_LIMITS)):
        raise ArchiveError(f"{path}: no modelDescription.xml at the top: not an FMU")


def extract(archive: Path, folder: Path, limits: ZipLimits) -> None:
    """Extract the zip ``archive`` into the existing, empty ``folder`` after ``check``,
    counting the bytes as they inflate; ArchiveError naming the member otherwise (what was
    written stays in ``folder`` for the caller to remove)."""
    members = check(archive, limits)
    root = folder.resolve()
    total = 0
    with zipfile.ZipFile(archive) as zf:
        for member in members:
            target = root / _path(member)
            if member.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            total += _inflate(zf, member, target, limits, total, str(archive))


def _inflate(zf: zipfile.ZipFile, member: zipfile.ZipInfo, target: Path, limits: ZipLimits,
             before: int, label: str) -> int:
    """Write ``member`` to ``target`` (a new file, never through a link) and return its
    size, counting against its header and the archive's total (``before`` so far)."""
    where = f"{label}: member {_name(member)}"
    written = 0
    try:
        fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        with zf.open(member) as source, os.fdopen(fd, "wb") as sink:
            while chunk := source.read(CHUNK):
                written += len(chunk)
                if written > member.file_size or before + written > limits.total_bytes:
                    raise ArchiveError(f"{where} inflates beyond the {member.file_size:,} bytes "
                                       f"its header declares or the {limits.total_bytes:,} "
                                       f"bytes an {limits.kind} may hold: refused")
                sink.write(chunk)
    except (zipfile.BadZipFile, zlib.error, EOFError, NotImplementedError, RuntimeError) as exc:
        raise ArchiveError(f"{where}: corrupt ({exc})") from None
    except OSError as exc:
        if of_the_machine(exc):                 # a full disk, ulimit -f: not the archive's
            raise MachineFailure(f"{where}: cannot be extracted ({exc.strerror}): this "
                                 "machine's disk or file size limit (ulimit -f)") from None
        raise ArchiveError(f"{where}: cannot be written ({exc.strerror})") from None
    if written != member.file_size:
        raise ArchiveError(f"{where}: {written:,} bytes inflated, its header declares "
                           f"{member.file_size:,}: corrupt")
    return written


def _declared_entries(handle) -> int | None:
    """The number of members the end-of-central-directory record declares (zip64 too),
    read before zipfile parses the whole central directory; None if there is no record."""
    handle.seek(0, os.SEEK_END)
    size = handle.tell()
    span = min(size, 22 + 0xFFFF)                 # the record and the longest comment
    handle.seek(size - span)
    tail = handle.read(span)
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or len(tail) - at < 22:
        return None
    entries = struct.unpack_from("<H", tail, at + 10)[0]
    if entries == 0xFFFF and at >= 20 and tail[at - 20:at - 16] == b"PK\x06\x07":
        handle.seek(struct.unpack_from("<Q", tail, at - 12)[0])
        record = handle.read(56)
        if record[:4] == b"PK\x06\x06" and len(record) == 56:
            entries = struct.unpack_from("<Q", record, 32)[0]
    return entries


def _path(member: zipfile.ZipInfo) -> PurePosixPath:
    """The member's name as a relative path (a backslash taken as a separator)."""
    return PurePosixPath(member.filename.replace("\\", "/"))


def _name(member: zipfile.ZipInfo) -> str:
    """The member's name as a message shows it, cut to ~100 characters."""
    name = member.filename
    return repr(name) if len(name) <= 100 else f"{name[:60]!r}... ({len(name)} characters)"
