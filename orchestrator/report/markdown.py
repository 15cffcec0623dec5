"""Markdown cells and tables of the reproduction report."""
from __future__ import annotations

from typing import Any, Sequence

EMPTY = "—"     # a cell with no value: not computed, or not applicable


def fmt(value: Any) -> str:
    """A cell: floats to 4 significant digits, tuples as ``a × b``, None as ``EMPTY``."""
    if value is None:
        return EMPTY
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, tuple):
        return " × ".join(fmt(v) for v in value)
    return str(value)


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """The lines of a Markdown table; each cell through ``fmt``, except strings as given, and a
    row shorter than the header padded with blank cells. A '|' in a cell is escaped (``\\|``):
    bare, it splits the cell and shifts every column after it (the control section's header
    "|s| [n]" did)."""
    def row_line(cells):
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"
    lines = [row_line(header), "|---" * len(header) + "|"]
    for row in rows:
        cells = [c if isinstance(c, str) else fmt(c) for c in row]
        cells += [""] * (len(header) - len(cells))
        lines.append(row_line(cells))
    return lines
