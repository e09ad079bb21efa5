"""The report's timing arithmetic and the accuracy plot's layout."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from matplotlib.text import Text

from reports import accuracy, performance, render_doc, timing


def _doc(times: dict[str, tuple[float, int]]) -> dict:
    rows = []
    for method, (t, wrong) in times.items():
        rows.append({"family": "generic", "method": method, "n": 1000, "wrong": 0, "seconds_per_million": t,
                     "seconds_per_million_low": t * 0.8, "seconds_per_million_high": t * 1.25})
        rows.append({"family": "grazing", "method": method, "n": 1000, "wrong": wrong, "seconds_per_million": t,
                     "seconds_per_million_low": t, "seconds_per_million_high": t})
    return {"predicate": rows}


CLUSTERED = {  # the slow arithmetics at nearly one time, all never wrong: the labels that used to collide
    "float32 naive": (0.008, 150), "float64 naive": (0.013, 50), "float64 roots": (0.0085, 60),
    "float64 stable": (0.012, 18), "float64 certified": (0.016, 0), "mpmath 30 digits": (70, 0),
    "mpmath 60 digits": (66, 0), "exact rationals": (68, 0),
}


def test_no_two_labels_of_the_accuracy_plot_overlap_even_when_their_points_coincide():
    import matplotlib.pyplot as plt

    fig = accuracy.figure(_doc(CLUSTERED))
    try:
        renderer = fig.canvas.get_renderer()
        ax = fig.axes[0]
        labels = [t for t in ax.texts if t.get_text() in CLUSTERED]
        assert sorted(t.get_text() for t in labels) == sorted(CLUSTERED)
        boxes = []
        for t in labels:
            t.update_positions(renderer)
            boxes.append((t.get_text(), Text.get_window_extent(t, renderer)))
        frame = ax.get_window_extent(renderer)
        for (na, a), (nb, b) in itertools.combinations(boxes, 2):
            assert not a.overlaps(b), f"labels {na!r} and {nb!r} overlap"
        for name, box in boxes:
            assert frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1), f"{name!r} leaves the axes"
    finally:
        plt.close(fig)


def test_every_point_of_the_accuracy_plot_carries_its_timing_interval():
    import matplotlib.pyplot as plt

    fig = accuracy.figure(_doc(CLUSTERED))
    try:
        bars = [c for c in fig.axes[0].containers if hasattr(c, "has_xerr") and c.has_xerr]
        assert len(bars) == len(CLUSTERED)
    finally:
        plt.close(fig)


def test_a_median_interval_contains_the_median_and_narrows_with_more_samples():
    rng = np.random.default_rng(0)
    few = timing.median_interval(rng.lognormal(0, 0.2, 8))
    many = timing.median_interval(rng.lognormal(0, 0.2, 400))
    for q in (few, many):
        assert q["low"] <= q["value"] <= q["high"]
    assert many["high"] - many["low"] < few["high"] - few["low"]


def test_a_ratio_is_stated_only_when_its_interval_excludes_one():
    assert timing.phrase({"ratio": 1.3, "low": 1.2, "high": 1.4}, "A is slower by", "A is faster by") == \
        "A is slower by 1.30x [1.20, 1.40]"
    assert timing.phrase({"ratio": 0.8, "low": 0.7, "high": 0.9}, "A is slower by", "A is faster by") == \
        "A is faster by 1.25x [1.11, 1.43]"
    noisy = timing.phrase({"ratio": 1.05, "low": 0.97, "high": 1.12}, "A is slower by", "A is faster by")
    assert noisy.startswith("within noise") and "+-12%" in noisy


@pytest.mark.parametrize(("low", "median", "high", "verdict"), [
    (1.10, 1.15, 1.19, "met"), (1.10, 1.15, 1.20, "met"),
    (1.17, 1.19, 1.22, "undecided"),  # the median meets the target, the interval does not
    (1.19, 1.21, 1.30, "undecided"), (1.21, 1.26, 1.30, "not met"),
])
def test_a_target_is_met_only_when_its_whole_interval_meets_it(low, median, high, verdict):
    q = {"ratio": median, "low": low, "high": high}
    assert timing.target_verdict(q, "<= 1.2").startswith(verdict)
    mirrored = {"ratio": 60 / median, "low": 60 / high, "high": 60 / low}  # the same question for ">= 50"
    assert timing.target_verdict(mirrored, ">= 50").startswith(verdict)
    assert timing.target_verdict(None, "<= 1.2") == "not measured"


def test_the_report_table_gives_each_target_the_verdict_of_its_own_interval():
    rng = np.random.default_rng(5)
    naive = list(1e-3 * (1 + 0.01 * rng.random(20)))
    fused = list(1e-2 * (1 + 0.01 * rng.random(20)))
    measures = {"predicate": {"seconds": {"naive": naive, "certified": [1.3 * t for t in naive]}},
                "scale-target": {"seconds": {"fused": fused, "numeric": [60 * t for t in fused]}},
                "threads-grid-128": {"cores": 2, "seconds": {"threads 1": [1.5 * t for t in fused], "threads 2": fused}},
                "peer-1024-chapter": {"seconds": {"mitsuba": [5 * t for t in fused], "fused": fused}}}
    perf = {"benchmarks": {"ran": True}, "claims": performance.claims(measures), "load_before": {"1min": 0.1},
            "load_after": {"1min": 0.1}}
    table = next(b for b in render_doc.performance_blocks(perf) if b[0] == "table")
    cells = {row[0]: row[2] for row in table[2]}
    assert cells["certified / naive, 10^6 generic cases"].startswith("<= 1.1: not met"), cells
    assert cells["numeric / fused, ring N = 128, K = 4, 1024^2"].startswith(">= 50: met"), cells
    assert cells["one thread / 2 threads, lattice N = 128, K = 4, 1024^2"].startswith(">= 1.8: not met"), cells
    assert cells["Mitsuba 3 / fused, the chapter scene, 1024^2"].startswith(">= 4: met"), cells
    assert "Mitsuba 3 / fused, lattice N = 512, K = 4, 1024^2" not in cells, "a ratio not measured has no row"


def _process(compile_s: float, first: float, render_s: float) -> dict:
    return {"import_s": 0.2, "first_frame_s": first - 0.2, "compile_s": compile_s, "render_s": render_s,
            "process_to_first_frame_s": first}


def test_the_startup_rows_give_the_compile_once_and_every_scene_s_warm_processes():
    records = {"cold": [_process(6.0, 6.5, 0.01), _process(6.4, 6.9, 0.01), _process(6.2, 6.7, 0.01)],
               "warm": {"field": [_process(0.2, 0.8, 0.05)] * 3, "chapter": [_process(0.1, 0.5, 0.01)] * 3}}
    rows = performance.startup({"startup": {"cold_scene": "chapter", "records": records}})
    assert [r["scene"] for r in rows] == ["chapter", "field"], "the scene the cold rounds drew comes first"
    assert rows[0]["cold"]["median_compile_s"] == 6.2 and rows[0]["cold"]["runs"] == 3
    assert rows[1]["cold"] is None and rows[1]["warm"]["median_overhead_s"] == pytest.approx(0.75)
    perf = {"benchmarks": {"ran": True}, "claims": performance.claims({}), "load_before": {"1min": 0.1},
            "load_after": {"1min": 0.1}, "startup": rows}
    text = [b[1] for b in render_doc.performance_blocks(perf) if b[0] == "p" and "first frame" in b[1]]
    assert "cold kernel cache 6.70 s (compiling 6.2 s" in text[0] and "(field, 256^2), with the cache" in text[1]
    assert performance.startup({}) == [], "no startup measure, no rows"


def test_a_share_whose_interval_reaches_zero_or_below_is_never_stated_as_a_fact():
    assert "within noise" in timing.share_phrase({"ratio": -0.31, "low": -0.5, "high": 0.1}, "shadow tests")
    assert "within noise" in timing.share_phrase({"ratio": 0.05, "low": -0.01, "high": 0.1}, "shadow tests")
    assert timing.share_phrase({"ratio": 0.08, "low": 0.05, "high": 0.11}, "shadow tests") == \
        "shadow tests: 8% [5%, 11%] of the render"


def test_paired_ratios_cancel_drift_that_hits_both_variants_alike():
    drift = np.linspace(1.0, 3.0, 40)  # the machine slows down threefold during the run
    q = timing.paired_ratio(1.2 * drift, drift)
    assert q["low"] == pytest.approx(1.2) and q["high"] == pytest.approx(1.2)
