"""How many threads a render may use: the cores this process may run on, within its control group's CPU quota."""

from __future__ import annotations

import math
import os
from pathlib import Path

from .memory import control_groups, read_file


def cpu_quota(proc: Path = Path("/proc/self/cgroup"), root: Path = Path("/sys/fs/cgroup")) -> float | None:
    """The CPUs' worth of time this process's control group may use (cgroup v2 ``cpu.max``, else v1's CFS
    quota over its period), or None for no quota."""
    for controllers, rel in control_groups(proc):
        try:
            if not controllers:  # v2: "max 100000" or "<quota> <period>"
                quota, period = read_file(root / rel / "cpu.max").split()
                if quota == "max":
                    return None
                return int(quota) / int(period)
            if "cpu" in controllers:  # v1
                base = root / ",".join(controllers) / rel
                quota_us = int(read_file(base / "cpu.cfs_quota_us"))
                period_us = int(read_file(base / "cpu.cfs_period_us"))
                return None if quota_us < 0 else quota_us / period_us
        except (OSError, ValueError):
            continue
    return None


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, not the machine's count), within its CPU quota."""
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    quota = cpu_quota()
    return max(1, min(n, math.ceil(quota))) if quota else max(1, n)
