"""Every registered theorem: proved, checked against its oracle, every hypothesis necessary.

Parametrized over ``theorems.registry()``, so a new theorem module brings its
own ``test_proof[ID]``, ``test_property[ID]`` and ``test_necessity[ID]``.  The
property check runs the active profile's example count (ci: 1,000; deep: 100,000).
"""

from __future__ import annotations

import importlib
import pkgutil
import re

import pytest
from hypothesis import settings

import theorems
from theorems import registry

THEOREMS = registry()
IDS = [t.id for t in THEOREMS]


@pytest.mark.parametrize("theorem", THEOREMS, ids=IDS)
def test_proof(theorem):
    record = theorem.prove()
    assert record.status == "proved", record.error
    assert record.steps and all(s.establishes and s.method for s in record.steps)


@pytest.mark.parametrize("theorem", THEOREMS, ids=IDS)
def test_property(theorem):
    n = settings.default.max_examples
    evidence = theorem.verify(max_examples=n)
    assert evidence.failures == 0, f"{evidence.failures} failures; first: {evidence.failure_example}"
    assert evidence.examples >= n
    assert evidence.oracle and evidence.precision


@pytest.mark.parametrize("theorem", THEOREMS, ids=IDS)
def test_necessity(theorem):
    found = theorem.necessity()
    assert [n.hypothesis for n in found] == [h.name for h in theorem.hypotheses]
    for n in found:
        assert n.counterexample is not None, f"no counterexample without hypothesis {n.hypothesis!r}"


@pytest.mark.parametrize("theorem", THEOREMS, ids=IDS)
def test_pinned_counterexamples_still_break_the_claim(theorem):
    for case in theorem.necessity_cases():
        assert not case.holds(case.pinned), f"the pinned counterexample for {case.hypothesis!r} no longer is one"


SECTIONS = ("Statement", "Hypotheses", "Notation", "Reference")


def theorem_modules():
    for info in pkgutil.iter_modules(theorems.__path__):
        if not info.name.startswith("_") and info.name != "profiles":
            yield importlib.import_module(f"theorems.{info.name}")


@pytest.mark.parametrize("module", list(theorem_modules()), ids=lambda m: m.__name__)
def test_every_theorem_module_is_registered_and_complete(module):
    assert hasattr(module, "THEOREM"), f"{module.__name__} defines no THEOREM"
    assert module.THEOREM in THEOREMS, f"{module.__name__} is not registered in theorems/__init__.py"
    for part in ("prove", "verify", "necessity_cases"):
        assert callable(getattr(module, part, None)), f"{module.__name__} lacks {part}()"
    doc = module.__doc__ or ""
    positions = [doc.find(f"\n{s}\n") for s in SECTIONS]
    assert all(p >= 0 for p in positions), f"{module.__name__} docstring lacks a section of {SECTIONS}"
    assert positions == sorted(positions), f"{module.__name__} docstring sections out of order"
    assert re.search(r"Chapter 3", doc), "the Reference names the chapter section"


def test_the_registry_is_in_reading_order():
    assert IDS == ["3.1", "3.2", "3.3", "3.3c", "3.4"]
