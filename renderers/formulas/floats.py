"""The standard model of float64 arithmetic, which every error bound in the renderers rests on.

Each operation on floats is the exact result times (1 + delta) with
|delta| <= u = 2^-53 (round to nearest), away from under- and overflow; n such
factors compound to at most gamma(n) = n u / (1 - n u) (Higham, *Accuracy and
Stability of Numerical Algorithms*, 2nd ed., Lemma 3.1).  The bounds are
derived where they are used (:mod:`renderers.predicates.shadow`, :mod:`renderers.effects.rounding`,
:mod:`renderers.scene.assumptions`); this module holds the one definition of each
constant they are built from.
"""

from __future__ import annotations

import math
from fractions import Fraction

U = 2.0**-53


def gamma(n: int) -> float:
    """gamma(n) = n u / (1 - n u), correctly rounded: n u and 1 - n u are exact floats, and one division rounds."""
    return n * U / (1.0 - n * U)


def gamma_exact(n: int) -> Fraction:
    """gamma(n) = n u / (1 - n u) as an exact rational."""
    nu = Fraction(n, 2**53)
    return nu / (1 - nu)


def rounded_up(q: Fraction) -> float:
    """The least float64 >= q."""
    x = float(q)
    return x if Fraction(x) >= q else math.nextafter(x, math.inf)
