"""The project's error types: a user's mistake is one of these, never a bare TypeError.

* :class:`InvalidArgument` (a ``ValueError``): a call the API cannot honour, such as
  an unknown method, a bad option, a size that cannot fit in memory;
* :class:`SceneError`, a kind of :class:`InvalidArgument`: a scene that breaks a
  standing assumption or a scene file that is malformed.

The command line maps both to exit code 2 and one paragraph on stderr.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass


class InvalidArgument(ValueError):
    """A call the API cannot honour; the message names what is wrong."""


@dataclass(frozen=True)
class Violation:
    """One broken assumption: a short key (``"disjoint"``) and a sentence."""

    assumption: str
    message: str

    def __str__(self) -> str:
        return self.message


class SceneError(InvalidArgument):
    """A scene breaks a standing assumption or is malformed.

    ``violations`` holds every :class:`Violation` found, so a user fixes a
    file once rather than once per error.
    """

    def __init__(self, message: str, violations: Sequence[Violation] = ()) -> None:
        super().__init__(message)
        self.violations = tuple(violations)


def shown(text: object, limit: int = 80) -> str:
    """``text`` as a message may quote it: control characters and ANSI escapes escaped, long text cut."""
    s = str(text)
    out = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in s)
    return out if len(out) <= limit else out[: limit - 3] + "..."
