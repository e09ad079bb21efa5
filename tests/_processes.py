"""The process tree, read from Linux's /proc: what the signal tests check that a command left behind."""

from __future__ import annotations

from pathlib import Path

#: whether this machine has it (the tests that read it are skipped where it does not)
HAS_PROC = Path("/proc/self/stat").exists()
#: the fields of /proc/<pid>/stat after the command's name, counted from 0: the parent, and the session
PARENT, SESSION = 1, 3


def processes(field: int, value: int) -> list[int]:
    """The processes whose stat ``field`` (``PARENT`` or ``SESSION``) is ``value``."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # ended meanwhile
                continue
            if int(fields[field]) == value:
                out.append(int(entry.name))
    return out
