"""What a theorem module provides, and the records its checks return.

A theorem is a claim the renderers rely on.  Its module holds, in this order:
the statement (docstring), the symbolic proof steps and their negative
controls (each step run on a false statement, which it must reject), the
Hypothesis strategies, the high-precision check and the necessity searches.  It exports
one :class:`Theorem`, registered in :mod:`theorems` in reading order.
"""

from __future__ import annotations

import math
import sys
import textwrap
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import asdict, dataclass, field, replace
from typing import Any, NamedTuple

from hypothesis import HealthCheck, Phase, find, given, seed, settings
from hypothesis import strategies as st
from hypothesis.errors import NoSuchExample

# ---------------------------------------------------------------------------------------
# Records
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Hypothesis:
    """One named hypothesis of a theorem."""

    name: str
    statement: str


@dataclass(frozen=True)
class ProofStep:
    """What a step establishes, and how: a sympy identity, a factorization, ... (``name``: the step's function)"""

    establishes: str
    method: str
    detail: str = ""
    seconds: float = 0.0
    name: str = ""
    asked: str = ""   # a decision procedure's whole question, as :func:`z3_text` writes it


@dataclass(frozen=True)
class Control:
    """A negative control: a proof step run on a statement known to be false (``falsified``, the keyword
    arguments that replace the true statement's ingredients, and ``statement``, what that false statement
    says).  The step must fail, through :func:`check`, with a message that says why: a step that accepts a
    false statement proves nothing."""

    step: Callable[..., ProofStep]
    falsified: dict[str, Any]
    statement: str


def run_control(control: Control) -> str:
    """The message with which the step rejects the false statement; AssertionError if it accepts it."""
    return rejection(control).message


class Rejection(NamedTuple):
    """How a step rejected a false statement: its whole message, the :func:`check` that failed (module and line),
    and that check's reason (the message without its evidence).  ``site`` and ``reason`` are None for an
    AssertionError raised otherwise."""

    message: str
    site: tuple[str, int] | None
    reason: str | None


def rejection(control: Control) -> Rejection:
    """How the step rejects the false statement; AssertionError if it accepts it."""
    record = run_steps([lambda: control.step(**control.falsified)])
    if record.status != "failed":
        raise AssertionError(f"{control.step.__name__} accepted a false statement: {control.statement}")
    return Rejection(record.error.split(": ", 1)[1], record.site, record.reason)


@dataclass(frozen=True)
class ProofRecord:
    status: str  # "proved" or "failed"
    steps: tuple[ProofStep, ...]
    error: str = ""
    #: the failed :func:`check`'s module and line, and its reason
    site: tuple[str, int] | None = None
    reason: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "steps": [asdict(s) for s in self.steps], "error": self.error}


@dataclass(frozen=True, kw_only=True)
class Evidence:
    """What the property check saw (built with keywords: the fields are keyword-only)."""

    examples: int
    hard_examples: int
    failures: int
    oracle: str
    precision: str
    failure_example: str | None = None
    notes: dict[str, Any] = field(default_factory=dict)
    #: how many of the oracles' decisions each stage made (a filtered oracle's float stage, its exact stage, ...)
    decided_by: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Necessity:
    """A hypothesis and the counterexample found once it is dropped (None if none)."""

    hypothesis: str
    counterexample: str | None
    examples_tried: int

    def as_dict(self) -> dict[str, Any]:
        return {"hypothesis": self.hypothesis, "counterexample": self.counterexample,
                "examples_tried": self.examples_tried}


@dataclass(frozen=True)
class NecessityCase:
    """Drop one hypothesis: a strategy without it, the claim, and the pinned counterexample."""

    hypothesis: str
    strategy: st.SearchStrategy
    holds: Callable[[Any], bool]
    pinned: Any
    describe: Callable[[Any], str] = repr
    max_examples: int = 2_000


def search_necessity(cases: list[NecessityCase]) -> list[Necessity]:
    out = []
    for case in cases:
        found, tried = find_counterexample(case.strategy, case.holds, max_examples=case.max_examples,
                                           describe=case.describe)
        out.append(Necessity(case.hypothesis, found, tried))
    return out


