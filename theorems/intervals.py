"""Interval arithmetic on float64 arrays, rounded outward: the floating-point stage of the theorems' oracles.

An :class:`Interval` holds arrays ``lo <= hi`` that enclose, element by element,
one exact real number each.  Every operation rounds to nearest (IEEE 754, as
numpy does on this hardware) and then steps each end one float outward
(:func:`numpy.nextafter`).  That encloses the exact result of the operation on
any reals of its operands' intervals:

* ``+ - * /`` and ``sqrt`` are correctly rounded, so the rounded end is within
  half a unit in the last place of the exact extreme, and a step outward moves a
  whole unit; among subnormals the error is at most half their fixed spacing
  and the step is that spacing, so the argument holds there too;
* the extremes of ``+ - * /`` over a box of operands are at its corners, and
  ``sqrt`` is increasing, so the rounded corners bound the whole range;
* an overflow rounds to infinity, whose step back is the largest float, below
  the exact value; an undefined corner (``inf - inf``, ``0 * inf``) makes the
  result the whole line.

It is the filter of a filtered predicate (Shewchuk's, CGAL's): a sign is
certain where the interval excludes 0, and everything else goes to the exact
stage.  An exact 0 is never certain here, so every tie reaches exact
arithmetic.  The technique is independent of the certified predicate the
renderers run (:mod:`renderers.predicates.shadow`, a static bound gamma(n) on one
formula), which the oracles built on this module check.
``tests/property/oracles/test_intervals.py`` checks each operation's enclosure against
exact rationals, across the double range.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_DOWN, _UP = -np.inf, np.inf
def _quiet() -> np.errstate:
    """Overflow, underflow and undefined corners are part of the arithmetic (the module's docstring): quiet."""
    return np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore")


def _outward(lo: np.ndarray, hi: np.ndarray) -> Interval:
    """One step outward from round-to-nearest ends; an undefined end (NaN) is unbounded (fmax and fmin return
    their other operand for a NaN, and every other value unchanged)."""
    lo = np.nextafter(lo, _DOWN)
    hi = np.nextafter(hi, _UP)
    return Interval(np.fmax(lo, _DOWN), np.fmin(hi, _UP))


def _corners(products: list[np.ndarray]) -> Interval:
    lo = np.minimum.reduce(products)  # NaN propagates: an undefined corner leaves the result unbounded
    hi = np.maximum.reduce(products)
    return _outward(lo, hi)


class Interval:
    """[lo, hi] element by element, each enclosing one exact real (see the module's docstring)."""

    __slots__ = ("hi", "lo")
    __array_priority__ = 1000  # numpy scalars and arrays on the left defer to the reflected operations

    def __init__(self, lo: Any, hi: Any) -> None:
        self.lo = np.asarray(lo, dtype=np.float64)
        self.hi = np.asarray(hi, dtype=np.float64)

    @classmethod
    def point(cls, value: Any) -> Interval:
        """Floats taken as exact numbers: a zero-width interval."""
        v = np.asarray(value, dtype=np.float64)
        return cls(v, v)

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    # -- arithmetic ------------------------------------------------------------------------
    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Any) -> Interval:
        o = _interval(other)
        with _quiet():
            return _outward(self.lo + o.lo, self.hi + o.hi)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Interval:
        o = _interval(other)
        with _quiet():
            return _outward(self.lo - o.hi, self.hi - o.lo)

    def __rsub__(self, other: Any) -> Interval:
        return _interval(other) - self

    def __mul__(self, other: Any) -> Interval:
        if other is self:
            return self.square()
        if isinstance(other, (int, float)) and other in (0, 1, -1):
            # exact whatever the interval: every real it encloses is finite
            return Interval.point(np.zeros_like(self.lo)) if other == 0 else (self if other == 1 else -self)
        o = _interval(other)
        with _quiet():
            return _corners([self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi])

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Interval:
        o = _interval(other)
        apart = (o.lo > 0) | (o.hi < 0)
        with _quiet():
            q = _corners([self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi])
        return Interval(np.where(apart, q.lo, _DOWN), np.where(apart, q.hi, _UP))

    def square(self) -> Interval:
        """x * x for the same x in both factors: never negative (tighter than the product of two intervals)."""
        with _quiet():
            a, b = self.lo * self.lo, self.hi * self.hi
        straddles = (self.lo < 0) & (self.hi > 0)
        lo = np.where(straddles, 0.0, np.minimum(a, b))
        r = _outward(lo, np.maximum(a, b))
        return Interval(np.maximum(r.lo, 0.0), r.hi)

    def sqrt(self) -> Interval:
        """The square root of the part at or above 0 (callers take it only where the number is certainly >= 0)."""
        r = _outward(np.sqrt(np.maximum(self.lo, 0.0)), np.sqrt(np.maximum(self.hi, 0.0)))
        return Interval(np.maximum(r.lo, 0.0), r.hi)

    # -- certain signs ---------------------------------------------------------------------
    def positive(self) -> np.ndarray:
        """Where the number is certainly > 0."""
        return self.lo > 0

    def negative(self) -> np.ndarray:
        """Where the number is certainly < 0."""
        return self.hi < 0

    def sign(self) -> np.ndarray:
        """+1 or -1 where the sign is certain, 0 where the interval holds 0 (undecided, or an exact 0)."""
        return self.positive().astype(np.int8) - self.negative().astype(np.int8)


def _interval(v: Any) -> Interval:
    return v if isinstance(v, Interval) else Interval.point(v)


def where(mask: np.ndarray, a: Interval, b: Interval) -> Interval:
    """``a`` where ``mask``, ``b`` elsewhere."""
    return Interval(np.where(mask, a.lo, b.lo), np.where(mask, a.hi, b.hi))


def enclose(values: Any, exact: np.ndarray) -> Interval:
    """Floats that are the nearest doubles of some reals: points where ``exact`` says the float is the real,
    one float either side elsewhere."""
    v = np.asarray(values, dtype=np.float64)
    wide = _outward(v, v)
    return Interval(np.where(exact, v, wide.lo), np.where(exact, v, wide.hi))
