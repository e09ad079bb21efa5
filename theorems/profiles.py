"""The Hypothesis profiles, shared by pytest (conftest.py) and ``symrender verify``.

* ``dev``: fast feedback, 100 examples per property (the default on a workstation);
* ``ci``: derandomized, so a commit gives the same examples and numbers every run;
  1,000 examples per property;
* ``deep``: 100,000 examples per property, for long runs.

No profile has a deadline: the machines are shared and timing is noise.
"""

from __future__ import annotations

import os
from typing import Any

from hypothesis import HealthCheck, settings

EXAMPLES = {"dev": 100, "ci": 1_000, "deep": 100_000}
#: the parts each theorem's property check is split into (tests/theorems/test_registry.py), each a test of its
#: own with its own seed, so that pytest-xdist spreads one check over every worker (and machine) it has
SHARDS = {"dev": 1, "ci": 1, "deep": 8}


def parts(theorem: Any, profile: str) -> int:
    """The tests a theorem's property check is split into under a profile: the profile's SHARDS, or more where the
    theorem asks for more (``Theorem.parts``: a check of costly examples)."""
    return max(SHARDS.get(profile, 1), getattr(theorem, "parts", 1))


def part_ids(theorem: Any, profile: str) -> list[str]:
    """The test ids of those parts: the theorem's id alone for a whole check, else ``<id>-part<k>of<m>``."""
    m = parts(theorem, profile)
    return [theorem.id] if m == 1 else [f"{theorem.id}-part{k + 1}of{m}" for k in range(m)]


_COMMON: dict[str, Any] = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def register() -> None:
    settings.register_profile("dev", max_examples=EXAMPLES["dev"], **_COMMON)
    # ci is derandomized, so an example database adds nothing; off, so parallel workers share no files
    settings.register_profile("ci", max_examples=EXAMPLES["ci"], derandomize=True, print_blob=True, database=None,
                              **_COMMON)
    settings.register_profile("deep", max_examples=EXAMPLES["deep"], **_COMMON)


def default_profile() -> str:
    return "ci" if os.environ.get("CI") else "dev"
