"""renderers/generated.py is the sympy expressions, printed so that numpy and numba round alike."""

from __future__ import annotations

import random
import re
import types
from fractions import Fraction

import sympy as sp

from renderers import codegen, generated
from renderers import expressions as ex


def _symbolic_namespace() -> dict:
    """Run the generated text on sympy symbols: np.sqrt -> sqrt, np.maximum -> Max."""
    shim = types.SimpleNamespace(sqrt=sp.sqrt, maximum=lambda a, b: sp.Max(a, b))
    namespace: dict = {}
    text = codegen.TARGET.read_text().replace("import numpy as np", "")
    # every float literal is dyadic, hence exact: read it as the rational it is, not as a 15-digit sympy Float
    text = re.sub(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?)", r'_R("\1")', text)
    exec(compile(text, str(codegen.TARGET), "exec"), {"np": shim, "_R": sp.Rational}, namespace)
    return namespace


def test_the_generated_code_computes_the_sympy_expressions():
    """At random rational points, each generated function equals its expression to 40 digits."""
    namespace = _symbolic_namespace()
    rng = random.Random(3)
    for g in ex.generated():
        fn = namespace[g.name]
        for _ in range(5):
            values = {a: sp.Rational(Fraction(rng.uniform(0.2, 3.0)).limit_denominator(10**6)) for a in g.args}
            if ex.e in values:  # keep the camera outside and the pixel near the axis, where Delta >= 0
                values[ex.e] = sp.Integer(20)
                values.update({ex.x: sp.Rational(1, 10), ex.y: sp.Rational(-1, 7)})
            got = fn(*[values[a] for a in g.args])
            got = got if isinstance(got, tuple) else (got,)
            for out, want in zip(got, g.outputs, strict=True):
                w = sp.sympify(want).subs(values)
                o = sp.sympify(out).subs(values)
                if isinstance(w, sp.logic.boolalg.Boolean) or w in (sp.true, sp.false):
                    assert bool(o) == bool(w), g.name
                else:
                    assert abs(sp.N(o - w, 50)) <= sp.Float(10) ** -40 * (1 + abs(sp.N(w, 50))), g.name


def test_the_committed_file_is_what_the_generator_prints_with_this_sympy():
    header = re.search(r"sympy (\S+)", codegen.TARGET.read_text()).group(1)
    text = codegen.source()
    # a different sympy may print a different (equally exact) order of operations; the semantic test above
    # holds for every version, this one pins the text wherever it can be compared
    assert header != sp.__version__ or text == codegen.TARGET.read_text(), "run: python -m renderers.codegen"


def test_the_generated_text_has_no_power_operator():
    """numpy takes an array power with pow() while numba multiplies out integer powers: they round apart."""
    body = codegen.TARGET.read_text().split("import numpy as np", 1)[1]
    assert "**" not in body
    assert set(generated.JITABLE) == {g.name for g in ex.generated()}
