"""The paper's names for modes: the lowest yaw, pitch and roll modes and the first two
bending modes, picked from a list of mode summaries sorted by frequency."""
from __future__ import annotations

NAMED = ("yaw", "pitch", "roll", "bending1", "bending2")
ATTITUDE_LABELS = ("yaw", "pitch", "roll")
BENDING_COUNT = 2


def labelled_frequencies(items: list[dict]) -> dict[str, float]:
    """{name: frequency [Hz]} for the names of ``NAMED`` found among ``items``
    (each with "frequency_Hz" and "label", sorted by frequency)."""
    out: dict[str, float] = {}
    for label in ATTITUDE_LABELS:
        found = [m["frequency_Hz"] for m in items if m["label"] == label]
        if found:
            out[label] = found[0]
    bending = [m["frequency_Hz"] for m in items if m["label"] == "bending"]
    out.update({f"bending{k + 1}": f for k, f in enumerate(bending[:BENDING_COUNT])})
    return out
