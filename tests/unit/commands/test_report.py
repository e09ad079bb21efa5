"""``symrender report``: schema, figures, numbers equal to the API, atomic writes, a real browser."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import theorems
from renderers import Scene, census, render
from reports import report
from reports.live import chromium as _chromium

#: under -n, this module's tests share one worker, so its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_report")

SCHEMA = json.loads((Path(report.__file__).parent / "schema.json").read_text())


ROOT = Path(__file__).resolve().parents[3]
#: what the wheel is built from: the project file, the README it names, and the three packages
WHEEL_SOURCES = ("pyproject.toml", "README.md", "renderers", "theorems", "reports")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The quick report as a user of the built wheel makes it: the wheel installed alone (no checkout on the
    path), run from an empty folder outside the repository."""
    work = tmp_path_factory.mktemp("wheel")
    (work / "src").mkdir()
    for name in WHEEL_SOURCES:  # built from a copy: pip writes its build folders beside the sources
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy2
        copy(ROOT / name, work / "src" / name, **({"ignore": shutil.ignore_patterns("__pycache__", "latest")}
                                                 if (ROOT / name).is_dir() else {}))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "-w", str(work / "dist"), str(work / "src")], check=True,
                   capture_output=True)
    wheel = next((work / "dist").glob("symbolic_rendering-*.whl"))
    subprocess.run([*pip, "install", "--no-deps", "--target", str(work / "site"), str(wheel)], check=True,
                   capture_output=True)
    empty = work / "empty"
    empty.mkdir()
    env = {**os.environ, "PYTHONPATH": str(work / "site"), "CI": "true"}
    where = subprocess.run([sys.executable, "-c", "import renderers, reports, theorems\n"
                            "print(renderers.__file__, reports.__file__, theorems.__file__)"],
                           cwd=empty, env=env, capture_output=True, text=True, check=True).stdout.split()
    assert all(Path(p).is_relative_to(work / "site") for p in where), where
    out = empty / "latest"
    proc = subprocess.run([sys.executable, "-m", "reports", "report", "--quick", "--scene",
                           str(ROOT / "scenes" / "chapter3.toml"), "--out", str(out)],
                          cwd=empty, env=env, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert sorted(p.name for p in empty.iterdir()) == ["latest"], "the report wrote outside its folder"
    return out, json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_report_json_validates_against_its_schema(built):
    out, _ = built
    jsonschema.validate(json.loads((out / "report.json").read_text()), SCHEMA)


@pytest.mark.slow
def test_the_report_records_where_its_time_went_by_section_and_each_theorem_by_part(built):
    out, doc = built
    sec = doc["environment"]["sections"]
    side = sec["side_by_side"]
    assert sorted(side["theorems"]) == sorted(t.id for t in theorems.registry())
    for tid, parts in side["theorems"].items():
        assert all(parts[k] >= 0 for k in ("proof", "property", "necessity", "controls")), (tid, parts)
        # the task's own clock includes its parts' (and the profile's loading)
        assert parts["seconds"] >= parts["proof"] + parts["property"] + parts["necessity"] + parts["controls"] - 0.05
    assert set(side["sections"]) == {"scene chapter3", "derivatives", "effects"}
    assert set(sec["one_at_a_time"]) == {"simulator", "accuracy", "performance"}
    assert side["busy_seconds"] == pytest.approx(sum(t["seconds"] for t in side["theorems"].values())
                                                 + sum(side["sections"].values()), abs=0.1)
    # and the page says it: one row per theorem and section
    md = (out / "report.md").read_text()
    assert "## Where this run's time went" in md
    assert all(f"| theorem {tid} |" in md for tid in side["theorems"])


@pytest.mark.slow
def test_the_report_opens_with_a_summary_that_answers_the_three_questions_with_its_own_numbers(built):
    out, doc = built
    assert list(doc)[:2] == ["schema_version", "summary"]
    s = doc["summary"]
    cert = [r for r in doc["accuracy"]["predicate"] if r["method"] == "float64 certified" and r["family"] != "generic"]
    assert s["A1"]["numbers"]["hard_cases"] == sum(r["n"] for r in cert) > 0
    assert s["A2"]["numbers"]["certified_wrong"] == sum(r["wrong"] for r in cert) == 0
    assert s["A2"]["numbers"]["hard_examples"] == sum(t["evidence"]["hard_examples"] for t in doc["theorems"]["theorems"])
    assert s["A2"]["numbers"]["stable"] and s["A2"]["answer"][0].startswith("Yes, in this run")
    work = doc["effects"][0]["work"]
    row = s["A3"]["numbers"]["scenes"][0]
    assert row["identical"] and row["culled"] == len(doc["effects"][0]["culled"]) > 0
    assert row["shadow_tests_saved"] == 1 - work["shadow_tests"]["culled"] / work["shadow_tests"]["full"] > 0
    # run from the wheel, outside a checkout: the benchmarks cannot run, and the summary says why
    assert not doc["performance"]["benchmarks"]["ran"]
    assert "did not run" in " ".join(s["A1"]["answer"]) and "source checkout" in " ".join(s["A1"]["answer"])
    assert [v["id"] for v in s["theorems"]] == [t.id for t in theorems.registry()]
    assert all(v["verdict"] == "proved and held" for v in s["theorems"])
    md, page = (out / "report.md").read_text(), (out / "index.html").read_text()
    first = md[:3000]
    assert all(f"**{q}." in first for q in ("A1", "A2", "A3")) and "certified" in first and "cull" in first
    assert md.index("## Summary") < md.index("## Theorems") and page.index("id=summary") < page.index("id=theorems")
    for target in re.findall(r"\]\(#([\w-]+)\)", md.split("## Theorems")[0]):
        assert f'<a id="{target}"></a>' in md, target
    for target in re.findall(r"href='#([\w-]+)'", page):
        assert re.search(rf"id=(?:'{target}'|{target}\b)", page), target


@pytest.mark.slow
def test_the_accuracy_table_compares_each_backend_with_every_shadow_test_on_it(built):
    from renderers.predicates.shadow import METHODS

    renders = built[1]["accuracy"]["renders"]
    backends = {r["backend"] for r in renders}
    assert backends == {"numeric", "symbolic, numpy reference", "symbolic, fused kernel"}
    for backend in backends:
        assert sorted(r["shadow"] for r in renders if r["backend"] == backend) == sorted(METHODS)
    assert all(r["wrong_chambers"] == 0 for r in renders if r["shadow"] == "certified")


@pytest.mark.slow
def test_every_figure_the_html_references_exists(built):
    out, _ = built
    html = (out / "index.html").read_text()
    refs = re.findall(r"src='([^']+)'", html)
    assert len(refs) >= 9
    for ref in refs:
        assert (out / ref).is_file(), ref
        assert (out / ref).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "report.md").read_text().startswith("# Chapter 3")


