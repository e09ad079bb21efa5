"""Timings a reader can trust: interleaved pairs, ratios with bootstrap intervals, claims only where supported.

The machine is shared: its speed drifts between minutes.  So variants that
are compared are timed interleaved, A, B, A, B, ... (``tests/bench/_interleave.py``
runs them that way on pytest-benchmark's own timer), and a ratio is computed
*pair by pair*, from rounds adjacent in time, which cancels the drift.  Its
estimate is the median of the pair ratios; its interval, a percentile
bootstrap of that median over the pairs (seeded, so the same timings give the
same interval).

A sentence about a ratio (``phrase``) states a saving or a cost only when
the whole interval lies on one side of 1; otherwise it says "within noise",
with the interval's half-width.  A share of a total is treated the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: bootstrap resamples and the interval's coverage
RESAMPLES = 2000
COVERAGE = 0.95
SEED = 20261213


def paired_ratio(numerator: Sequence[float], denominator: Sequence[float]) -> dict:
    """The ratio numerator / denominator from paired rounds: median, bootstrap interval, rounds."""
    a = np.asarray(numerator, dtype=np.float64)
    b = np.asarray(denominator, dtype=np.float64)
    n = min(a.size, b.size)
    if n == 0:
        return {"ratio": None, "low": None, "high": None, "pairs": 0}
    r = a[:n] / b[:n]
    rng = np.random.default_rng(SEED)
    idx = rng.integers(0, n, size=(RESAMPLES, n))
    medians = np.median(r[idx], axis=1)
    lo, hi = np.quantile(medians, [(1 - COVERAGE) / 2, (1 + COVERAGE) / 2])
    return {"ratio": float(np.median(r)), "low": float(lo), "high": float(hi), "pairs": int(n)}


def median_interval(samples: Sequence[float]) -> dict:
    """The median of repeated timings with its percentile-bootstrap interval (seeded): {value, low, high, n}."""
    x = np.asarray(samples, dtype=np.float64)
    if x.size == 0:
        return {"value": None, "low": None, "high": None, "n": 0}
    rng = np.random.default_rng(SEED)
    medians = np.median(x[rng.integers(0, x.size, size=(RESAMPLES, x.size))], axis=1)
    lo, hi = np.quantile(medians, [(1 - COVERAGE) / 2, (1 + COVERAGE) / 2])
    return {"value": float(np.median(x)), "low": float(lo), "high": float(hi), "n": int(x.size)}


def interval_cell(value: float, low: float, high: float) -> str:
    """'1.23 [1.2, 1.3]': a measured time with its interval, for tables."""
    return f"{value:.3g} [{low:.2g}, {high:.2g}]"


def share(part: Sequence[float], whole: Sequence[float]) -> dict:
    """1 - part / whole from paired rounds (what removing ``part``'s work saves of ``whole``), with its interval."""
    q = paired_ratio(part, whole)
    if q["ratio"] is None:
        return q
    return {"ratio": 1.0 - q["ratio"], "low": 1.0 - q["high"], "high": 1.0 - q["low"], "pairs": q["pairs"]}


def supported(q: dict | None) -> str:
    """'above' or 'below' when the whole interval lies on that side of 1, else 'noise'."""
    if not q or q.get("ratio") is None:
        return "unmeasured"
    if q["low"] > 1.0:
        return "above"
    if q["high"] < 1.0:
        return "below"
    return "noise"


def target_verdict(q: dict | None, target: str) -> str:
    """Whether a ratio meets a target such as '<= 1.2' or '>= 50', as far as its interval says.

    'met' when the whole interval is on the target's side, 'not met' when the
    whole interval is past it, and otherwise 'undecided', with the interval:
    the median alone never decides.
    """
    if not q or q.get("ratio") is None:
        return "not measured"
    op, bound = target.split()
    bound_v = float(bound)
    good, bad = (q["high"] <= bound_v, q["low"] > bound_v) if op == "<=" else (q["low"] >= bound_v, q["high"] < bound_v)
    if good:
        return f"met: the whole interval {interval(q)} is {op} {bound}"
    if bad:
        return f"not met: the whole interval {interval(q)} is past {bound}"
    return f"undecided: the interval {interval(q)} contains {bound}"


def interval(q: dict | None, unit: str = "x") -> str:
    if not q or q.get("ratio") is None:
        return "not measured"
    return f"{q['ratio']:.2f}{unit} [{q['low']:.2f}, {q['high']:.2f}]"


def phrase(q: dict | None, faster: str, slower: str) -> str:
    """A sentence only as strong as the interval: 'X is 1.4x faster [1.3, 1.5]' or 'within noise (+-4%)'."""
    if not q or q.get("ratio") is None:
        return "not measured"
    side = supported(q)
    if side == "above":
        return f"{faster} {interval(q)}"
    if side == "below":
        inv = {"ratio": 1 / q["ratio"], "low": 1 / q["high"], "high": 1 / q["low"]}
        return f"{slower} {interval(inv)}"
    half = max(q["high"] - 1.0, 1.0 - q["low"])
    return f"within noise (ratio {interval(q)}, +-{100 * half:.0f}%)"


def share_phrase(q: dict | None, what: str) -> str:
    """'what is 8% [5%, 11%] of the render' only when the interval excludes 0; never a negative share as fact."""
    if not q or q.get("ratio") is None:
        return f"{what}: not measured"
    if q["low"] > 0:
        return f"{what}: {100 * q['ratio']:.0f}% [{100 * q['low']:.0f}%, {100 * q['high']:.0f}%] of the render"
    return f"{what}: within noise (interval {100 * q['low']:.0f}% to {100 * q['high']:.0f}%)"


def growth_exponent(ns: Sequence[float], seconds: Sequence[float]) -> dict:
    """The exponent p of seconds ~ n^p by least squares in log-log, with a bootstrap interval over the points."""
    x = np.log(np.asarray(ns, dtype=np.float64))
    y = np.log(np.asarray(seconds, dtype=np.float64))
    if x.size < 2:
        return {"exponent": None, "low": None, "high": None, "points": int(x.size)}
    p = float(np.polyfit(x, y, 1)[0])
    rng = np.random.default_rng(SEED)
    fits = []
    for _ in range(RESAMPLES):
        idx = rng.integers(0, x.size, x.size)
        if np.unique(x[idx]).size < 2:
            continue
        fits.append(np.polyfit(x[idx], y[idx], 1)[0])
    lo, hi = (np.quantile(fits, [(1 - COVERAGE) / 2, (1 + COVERAGE) / 2]) if fits else (math.nan, math.nan))
    return {"exponent": p, "low": float(lo), "high": float(hi), "points": int(x.size)}
