"""Memory: what this process may still use, and what a job will need, counted before any work.

A job is refused (:class:`~renderers.errors.InvalidArgument`, exit 2 on the
command line) when its estimate exceeds what is available: the machine's
MemAvailable, within the control group's limit and the address space that
RLIMIT_AS leaves.  The estimate counts the frame, a fixed working reserve (the
kernels, the tiles of the array renderers, the interpreter), the pairwise
analyses' blocks and, with culling off, the full list of shadow triples.  The
culled list, whose length depends on the geometry, is counted as it grows
(:func:`require`): at most N (N - 1) K triples, in practice a few per sphere.

The pairwise analyses (the disjointness check, the shadow cull) run in blocks
of rows of at most ``PAIRS_PER_BLOCK`` pairs, so their arrays stay within
``PAIRS_PER_BLOCK * BYTES_PER_PAIR`` whatever the number of spheres (the bound
is measured in ``tests/unit/machine/test_memory.py``).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

from ..errors import InvalidArgument

#: bytes per pixel of a frame: the float64 image (24), the int64 chamber map (8), the fused kernel's flag (1)
FRAME_BYTES_PER_PIXEL = 33
#: working memory beyond the frame: tiles of the array renderers, the tile lists, the interpreter
WORKING_BYTES = 512 << 20
#: pairs (sphere, sphere) per block of a pairwise analysis
PAIRS_PER_BLOCK = 1 << 20
#: bytes per pair that a block's arrays hold at their peak, temporaries included (measured in the tests)
BYTES_PER_PAIR = 192
#: bytes per kept shadow triple: its (receiver, light, blocker) int32 row, its float64 gap, and the plan's copies
BYTES_PER_TRIPLE = 64


def rows_per_block(n: int) -> int:
    """Rows of an n-column pairwise analysis per block: PAIRS_PER_BLOCK pairs, at least one row."""
    return max(1, PAIRS_PER_BLOCK // max(n, 1))


def read_file(path: Path | str) -> str:
    """A small file's text, read with bare system calls: every render reads a few of ``/proc``'s and the control
    group's files, where ``Path.read_text`` (its file object and decoder) cost about three times as much."""
    fd = os.open(path, os.O_RDONLY)
    try:
        chunks = []
        while chunk := os.read(fd, 1 << 16):
            chunks.append(chunk)
    finally:
        os.close(fd)
    return b"".join(chunks).decode()


def control_groups(proc: Path = Path("/proc/self/cgroup")) -> list[tuple[list[str], str]]:
    """This process's control groups: (controllers, path) per line of ``proc``; controllers ``[]`` for cgroup v2."""
    try:
        lines = read_file(proc).splitlines()
    except OSError:
        return []
    out = []
    for entry in lines:
        parts = entry.split(":", 2)
        if len(parts) == 3:
            out.append(([c for c in parts[1].split(",") if c], parts[2].lstrip("/")))
    return out


def cgroup_limit(proc: Path = Path("/proc/self/cgroup"), root: Path = Path("/sys/fs/cgroup")) -> int | None:
    """The memory this process's control group may still use (cgroup v2, else v1), or None for no limit."""
    for controllers, rel in control_groups(proc):
        if not controllers:  # v2
            base = root / rel
            limit, used = base / "memory.max", base / "memory.current"
        elif "memory" in controllers:  # v1
            base = root / "memory" / rel
            limit, used = base / "memory.limit_in_bytes", base / "memory.usage_in_bytes"
        else:
            continue
        try:
            raw = read_file(limit).strip()
            if raw == "max":
                return None
            cap = int(raw)
            now = int(read_file(used).strip()) if used.exists() else 0
        except (OSError, ValueError):
            continue
        if cap >= 1 << 60:  # v1 writes "no limit" as a huge number
            return None
        return max(cap - now, 0)
    return None


def address_space_left(status: Path = Path("/proc/self/status")) -> int | None:
    """What RLIMIT_AS still lets this process map (its soft limit less its VmSize), or None for no limit."""
    try:
        import resource

        soft, _hard = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    try:
        found = re.search(r"^VmSize:\s+(\d+)\s+kB", read_file(status), re.M)
    except OSError:
        found = None
    size = int(found.group(1)) * 1024 if found else 0
    return max(soft - size, 0)


def available_memory() -> int:
    """Bytes this process can get now: the machine's MemAvailable, within its control group's limit and RLIMIT_AS."""
    have = None
    try:
        found = re.search(r"^MemAvailable:\s+(\d+)\s+kB", read_file("/proc/meminfo"), re.M)
    except OSError:
        found = None
    if found:
        have = int(found.group(1)) * 1024
    if have is None:
        try:
            have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            have = 1 << 62
    for limit in (cgroup_limit(), address_space_left()):
        if limit is not None:
            have = min(have, limit)
    return have


def _gib(n: float) -> str:
    return f"{n / 2**30:.2f} GiB"


def job_bytes(spheres: int, lights: int, width: int, height: int, *, cull: bool = True) -> dict[str, int]:
    """The estimate, by part, of a render of ``width`` x ``height`` with that many spheres and lights."""
    parts = {"frame": width * height * FRAME_BYTES_PER_PIXEL, "working": WORKING_BYTES,
             "pairwise blocks": min(spheres * spheres, PAIRS_PER_BLOCK) * BYTES_PER_PAIR}
    if not cull:
        parts["every shadow triple"] = spheres * max(spheres - 1, 0) * lights * BYTES_PER_TRIPLE
    return parts


def _largest_square(spheres: int, lights: int, have: int, cull: bool) -> int:
    rest = sum(v for k, v in job_bytes(spheres, lights, 0, 0, cull=cull).items())
    return math.isqrt((have - rest) // FRAME_BYTES_PER_PIXEL) if have > rest else 0


def check_memory(scene, width: int, height: int, *, cull: bool = True) -> None:
    """Refuse, before any work, a render that cannot fit in the memory available, naming the size that would."""
    n, k = len(scene.spheres), len(scene.lights)
    parts = job_bytes(n, k, width, height, cull=cull)
    need, have = sum(parts.values()), available_memory()
    if need <= have:
        return
    detail = ", ".join(f"{name} {_gib(v)}" for name, v in parts.items())
    side = _largest_square(n, k, have, cull)
    fits = f"the largest square frame that fits is {side:,} x {side:,}" if side else \
        "no frame of this scene fits"
    if not cull and need - parts["every shadow triple"] <= have:
        fits = "with culling on it fits (culling off lists every (receiver, light, blocker) triple): leave culling on"
    raise InvalidArgument(f"a {width} x {height} render of {n:,} spheres and {k} lights needs about {_gib(need)} "
                          f"({detail}) but only {_gib(have)} is available to this process; {fits}")


def require(nbytes: int, what: str, fits: str) -> None:
    """Refuse work whose next allocation, ``nbytes``, would not fit; ``fits`` says what would."""
    have = available_memory()
    if nbytes > have:
        raise InvalidArgument(f"{what} needs about {_gib(nbytes)} but only {_gib(have)} is available to this "
                              f"process; {fits}")