@pytest.mark.slow
def test_the_report_s_numbers_are_what_the_api_returns(built):
    _, doc = built
    scene = Scene.default()
    row = doc["scenes"][0]["census"][0]
    n = row["size"][0]
    c = census(render(scene, n, method="numeric"), render(scene, n, method="symbolic"))
    assert row["interior_max"] == c.interior_max and row["flips"] == c.flips
    assert row["raw_assembly"]["nan_pixels"] == render(scene, n, method="symbolic", assembly="raw", cull=False).stats["nan_pixels"]
    assert [t["id"] for t in doc["theorems"]["theorems"]] == [t.id for t in theorems.registry()]
    assert all(t["proof"]["status"] == "proved" for t in doc["theorems"]["theorems"])
    from renderers.predicates import shadow
    from theorems.inputs.families import population

    b = population("grazing", doc["accuracy"]["config"]["population"], seed=0)
    truth = np.array([shadow.exact_blocked(*b.row(i)) for i in range(len(b))])
    naive = next(r for r in doc["accuracy"]["predicate"] if r["family"] == "grazing" and r["method"] == "float64 naive")
    assert naive["wrong"] == int((shadow.blocked(b.p, b.l, b.c, b.r, method="naive") != truth).sum()) > 0
    assert doc["effects"][0]["culled"], "the chapter scene culls two shadow tests"


@pytest.mark.slow
def test_the_derivatives_section_states_checks_that_held_in_its_own_run(built):
    d = built[1]["derivatives"]
    assert d["window"] and all(r["within"] for r in d["window"])
    assert all(r["points_error"] > r["tolerance"] for r in d["window"]), "point samples miss the boundary part"
    assert d["swept"]["disagree_outside_ambiguous"] == 0 and d["swept"]["exact"] > 0
    assert d["smooth_vs_numeric"]["max_relative"] < 1e-6
    assert set(d["figures"]) == {"derivative", "swept", "transport"}


@pytest.mark.slow
def test_the_live_simulator_section_has_the_page_s_screenshot_and_its_measured_steps(built):
    out, doc = built
    d = doc["simulator"]
    assert d["self_test"]["passed"] and d["self_test"]["cases"] == 200
    assert d["steps"] == len(range(d["steps"])) > 0 and 0 < d["server_ms"]["min"] <= d["server_ms"]["median"]
    if _chromium() is None:
        assert d["figure"] is None and "Chromium is not installed" in d["note"]
    else:
        assert d["note"] is None, d["note"]
        assert (out / d["figure"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "Live simulator" in (out / "report.md").read_text()


def test_a_failed_report_leaves_the_previous_one_whole(tmp_path, monkeypatch):
    from reports._files import replace_folder

    out = tmp_path / "latest"
    with replace_folder(out) as work:  # a previous report, with its manifest
        (work / "index.html").write_text("previous")

    def boom(*args, **kwargs):
        (args[2] / "report.json").write_text("{partial")
        raise RuntimeError("interrupted")

    monkeypatch.setattr(report, "build", boom)
    with pytest.raises(RuntimeError):
        report.write([("chapter3", Scene.default())], out, quick=True)
    assert (out / "index.html").read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["latest"], "a temporary folder was left behind"


@pytest.mark.slow
def test_the_html_page_loads_in_headless_chromium_with_every_image_decoded(built, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's chromium)")
    out, _ = built
    page = (out / "index.html").resolve()
    n_images = len(re.findall(r"<img ", page.read_text()))
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--virtual-time-budget=5000", "--dump-dom", page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    if proc.returncode != 0 and not proc.stdout:
        pytest.skip(f"Chromium could not start: {proc.stderr[-300:]}")
    assert f"decoded {n_images} of {n_images} images" in proc.stdout, proc.stdout[-500:]
    console_errors = [l for l in proc.stderr.splitlines() if "CONSOLE" in l and ("ERROR" in l or "Uncaught" in l)]
    assert not console_errors, console_errors
