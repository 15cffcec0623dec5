"""An FMU's model description read as a careful FMI host reads one it did not write: bounded
in size, FMI 2.0, co-simulation, its binary for this platform present — each failure a
``NotAnFMU`` naming the member and the reason (fmpy's own errors named neither: a missing
binary said "Cannot find shared library /tmp/…", an FMI 1 file listed schema errors, a
model-exchange FMU raised an AttributeError on None).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from fmpy import platform, read_model_description, sharedLibraryExtension

# Our largest model description is 392 kB (the Structure's 588 variables, ~670 bytes each);
# 16 MiB holds ~25,000 variables, which fmpy reads in seconds and ~100 MB. A foreign FMU of
# 10^6 variables was read for 87 s and 2.4 GB before this cap.
MAX_MODEL_DESCRIPTION_BYTES = 16 * 2 ** 20
# ... and a terse one (~70 bytes a variable) 240,000 variables: at most 50,000 (~4 s), counted
# in the text before it is parsed
MAX_VARIABLES = 50_000
MD = "modelDescription.xml"


class NotAnFMU(ValueError):
    """The FMU cannot run here: the message names the member and why."""


def read(path: Path, folder: Path | None = None):
    """fmpy's ModelDescription of the FMU ``path`` (read from its extraction ``folder`` when
    given, else from the zip), checked: at most ``MAX_MODEL_DESCRIPTION_BYTES``, well-formed,
    FMI 2.0, valid against its schema, with a CoSimulation element whose binary for this
    platform is in the FMU; NotAnFMU otherwise."""
    names, text = _members(path, folder)
    count = text.count(b"<ScalarVariable")
    if count > MAX_VARIABLES:
        raise NotAnFMU(f"member {MD}: {count:,} variables, more than the {MAX_VARIABLES:,} an "
                       "FMU may have here")
    _check_version(text)
    try:
        md = read_model_description(str(folder if folder is not None else path))
    except Exception as exc:                 # fmpy's ValidationError, lxml's syntax errors
        first = str(exc).strip().splitlines()
        reason = "; ".join(line.lstrip("- ") for line in first[1:3]) if len(first) > 1 \
            else str(exc)
        raise NotAnFMU(f"member {MD} does not follow the FMI 2.0 schema ({reason})") from None
    if md.coSimulation is None:
        raise NotAnFMU(f"member {MD} has no CoSimulation element (a model-exchange FMU): "
                       "only FMI 2.0 co-simulation FMUs run here")
    binary = binary_member(md)
    if binary not in names:
        found = sorted({n.split("/")[1] for n in names
                        if n.startswith("binaries/") and n.count("/") >= 2})
        raise NotAnFMU(f"member {binary} is missing: the FMU has no binary for this platform "
                       f"(it has: {', '.join(found) or 'no binaries'})")
    return md


def binary_member(md) -> str:
    """The member of the co-simulation binary for this platform."""
    return f"binaries/{platform}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"


def _members(path: Path, folder: Path | None) -> tuple[set[str], bytes]:
    """(the FMU's member names, its model description's bytes), the size checked first."""
    if folder is not None:
        md = folder / MD
        names = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
        size = md.stat().st_size if md.is_file() else None
        _check_size(size)
        return names, md.read_bytes()
    with zipfile.ZipFile(path) as zf:
        names = {i.filename for i in zf.infolist() if not i.is_dir()}
        _check_size(zf.getinfo(MD).file_size if MD in names else None)
        return names, zf.read(MD)


def _check_size(size: int | None) -> None:
    if size is None:
        raise NotAnFMU(f"no member {MD} at the top: not an FMU")
    if size > MAX_MODEL_DESCRIPTION_BYTES:
        raise NotAnFMU(f"member {MD}: {size:,} bytes, more than the "
                       f"{MAX_MODEL_DESCRIPTION_BYTES:,} a model description may have here")


def _check_version(text: bytes) -> None:
    """NotAnFMU unless the text is well-formed XML whose root is an FMI 2.0
    ``fmiModelDescription``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise NotAnFMU(f"member {MD} is not well-formed XML ({exc})") from None
    if root.tag != "fmiModelDescription":
        raise NotAnFMU(f"member {MD}: root element {root.tag!r}, not fmiModelDescription")
    version = root.get("fmiVersion", "")
    if version != "2.0":
        major = version.split(".")[0] or "?"
        raise NotAnFMU(f"member {MD}: fmiVersion {version!r} (FMI {major}): only FMI 2.0 "
                       "co-simulation FMUs run here")
