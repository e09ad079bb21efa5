"""Every registered theorem: proved, checked against its oracle, every hypothesis necessary.

Parametrized over ``theorems.registry()``, so a new theorem module brings its
own ``test_proof[ID]``, its negative controls, ``test_property[ID]`` and ``test_necessity[ID]``.  The
property check runs the active profile's example count (ci: 1,000; deep: 100,000), or a theorem's own
``examples_for`` of it where each example costs seconds.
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
def test_every_proof_step_rejects_a_statement_known_to_be_false(theorem):
    # the negative controls: each step of the proof, run on a false statement (a perturbed identity, a dropped
    # hypothesis, the chapter's printed wording), fails through check() with a message; a step that cannot fail
    # proves nothing (issue 18: `check(res == z3.unsat)` made `check(True)` survived every test)
    steps = [s.name for s in theorem.prove().steps]
    controls = theorem.controls()
    uncovered = sorted(set(steps) - {c.step.__name__ for c in controls})
    assert not uncovered, f"{theorem.id}: no negative control for the step(s) {uncovered} (theorems.Control)"
    for control in controls:
        message = theorems.run_control(control)
        assert message.strip(), f"{theorem.id}: {control.step.__name__} failed on a false statement without saying why"


@pytest.mark.parametrize("theorem", THEOREMS, ids=IDS)
def test_property(theorem):
    n = settings.default.max_examples
    evidence = theorem.verify(max_examples=n)
    assert evidence.failures == 0, f"{evidence.failures} failures; first: {evidence.failure_example}"
    assert evidence.examples >= theorem.examples_for(n)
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


def package_modules():
    for info in pkgutil.iter_modules(theorems.__path__):
        name = f"theorems.{info.name}"
        if not info.name.startswith("_") and name not in theorems.SUPPORT:
            yield name


@pytest.mark.parametrize("name", list(package_modules()))
def test_every_theorem_module_of_the_package_is_registered(name):
    assert name in theorems.READING_ORDER, (
        f"{name} is neither in theorems.READING_ORDER nor in theorems.SUPPORT: add the line "
        f"'\"{name}\",' to READING_ORDER in theorems/__init__.py (docs/extending.md)")


@pytest.mark.parametrize("name", theorems.modules())
def test_every_registered_module_is_complete(name):
    module = importlib.import_module(name)
    for part in ("prove", "negative_controls", "verify", "necessity_cases"):
        assert callable(getattr(module, part, None)), f"{name} lacks {part}() (docs/extending.md lists what it needs)"
    doc = module.__doc__ or ""
    positions = [doc.find(f"\n{s}\n") for s in SECTIONS]
    missing = [s for s, p in zip(SECTIONS, positions, strict=True) if p < 0]
    assert not missing, f"{name}'s docstring lacks the section(s) {missing}: a line with just the name, then its text"
    assert positions == sorted(positions), f"{name}'s docstring sections are not in the order {SECTIONS}"
    reference = doc[positions[-1]:]
    assert re.search(r"Chapter \d+", reference), (
        f"{name}'s Reference section names no chapter: write e.g. 'Chapter 4, §2, Theorem 4.1'")


def test_ids_are_unique_and_each_statement_is_the_docstring_s():
    from theorems._core import section

    assert len(set(IDS)) == len(IDS)
    for t in THEOREMS:
        module = importlib.import_module(t.prove.__module__)
        assert t.statement == section(module.__doc__, "Statement") != "", f"{t.id}: the statement is written twice"
        hypotheses = section(module.__doc__, "Hypotheses")
        for h in t.hypotheses:
            assert f"{h.name}:" in hypotheses, f"{t.id}: hypothesis {h.name!r} is not stated in the docstring"
