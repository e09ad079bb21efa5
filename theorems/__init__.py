"""The claims the renderers rely on, each proved and tested against the very functions they run.

``registry()`` lists the theorems in reading order; it is the table of
contents.  A later chapter adds one module and one line here.
"""

from __future__ import annotations

from ._core import Evidence, Hypothesis, Necessity, NecessityCase, ProofRecord, ProofStep, Theorem
from .conic_silhouette import THEOREM as _CONIC_SILHOUETTE
from .constant_order import THEOREM as _CONSTANT_ORDER
from .power_order import THEOREM as _POWER_ORDER
from .self_shadow import THEOREM as _SELF_SHADOW
from .shadow_predicate import THEOREM as _SHADOW_PREDICATE

_REGISTRY: tuple[Theorem, ...] = (
    _SHADOW_PREDICATE,    # 3.1  shadow_predicate.py
    _SELF_SHADOW,         # 3.2  self_shadow.py
    _CONSTANT_ORDER,      # 3.3  constant_order.py
    _POWER_ORDER,         # 3.3c power_order.py (the constructive form)
    _CONIC_SILHOUETTE,    # 3.4  conic_silhouette.py
)


def registry() -> tuple[Theorem, ...]:
    """The theorems in reading order."""
    return _REGISTRY


def get(theorem_id: str) -> Theorem:
    for t in _REGISTRY:
        if t.id == theorem_id:
            return t
    raise KeyError(f"no theorem {theorem_id!r}; registered: {', '.join(t.id for t in _REGISTRY)}")


__all__ = ["Evidence", "Hypothesis", "Necessity", "NecessityCase", "ProofRecord", "ProofStep", "Theorem",
           "get", "registry"]