@dataclass(frozen=True)
class Theorem:
    id: str
    title: str
    statement: str
    hypotheses: tuple[Hypothesis, ...]
    reference: str
    prove: Callable[[], ProofRecord]
    verify: Callable[..., Evidence]
    necessity_cases: Callable[[], list[NecessityCase]]
    findings: tuple[str, ...] = ()
    #: measurements too slow for every check (e.g. the seed's own count of an expanded expression): the full
    #: report runs them and adds them to the evidence's notes, under their own keys
    slow_measurements: Callable[[], dict] | None = None
    #: how many examples ``verify(max_examples)`` draws: the profile's count, unless each example is costly
    #: (see :func:`costly_examples`)
    examples_for: Callable[[int], int] = lambda n: n
    #: a negative control for every proof step (:class:`Control`)
    controls: Callable[[], list[Control]] = list
    #: the tests its property check is split into under every profile, at least (:func:`theorems.profiles.parts`):
    #: a check of costly examples, so that pytest-xdist spreads it and no one test runs for minutes
    parts: int = 1

    def necessity(self) -> list[Necessity]:
        """For each hypothesis, the counterexample Hypothesis finds once it is dropped."""
        return search_necessity(self.necessity_cases())

    def check(self, max_examples: int, shard: tuple[int, int] | None = None) -> Evidence:
        """The property check (``verify``), with how many decisions each stage of its oracles made.

        ``shard=(k, m)`` runs the k-th of m parts of it (:func:`sharded`): about 1/m of the examples, from a
        seed of its own, so that m parts spread over pytest-xdist's workers check as many examples as the whole.
        """
        with counting_decisions() as decided, sharded(shard):
            evidence = self.verify(max_examples=max_examples)
        return replace(evidence, decided_by=dict(sorted(decided.items())))


def theorem(module: str, *, id: str, title: str, hypotheses: tuple[Hypothesis, ...], **more: Any) -> Theorem:
    """The :class:`Theorem` a module written to the outline of ``docs/extending.md`` states.

    Called as ``THEOREM = proof.theorem(__name__, id=..., title=..., hypotheses=...)`` on the module's last lines,
    it reads what the outline names: the docstring's ``Statement`` and ``Reference``, and the module's ``prove``,
    ``negative_controls``, ``verify`` and ``necessity_cases``.  ``more`` are the other fields of
    :class:`Theorem` (``findings``, ``examples_for``, ``slow_measurements``).
    """
    m = sys.modules[module]
    return Theorem(id=id, title=title, statement=section(m.__doc__ or "", "Statement"), hypotheses=hypotheses,
                   reference=section(m.__doc__ or "", "Reference"), prove=m.prove, controls=m.negative_controls,
                   verify=m.verify, necessity_cases=m.necessity_cases, **more)


# ---------------------------------------------------------------------------------------
# Shards of a property check
# ---------------------------------------------------------------------------------------

_SHARD: ContextVar[tuple[int, int] | None] = ContextVar("shard", default=None)


@contextmanager
def sharded(shard: tuple[int, int] | None) -> Iterator[None]:
    """Inside the block, :func:`run_property` runs part k of m (``shard=(k, m)``); None: the whole check."""
    if shard is not None and not (isinstance(shard[1], int) and shard[1] >= 1 and 0 <= shard[0] < shard[1]):
        raise ValueError(f"a shard is (k, m) with 0 <= k < m, not {shard!r}")
    token = _SHARD.set(shard)
    try:
        yield
    finally:
        _SHARD.reset(token)


# ---------------------------------------------------------------------------------------
# Counting the oracles' stages
# ---------------------------------------------------------------------------------------

_DECIDED: ContextVar[Counter[str] | None] = ContextVar("decided", default=None)


@contextmanager
def counting_decisions() -> Iterator[Counter[str]]:
    """Collect :func:`count_decided` calls made inside the block (one counter per block, nested blocks apart)."""
    decided: Counter[str] = Counter()
    token = _DECIDED.set(decided)
    try:
        yield decided
    finally:
        _DECIDED.reset(token)


