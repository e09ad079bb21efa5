"""renderers/formulas/generated.py is the sympy expressions, printed so that numpy and numba round alike."""

from __future__ import annotations

import random
import re
import types
from fractions import Fraction
from functools import cache

import mpmath
import pytest
import sympy as sp

from renderers.formulas import codegen, generated
from renderers.formulas import expressions as ex


def _namespace(sqrt, maximum, rational) -> dict:
    """The generated text run in another arithmetic: np.sqrt -> ``sqrt``, np.maximum -> ``maximum``, and every float
    literal (all are dyadic, hence exact) read as the rational it is, through ``rational(p, q)``."""
    shim = types.SimpleNamespace(sqrt=sqrt, maximum=maximum)
    namespace: dict = {}
    text = codegen.TARGET.read_text().replace("import numpy as np", "")
    text = re.sub(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?)", r'_R("\1")', text)

    def literal(t: str):
        q = sp.Rational(t)
        return rational(int(q.p), int(q.q))

    exec(compile(text, str(codegen.TARGET), "exec"), {"np": shim, "_R": literal}, namespace)
    return namespace


def _symbolic_namespace() -> dict:
    """The generated text on sympy numbers, exactly."""
    return _namespace(sp.sqrt, lambda a, b: sp.Max(a, b), sp.Rational)


#: digits of the interval evaluation; the comparison is to 40
INTERVAL_DIGITS = 80


def _interval_max(a, b):
    """An enclosure of max(a, b) for intervals (or numbers) a and b."""
    a, b = mpmath.iv.mpf(a), mpmath.iv.mpf(b)
    return mpmath.iv.mpf([max(a.a, b.a), max(a.b, b.b)])


def _interval_namespace() -> dict:
    """The generated text in mpmath interval arithmetic: every operation's result encloses the exact one."""
    iv = mpmath.iv
    return _namespace(iv.sqrt, _interval_max, lambda p, q: iv.mpf(p) / q)


def _within(o, w) -> bool:
    """Exactly: |o - w| <= 1e-40 (1 + |w|), for sympy numbers o and w."""
    return bool(abs(sp.N(o - w, 50)) <= sp.Float(10) ** -40 * (1 + abs(sp.N(w, 50))))


def _rational(rng: random.Random, lo: float, hi: float) -> sp.Rational:
    return sp.Rational(Fraction(rng.uniform(lo, hi)).limit_denominator(10**6))


def _hits(values: dict) -> bool:
    """Whether the camera ray through the pixel meets the sphere: Delta = b^2 - A c > 0 (expressions' own)."""
    return bool(ex.camera_hit().delta.subs(values) > 0)


@cache
def _namespaces() -> tuple[dict, dict]:
    """The generated text on sympy numbers, and in interval arithmetic (each built once a process)."""
    return _symbolic_namespace(), _interval_namespace()


def _expression(name: str):
    return next(g for g in ex.generated() if g.name == name)


@pytest.mark.parametrize("name", generated.JITABLE)
def test_the_generated_code_computes_the_sympy_expressions(name):
    """At random rational points, the generated function equals its expression to 40 digits.

    Decided first on enclosures: both sides in 80-digit interval arithmetic (the generated text, and sympy's
    expression lambdified with its rationals as intervals), where every bound holds, so the comparison is
    certain whenever the enclosure of |o - w| lies entirely below the tolerance or entirely above it; what the
    enclosures cannot decide (and every Boolean output) is decided exactly, in sympy, as a whole.  Each function
    draws its points from a seed of its own (its name), so that each is a test of its own.
    """
    iv = mpmath.iv
    exact_ns, interval_ns = _namespaces()
    rng = random.Random(name)
    decided = {"intervals": 0, "exact": 0}
    g = _expression(name)
    boolean = any(isinstance(sp.sympify(w), sp.logic.boolalg.Boolean) for w in g.outputs)
    interval_expr = None if boolean else sp.lambdify(
        g.args, list(g.outputs), modules=[{"sqrt": iv.sqrt, "Max": _interval_max, "mpf": iv.mpf}, "mpmath"])
    for _ in range(5):
        values = {a: _rational(rng, 0.2, 3.0) for a in g.args}
        if ex.e in values:  # the camera outside, the pixel near the axis and the sphere on it: Delta > 0
            values[ex.e] = sp.Integer(20)
            values.update({ex.x: sp.Rational(1, 10), ex.y: sp.Rational(-1, 7)})
            if set(ex.SPHERE.params) <= set(values):
                cx, cy, cz, r = ex.SPHERE.params
                values.update({cx: _rational(rng, -0.1, 0.1), cy: _rational(rng, -0.1, 0.1),
                               cz: _rational(rng, -3.0, -1.0), r: _rational(rng, 1.0, 2.0)})
                assert _hits(values), values
        args = [values[a] for a in g.args]
        undecided = list(range(len(g.outputs)))
        if interval_expr is not None:
            saved, iv.dps = iv.dps, INTERVAL_DIGITS
            try:
                point = [iv.mpf(int(v.p)) / int(v.q) for v in args]
                got = interval_ns[g.name](*point)
                got = got if isinstance(got, tuple) else (got,)
                want = interval_expr(*point)
            except mpmath.libmp.ComplexResult:  # a square root's enclosure reaches below 0: decided exactly
                got = want = ()
            finally:
                iv.dps = saved
            if got:
                undecided = []
                for k, (o, w) in enumerate(zip(got, want, strict=True)):
                    gap = abs(iv.mpf(o) - iv.mpf(w))
                    tol = iv.mpf(10) ** -40 * (1 + abs(iv.mpf(w)))
                    if gap.b <= tol.a:
                        decided["intervals"] += 1
                    else:
                        assert not gap.a > tol.b, f"{g.name}, output {k}: off by more than 1e-40 (intervals)"
                        undecided.append(k)
        if undecided:
            got = exact_ns[g.name](*args)
            got = got if isinstance(got, tuple) else (got,)
            for k in undecided:
                o, w = sp.sympify(got[k]).subs(values), sp.sympify(g.outputs[k]).subs(values)
                if isinstance(w, sp.logic.boolalg.Boolean) or w in (sp.true, sp.false):
                    assert bool(o) == bool(w), g.name
                else:
                    assert _within(o, w), f"{g.name}, output {k}: off by more than 1e-40"
                decided["exact"] += 1
    # every output at every point is decided; a Boolean output always exactly, a real function's by the enclosures
    # at four points of five at the least (a square root's enclosure reaching below 0 leaves a point to sympy)
    outputs = 5 * len(g.outputs)
    assert decided["intervals"] + decided["exact"] == outputs, decided
    assert decided["exact"] == outputs if boolean else decided["intervals"] >= 4 * len(g.outputs), decided


def test_the_committed_file_is_what_the_generator_prints_with_this_sympy():
    header = re.search(r"sympy (\S+)", codegen.TARGET.read_text()).group(1)
    text = codegen.source()
    # a different sympy may print a different (equally exact) order of operations; the semantic test above
    # holds for every version, this one pins the text wherever it can be compared
    assert header != sp.__version__ or text == codegen.TARGET.read_text(), "run: python -m renderers.formulas.codegen"


def test_the_generated_text_has_no_power_operator():
    """numpy takes an array power with pow() while numba multiplies out integer powers: they round apart."""
    body = codegen.TARGET.read_text().split("import numpy as np", 1)[1]
    assert "**" not in body
    assert set(generated.JITABLE) == {g.name for g in ex.generated()}
