"""Suite-wide configuration: Hypothesis profiles, mpmath hygiene, the report header.

Profiles (defined in ``theorems/profiles.py``; choose with ``--hypothesis-profile NAME``):

* ``dev`` (default on a workstation): fast feedback, 100 examples per property;
* ``ci`` (default when the CI environment variable is set): derandomized, so
  the same commit gives the same examples and numbers; no deadline, since the
  machine is shared; 1,000 examples per property;
* ``deep``: 100,000 examples per property, for long runs.

Tests that render whole frames per example take a stated fraction of the
profile's count (see ``tests/_budget.py``), so ``deep`` scales them too.
"""

from __future__ import annotations

import mpmath
import numpy
import pytest
import sympy
from hypothesis import settings

from theorems import profiles

profiles.register()
settings.load_profile(profiles.default_profile())


def pytest_report_header(config: pytest.Config) -> list[str]:
    import hypothesis

    return [
        f"numpy {numpy.__version__}, sympy {sympy.__version__}, mpmath {mpmath.__version__}, "
        f"hypothesis {hypothesis.__version__}",
        f"hypothesis profile: {settings.get_current_profile_name()} "
        f"(max_examples={settings.default.max_examples})",
    ]


@pytest.fixture(autouse=True)
def _restore_mpmath_precision():
    """A test that raises mpmath's precision must not leak it into the next one."""
    prec = mpmath.mp.prec
    iv_prec = mpmath.iv.prec
    yield
    mpmath.mp.prec = prec
    mpmath.iv.prec = iv_prec