def count_decided(stages: Mapping[str, int]) -> None:
    """An oracle reports how many decisions each of its stages made; counted where a block collects them."""
    decided = _DECIDED.get()
    if decided is not None:
        decided.update({k: int(v) for k, v in stages.items() if v})


# ---------------------------------------------------------------------------------------
# Running proofs
# ---------------------------------------------------------------------------------------


def costly_examples(max_examples: int) -> int:
    """The draws of a property whose every example costs a second or so (whole frames differentiated and
    integrated): ten thirds of the square root of the profile's count, at least 4; ci's 1,000 give 105, deep's
    100,000 give 1,054, so that deep is 10 times ci rather than 100."""
    return max(4, round(math.sqrt(max_examples) * 10 / 3))


def run_steps(steps: list[Callable[[], ProofStep]]) -> ProofRecord:
    """Run each proof step; a step raises AssertionError when its identity fails."""
    done: list[ProofStep] = []
    for step in steps:
        t0 = time.perf_counter()
        try:
            rec = step()
        except AssertionError as exc:
            return ProofRecord("failed", tuple(done), f"{step.__name__}: {exc}", getattr(exc, "site", None),
                               getattr(exc, "reason", None))
        done.append(ProofStep(rec.establishes, rec.method, rec.detail, time.perf_counter() - t0, step.__name__,
                              rec.asked))
    return ProofRecord("proved", tuple(done))


def section(doc: str | None, name: str) -> str:
    """The text of a docstring section (a line holding just ``name``, then indented text), dedented.

    Theorem modules take their ``statement`` and ``reference`` from here, so the
    statement is written once, in the docstring a reader sees first.
    """
    lines = (doc or "").splitlines()
    try:
        start = lines.index(name) + 1
    except ValueError:
        raise ValueError(f"the docstring has no section {name!r} (a line with just {name!r})") from None
    body = []
    for line in lines[start:]:
        if line and not line.startswith(" "):
            break
        body.append(line)
    return textwrap.dedent("\n".join(body)).strip()


def step(establishes: str, method: str, detail: str = "", asked: Any = None) -> ProofStep:
    """A step's record.  ``asked``: the z3 solver whose verdict the step checked; what it was asked, its
    assertions, is recorded in :func:`z3_text`'s words, so that a hypothesis changed in the question (made
    stronger, which a proof cannot notice) shows in ``docs/theorems.md``."""
    solvers = () if asked is None else asked if isinstance(asked, tuple) else (asked,)
    question = "; then ".join(" and ".join(z3_text(a) for a in s.assertions()) for s in solvers)
    return ProofStep(establishes, method, detail, asked=question)


def z3_text(e: Any, bound: tuple[str, ...] = ()) -> str:
    """A z3 formula in this package's own prefix form, ``(op arg ...)``, numbers as fractions: built from the
    formula's own tree (declarations, numerals, binders), not z3's printer, so it reads the same under any z3
    release that builds the same formula.  ``bound``: the names of the variables bound outside ``e``."""
    import z3

    if z3.is_quantifier(e):
        names = tuple(e.var_name(i) for i in range(e.num_vars()))
        kind = "forall" if e.is_forall() else "exists"
        return f"({kind} ({' '.join(names)}) {z3_text(e.body(), bound + names)})"
    if z3.is_var(e):
        return bound[len(bound) - 1 - z3.get_var_index(e)]
    if z3.is_rational_value(e):
        return str(e.as_fraction())
    if z3.is_int_value(e):
        return str(e.as_long())
    if z3.is_true(e) or z3.is_false(e):
        return "true" if z3.is_true(e) else "false"
    if e.num_args() == 0:
        return e.decl().name()
    return f"({e.decl().name()} {' '.join(z3_text(a, bound) for a in e.children())})"


class CheckFailed(AssertionError):
    """A :func:`check` that failed: its ``reason``, and its ``site``, the module and line of the call."""

    def __init__(self, reason: str, evidence: Any, site: tuple[str, int]):
        super().__init__(reason if evidence is None else f"{reason}: {evidence}")
        self.reason, self.site = reason, site


