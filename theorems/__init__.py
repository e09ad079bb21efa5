"""The claims the renderers rely on, each proved and tested against the very functions they run.

``registry()`` lists the theorems in reading order: it is the table of
contents.  It reads one list, ``READING_ORDER`` below, then the modules that
installed packages declare under the entry-point group ``symrender.theorems``
(a later chapter shipped as its own package).  To add a theorem: write one
module after ``docs/extending.md`` and add its name here, one line.
"""

from __future__ import annotations

import importlib
from functools import cache
from importlib.metadata import entry_points

from .proof import Evidence, ProofRecord, Theorem

#: theorem modules of this package, in the chapter's reading order (id: module)
READING_ORDER = (
    "theorems.shadow_predicate",    # 3.1
    "theorems.self_shadow",         # 3.2
    "theorems.constant_order",      # 3.3
    "theorems.power_order",         # 3.3c, the constructive form
    "theorems.conic_silhouette",    # 3.4
    "theorems.boundary_transport",  # 3.C6, Cell 6
    "theorems.for_all_product",     # 3.C8a, Cell 8(a)
    "theorems.mirror_composition",  # 3.C8b, Cell 8(b)
    "theorems.scale_invariance",    # 3.S1, the renderers' normalization of scale
)
#: modules of this package that are building blocks, not theorems
SUPPORT = ("theorems.proof", "theorems.profiles", "theorems.oracles", "theorems.intervals", "theorems.inputs")
#: the entry-point group through which other packages register theorem modules
ENTRY_POINTS = "symrender.theorems"


def modules() -> tuple[str, ...]:
    """Every registered theorem module's name: this package's reading order, then the entry points'."""
    extra = sorted(ep.value for ep in entry_points(group=ENTRY_POINTS))
    return READING_ORDER + tuple(m for m in extra if m not in READING_ORDER)


@cache
def _load(names: tuple[str, ...]) -> tuple[Theorem, ...]:
    out = []
    for name in names:
        module = importlib.import_module(name)
        theorem = getattr(module, "THEOREM", None)
        if not isinstance(theorem, Theorem):
            raise TypeError(f"{name} is registered as a theorem module but defines no THEOREM = Theorem(...)")
        out.append(theorem)
    ids = [t.id for t in out]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"theorem ids registered twice: {dup}")
    return tuple(out)


def registry() -> tuple[Theorem, ...]:
    """The theorems in reading order."""
    return _load(modules())


def get(theorem_id: str) -> Theorem:
    for t in registry():
        if t.id == theorem_id:
            return t
    raise KeyError(f"no theorem {theorem_id!r}; registered: {', '.join(t.id for t in registry())}")


__all__ = ["ENTRY_POINTS", "READING_ORDER", "SUPPORT", "Evidence", "ProofRecord", "Theorem", "get", "modules",
           "registry"]
