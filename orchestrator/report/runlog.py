"""When, where and how long: the wall time of each part of ``ssps reproduce``, with the date
and the machine, printed by the program itself at the end of its report."""
from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any, Callable

from orchestrator.report.markdown import table


def machine() -> str:
    """This machine: host name, OS, architecture, CPU count and Python version."""
    return (f"{platform.node()} ({platform.system()} {platform.release()}, "
            f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()})")


@dataclass
class RunLog:
    """The start (UTC date and ``perf_counter`` [s]) and the wall time [s] of each part."""

    started: datetime
    clock0: float
    machine: str
    seconds: dict[str, float] = field(default_factory=dict)

    @classmethod
    def start(cls) -> "RunLog":
        return cls(datetime.now(timezone.utc), time.perf_counter(), machine())

    def timed(self, label: str, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)``, its wall time recorded under ``label`` (also when it raises)."""
        t0 = time.perf_counter()
        try:
            return fn(*args)
        finally:
            self.seconds[label] = time.perf_counter() - t0

    def section(self) -> list[str]:
        """The report's last section: date, machine, each part's wall time and the total so
        far [s]. The machine is shared and its speed drifts: compare figures of one run."""
        total = time.perf_counter() - self.clock0
        rows = [[label, f"{s:.1f}"] for label, s in self.seconds.items()]
        rows.append(["**total**", f"**{total:.1f}**"])
        return (["## Runs", "",
                 f"Started {self.started:%Y-%m-%d %H:%M} UTC on {self.machine}; wall times "
                 "(a simulation's own is `wall_time_s` in its `summary.json`):", ""]
                + table(["part", "wall time [s]"], rows))