def check(condition: bool, reason: str, evidence: Any = None) -> None:
    """Assert inside a proof step (kept when Python runs with -O).

    ``reason`` says in fixed words what failed; ``evidence`` is what shows it (a residual expression, a z3 model, a
    sign pattern), printed after it.  The reason is the step's own text, which docs/theorems.md records for each
    negative control; the evidence is printed by sympy or z3, and may read differently under another release.
    """
    if not condition:
        caller = sys._getframe(1)
        raise CheckFailed(reason, evidence, (caller.f_globals["__name__"], caller.f_lineno))


# ---------------------------------------------------------------------------------------
# Running property checks and necessity searches with Hypothesis
# ---------------------------------------------------------------------------------------


@dataclass
class _Tally:
    examples: int = 0
    hard: int = 0
    failures: int = 0
    first_failure: str | None = None


def run_property(strategy: st.SearchStrategy, check_one: Callable[[Any], tuple[bool, bool]],
                 max_examples: int, *, describe: Callable[[Any], str] = repr,
                 explicit: tuple[Any, ...] = ()) -> _Tally:
    """Run ``check_one`` on ``max_examples`` draws; it returns (ok, hard).

    Every failure is counted (not only the first), so the evidence says how
    many examples broke the claim, and the first is kept as it was drawn (no
    shrink phase: the count would change while shrinking; the necessity
    searches are where shrinking matters).
    ``explicit`` examples (pinned hard cases) always run first.

    Inside :func:`sharded` with part k of m, the check runs ceil((explicit + max_examples) / m) examples: part 0
    the explicit ones and the rest drawn, every other part only drawn ones.  Each part draws from its own seed
    (k), not derandomized, so the parts draw different examples and each part is the same on every run.
    """
    tally = _Tally()
    shard = _SHARD.get()
    if shard is not None:
        k, m = shard
        share = math.ceil((len(explicit) + max_examples) / m)
        explicit = explicit if k == 0 else ()
        max_examples = share - len(explicit)

    def record(value: Any) -> bool:
        ok, hard = check_one(value)
        tally.examples += 1
        tally.hard += bool(hard)
        if not ok:
            tally.failures += 1
            if tally.first_failure is None:
                tally.first_failure = describe(value)
        return ok

    for value in explicit:
        record(value)
    if shard is not None:
        _draw_part(strategy, record, max_examples, shard[0])
        return tally

    # under ci, Hypothesis derandomizes by this function's text (its source, decorators included): editing these
    # lines changes which examples every theorem checks, and with them the checks' cost
    @settings(max_examples=max_examples, database=None, deadline=None,
              phases=(Phase.explicit, Phase.reuse, Phase.generate),
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def body(value: Any) -> None:
        record(value)

    body()
    return tally


def _draw_part(strategy: st.SearchStrategy, record: Callable[[Any], bool], max_examples: int, part: int) -> None:
    """One part's drawn examples (:func:`sharded`): from the seed ``part``, not derandomized."""
    if max_examples < 1:
        return

    @settings(max_examples=max_examples, database=None, deadline=None, derandomize=False,
              phases=(Phase.explicit, Phase.reuse, Phase.generate), suppress_health_check=list(HealthCheck))
    @seed(part)
    @given(strategy)
    def part_body(value: Any) -> None:
        record(value)

    part_body()


def find_counterexample(strategy: st.SearchStrategy, holds: Callable[[Any], bool], *,
                        max_examples: int, describe: Callable[[Any], str] = repr) -> tuple[str | None, int]:
    """Search ``strategy`` for a value where the claim fails and shrink it (hypothesis.find).

    Derandomized, so the same code finds the same shrunk counterexample; the
    tests pin it (each module's ``NECESSITY`` cases carry it as ``pinned``).
    """
    tried = 0

    def fails(value: Any) -> bool:
        nonlocal tried
        tried += 1
        return not holds(value)

    try:
        value = find(strategy, fails, settings=settings(
            max_examples=max_examples, database=None, deadline=None, derandomize=True,
            phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink),
            suppress_health_check=list(HealthCheck)))
    except NoSuchExample:
        return None, tried
    return describe(value), tried
