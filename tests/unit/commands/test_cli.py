"""``symrender``: exit codes, messages, and no file on failure."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from renderers import Scene
from reports.cli import main

ROOT = Path(__file__).resolve().parents[3]
CHAPTER3 = (ROOT / "scenes" / "chapter3.toml").read_text()


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_render_writes_the_image_and_the_chamber_map(tmp_path, capsys):
    img, cham = tmp_path / "a.png", tmp_path / "c.png"
    code, out, _ = run(["render", "--size", "16", "--out", str(img), "--chambers", str(cham)], capsys)
    assert code == 0
    assert img.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cham.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "16x16" in out


def test_render_with_the_fused_backend_reports_its_compile_time_apart(tmp_path, capsys):
    img = tmp_path / "f.png"
    code, out, _ = run(["render", "--size", "32", "--method", "symbolic", "--backend", "fused", "--out", str(img)],
                       capsys)
    assert code == 0 and img.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "backend fused" in out and re.search(r", \d+\.\d{3} s( after \d+\.\d s loading or compiling the kernel)?\)", out)


@pytest.mark.parametrize("edit, words", [
    (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 0.7]"), "spheres A and B intersect"),
    (("radius = 0.32", "raduis = 0.32"), "unknown key 'raduis'"),
    (("[camera]", "[camera"), "is not valid TOML"),
    (('model = "blinn"', 'model = "gouraud"'), "shading model 'gouraud' is unknown"),
])
def test_a_bad_scene_exits_2_with_a_message_and_writes_no_file(tmp_path, capsys, edit, words):
    scene = tmp_path / "s.toml"
    scene.write_text(CHAPTER3.replace(*edit, 1))
    out = tmp_path / "out.png"
    code, _, err = run(["render", "--scene", str(scene), "--size", "8", "--out", str(out)], capsys)
    assert code == 2
    assert words in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == [scene], "a failed run left a file behind"


@pytest.mark.parametrize("args, words", [
    (["render", "--size", "0"], "must be positive"),
    (["render", "--size", "8", "--width", "8", "--height", "8"], "not both"),
    (["render", "--width", "8"], "go together"),
    (["render", "--scene", "no/such/file.toml"], "does not exist"),
    (["render", "--size", "8", "--out", "no/such/dir/x.png"], "does not exist"),
    (["render", "--size", "8", "--method", "numeric", "--backend", "fused"], "--backend applies to --method symbolic"),
    (["render", "--size", "8", "--backend", "fused", "--assembly", "raw"], "use backend 'numpy' or 'auto'"),
])
def test_a_bad_option_exits_2_with_a_message(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(args, capsys)
    assert code == 2 and words in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["render", "--method", "magic"], ["render", "--size", "ten"], ["frobnicate"]])
def test_argparse_rejections_exit_2_in_one_paragraph(args, capsys):
    with pytest.raises(SystemExit) as info:
        main(args)
    err = capsys.readouterr().err
    assert info.value.code == 2 and "symrender: error:" in err and "Traceback" not in err


HEAVY = ("numba", "sympy", "mpmath", "hypothesis", "matplotlib", "z3")


@pytest.mark.parametrize("argv", [["--help"], ["render", "--help"], ["census", "--help"], ["warm", "--help"]])
def test_the_command_line_answers_help_without_loading_numba_sympy_or_hypothesis(argv):
    script = (f"import sys\nfrom reports.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
              f"print(sorted(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, check=False)
    assert proc.returncode == 0 and "usage: symrender" in proc.stdout, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "[]", proc.stderr


def test_every_option_with_a_default_shows_it_in_its_help():
    import argparse

    from reports.cli import build_parser

    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    checked = 0
    for name, sub in commands.choices.items():
        text = " ".join(sub.format_help().split())
        for action in sub._actions:
            if action.option_strings and action.default not in (None, False, argparse.SUPPRESS):
                shown = str(action.default)
                assert shown in text and "default" in " ".join((action.help or "").split()) + text, (name, action)
                checked += 1
    assert checked >= 8
    render_help = " ".join(commands.choices["render"].format_help().split())
    assert "(default symbolic: the fused kernel where numba is present, certified shadows" in render_help


def test_render_defaults_to_the_symbolic_method_on_the_fused_kernel(tmp_path, capsys):
    img = tmp_path / "d.png"
    code, out, _ = run(["render", "--size", "16", "--out", str(img)], capsys)
    assert code == 0 and "method symbolic, backend fused" in out


def test_warm_loads_or_compiles_every_kernel_and_says_where_they_are(capsys):
    from renderers.machine.cache import cache_root

    code, out, _ = run(["warm"], capsys)
    lines = out.splitlines()
    assert code == 0 and [line.split(":")[0] for line in lines[:-1]] == [
        "the fused tile kernel", "the fused point kernel", "the filtered shadow predicates", "the light gradients",
        "the quadrature's halvings"]
    assert str(cache_root()) in lines[-1]


def test_warm_leaves_no_kernel_of_the_runtime_to_compile_later():
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import renderers
    from renderers import _warm

    list(_warm.warm())
    modules = [importlib.import_module(info.name)
               for info in pkgutil.walk_packages(renderers.__path__, "renderers.")]  # every module of the runtime
    kernels = {f"{m.__name__}.{name}": fn for m in modules for name, fn in vars(m).items()
               if isinstance(fn, CPUDispatcher) and fn.py_func.__module__ == m.__name__}
    called = {name: bool(fn.signatures) for name, fn in kernels.items() if fn.targetoptions.get("inline") != "always"}
    assert len(called) >= 10 and all(called.values()), [name for name, ok in called.items() if not ok]


def test_the_installed_command_runs_as_a_module(tmp_path):
    out = tmp_path / "x.png"
    proc = subprocess.run([sys.executable, "-m", "reports", "render", "--size", "4", "--out", str(out)],
                          capture_output=True, text=True, cwd=ROOT, check=False)
    assert proc.returncode == 0, proc.stderr
    assert out.exists()


def test_census_prints_the_ledger_and_writes_json(tmp_path, capsys):
    out = tmp_path / "ledger.json"
    code, text, _ = run(["census", "--size", "24", "--json", str(out)], capsys)
    assert code == 0
    assert "interior max" in text and "arbitration" in text and "raw assembly" in text
    import json

    data = json.loads(out.read_text())
    row = data["census"][0]["rows"][0]
    assert row["size"] == [24, 24] and row["methods"] == ["numeric", "symbolic"]
    assert row["raw_assembly"]["nan_on_surface"] > 0
    assert sum(row["arbitration"].values()) == row["flips"]


@pytest.mark.parametrize("args, words", [
    (["census", "--methods", "numeric"], "two renderer names"),
    (["census", "--methods", "numeric,magic"], "unknown method 'magic'"),
    (["census", "--size", "0"], "must be positive"),
])
def test_census_rejects_bad_options_with_exit_2(tmp_path, capsys, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(args, capsys)
    assert code == 2 and words in err


def test_verify_one_theorem_writes_the_documented_json(tmp_path, capsys):
    out = tmp_path / "v.json"
    code, text, _ = run(["verify", "--theorem", "3.4", "--profile", "dev", "--json", str(out)], capsys)
    assert code == 0 and "3.4" in text and "proved" in text
    import json

    doc = json.loads(out.read_text())
    (t,) = doc["theorems"]
    assert set(t) >= {"id", "title", "proof", "evidence", "necessity", "findings"}
    assert t["proof"]["status"] == "proved" and t["proof"]["steps"]
    assert set(t["evidence"]) >= {"examples", "hard_examples", "failures", "oracle"}
    assert all(set(n) >= {"hypothesis", "counterexample"} for n in t["necessity"])
    # a negative control for each of its 3 proof steps (two for the step of two checks), each rejected with a message
    assert [c["step"] for c in t["controls"]] == [s["name"] for s in t["proof"]["steps"]] + [
        "quadratic_part_is_negative_definite"]
    assert all(c["rejected"] and c["message"] for c in t["controls"])
    assert "4/4" in text


def test_verify_fails_a_theorem_whose_proof_step_accepts_its_false_statement(capsys, monkeypatch):
    # a step made a no-op (check(True)) accepts its negative control: verify exits 1 and names it
    from dataclasses import replace

    import theorems
    from theorems import conic_silhouette, proof

    def delta_is_quadratic_in_the_pixel(degree=2):
        proof.check(True, "a no-op")
        return proof.step("Delta_B is of degree 2", "sympy Poly")

    controls = [proof.Control(delta_is_quadratic_in_the_pixel, c.falsified, c.statement)
                if c.step.__name__ == delta_is_quadratic_in_the_pixel.__name__ else c
                for c in conic_silhouette.negative_controls()]
    planted = replace(conic_silhouette.THEOREM, controls=lambda: controls)
    monkeypatch.setattr(theorems, "get", lambda theorem_id: planted)
    code, text, err = run(["verify", "--theorem", "3.4", "--profile", "dev"], capsys)
    assert code == 1, (code, text, err)
    assert "3/4" in text and "delta_is_quadratic_in_the_pixel accepted a false statement" in err + text


def test_verify_rejects_an_unknown_theorem_or_profile(capsys):
    assert run(["verify", "--theorem", "9.9"], capsys)[0] == 2
    assert run(["verify", "--profile", "fast"], capsys)[0] == 2


def _png_pixels(path: Path):
    import zlib

    import numpy as np

    data = path.read_bytes()
    chunks, i = [], 8
    width = height = 0
    while i < len(data):
        n = int.from_bytes(data[i:i + 4], "big")
        kind, body = data[i + 4:i + 8], data[i + 8:i + 8 + n]
        if kind == b"IHDR":
            width, height = int.from_bytes(body[:4], "big"), int.from_bytes(body[4:8], "big")
        elif kind == b"IDAT":
            chunks.append(body)
        i += 12 + n
    raw = np.frombuffer(zlib.decompress(b"".join(chunks)), dtype=np.uint8).reshape(height, 1 + 3 * width)
    assert (raw[:, 0] == 0).all(), "the project writes unfiltered rows"
    return raw[:, 1:].reshape(height, width, 3).astype(int)


def test_try_1_from_the_cli_shadows_off_lifts_the_shadow_and_leaves_agreement_untouched(tmp_path, capsys):
    on, off = tmp_path / "on.png", tmp_path / "off.png"
    assert run(["render", "--size", "64", "--method", "symbolic", "--out", str(on)], capsys)[0] == 0
    assert run(["render", "--size", "64", "--method", "symbolic", "--no-shadows", "--out", str(off)], capsys)[0] == 0
    a, b = _png_pixels(on), _png_pixels(off)
    assert (b >= a).all(), "turning shadows off darkened a pixel"
    assert (b > a).any(), "turning shadows off changed nothing: no shadow to lift"
    code, out, _ = run(["census", "--size", "64", "--no-shadows"], capsys)
    assert code == 0 and "(shadows off)" in out
    assert re.search(r"\b64\s+\S+\s+\S+\s+0\s", out), f"flips appeared with shadows off:\n{out}"


def test_try_2_from_the_cli_light_2_off_removes_its_chambers(tmp_path, capsys):
    import numpy as np

    from renderers import Scene, render
    from renderers.formulas.chambers import chamber_colours, lit_of

    cham = tmp_path / "c.png"
    code, _, _ = run(["render", "--size", "48", "--method", "symbolic", "--disable-light", "L2",
                      "--out", str(tmp_path / "i.png"), "--chambers", str(cham)], capsys)
    assert code == 0
    off = render(Scene.default().toggled(disabled=["L2"]), 48, method="symbolic")
    full = render(Scene.default(), 48, method="symbolic")
    assert (_png_pixels(cham) == np.asarray(chamber_colours(off.chambers, 2, 2), dtype=int)).all()
    assert lit_of(full.chambers, 2, 1).any() and not lit_of(off.chambers, 2, 1).any(), "light 2's lit bit survived"
    assert set(np.unique(off.chambers)) != set(np.unique(full.chambers)), "the chamber set did not change"


def test_try_5_from_the_cli_raw_assembly_shows_cross_chamber_nans_and_regularized_heals_them(tmp_path, capsys):
    code, out, _ = run(["render", "--size", "32", "--method", "symbolic", "--assembly", "raw",
                        "--out", str(tmp_path / "raw.png")], capsys)
    assert code == 0 and re.search(r"[1-9]\d* pixel\(s\) are NaN", out)
    code, out, _ = run(["render", "--size", "32", "--method", "symbolic", "--assembly", "regularized",
                        "--out", str(tmp_path / "reg.png")], capsys)
    assert code == 0 and "NaN" not in out


@pytest.mark.parametrize("args, words", [
    (["render", "--method", "numeric", "--assembly", "raw"], "--assembly applies to --method symbolic, not numeric"),
    (["render", "--method", "exact", "--shadow", "naive"], "--shadow applies to --method numeric or symbolic"),
    (["render", "--method", "symbolic", "--backend", "fused", "--assembly", "raw"], "select assembly only"),
    (["render", "--disable-light", "L9"], "no light named 'L9'; the scene's lights are L1, L2"),
    (["census", "--disable-light", "sun"], "no light named 'sun'"),
])
def test_a_bad_experiment_flag_exits_2_naming_it(tmp_path, capsys, args, words):
    code, _, err = run([*args, "--size", "8"] + (["--out", str(tmp_path / "x.png")] if args[0] == "render" else []),
                       capsys)
    assert code == 2 and words in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_the_census_writes_docs_census_md_from_its_own_run(tmp_path, capsys):
    md = tmp_path / "census.md"
    code, _, _ = run(["census", "--size", "16", "--size", "24", "--markdown", str(md)], capsys)
    assert code == 0
    text = md.read_text()
    assert "symrender census --size 16 --size 24 --markdown" in text and "do not edit by hand" in text
    rows = [line for line in text.splitlines() if line.startswith("| chapter-3 default scene |")]
    assert [r.split("|")[2].strip() for r in rows] == ["16", "24"]
    assert "grows on" in text


def test_the_shipped_docs_census_md_is_generated_not_hand_kept():
    text = (ROOT / "docs" / "census.md").read_text()
    assert "do not edit by hand" in text
    command = text.split("```sh\n", 1)[1].split("\n```", 1)[0]
    assert command.startswith("symrender census ") and "--markdown docs/census.md" in command


def test_derivative_writes_its_figure_and_says_what_it_traced(tmp_path, capsys):
    fig = tmp_path / "d.png"
    code, out, err = run(["derivative", "--param", "B.center.x", "--size", "16", "--out", str(fig)], capsys)
    assert code == 0, err
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "d/d B.center.x at 16x16" in out and "silhouette" in out and "shadow" in out


@pytest.mark.parametrize("args, words", [
    (["--param", "B.centre.x"], "unknown scene parameter 'B.centre.x'; this scene has e, A.center.x"),
    (["--param", "e", "--size", "0"], "must be positive"),
    (["--param", "e", "--size", "600"], "more than this module differentiates"),
    (["--param", "e", "--size", "8", "--width", "8", "--height", "8"], "not both"),
])
def test_derivative_refuses_a_bad_parameter_or_size_with_exit_2_and_no_file(tmp_path, capsys, args, words):
    fig = tmp_path / "d.png"
    code, _, err = run(["derivative", *args, "--out", str(fig)], capsys)
    assert code == 2 and words in err and "Traceback" not in err
    assert "differentiating" not in err, "the work was announced before the arguments were checked"
    assert not fig.exists()


def test_derivative_refuses_a_non_png_name_before_any_work(tmp_path, capsys):
    code, _, err = run(["derivative", "--param", "e", "--out", str(tmp_path / "d.jpg")], capsys)
    assert code == 2 and "must end in .png" in err and "differentiating" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_step_that_takes_seconds_shows_its_elapsed_time_moving(monkeypatch):
    import io
    import time

    from reports import _progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    monkeypatch.setattr(_progress, "TICK", 0.05)
    with _progress.Progress(1, "kernels", delay=0.2) as bar:
        bar.now("the fused tile kernel")
        time.sleep(0.1)
        assert screen.getvalue() == ""  # within the delay: nothing drawn
        time.sleep(0.5)
        bar.step("the fused tile kernel")
    frames = [f for f in screen.getvalue().split("\r") if "kernels" in f]
    assert len(frames) >= 3 and "the fused tile kernel" in frames[0] and frames[-1].count("1/1") == 1


@pytest.mark.parametrize("value", ["0", "-2", "many"])
def test_a_thread_count_numba_would_refuse_is_exit_2_before_any_work(tmp_path, capsys, monkeypatch, value):
    monkeypatch.setenv("NUMBA_NUM_THREADS", value)
    code, _, err = run(["render", "--size", "8", "--out", str(tmp_path / "x.png")], capsys)
    assert code == 2 and "NUMBA_NUM_THREADS" in err and repr(value) in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_render_takes_a_thread_count_and_draws_the_same_image_with_any(tmp_path, capsys):
    images = []
    for threads in ("1", "3"):
        out = tmp_path / f"t{threads}.png"
        code, _, err = run(["render", "--size", "24", "--threads", threads, "--out", str(out)], capsys)
        assert code == 0, err
        images.append(out.read_bytes())
    assert images[0] == images[1]


@pytest.mark.parametrize("args, words", [
    (["--threads", "0"], "threads must be a whole number from 1 to 1024, not 0"),
    (["--threads", "2", "--method", "numeric"], "--threads applies to --method symbolic, not numeric"),
])
def test_a_bad_thread_count_is_exit_2_with_one_line(tmp_path, capsys, args, words):
    code, _, err = run(["render", "--size", "8", *args, "--out", str(tmp_path / "x.png")], capsys)
    assert code == 2 and words in err and "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_the_census_takes_a_thread_count_and_its_ledger_is_the_same_with_any(tmp_path, capsys):
    ledgers = []
    for threads in ("1", "2"):
        out = tmp_path / f"c{threads}.json"
        code, _, err = run(["census", "--size", "16", "--threads", threads, "--json", str(out)], capsys)
        assert code == 0, err
        ledgers.append(json.loads(out.read_text()))
    assert ledgers[0] == ledgers[1]


def test_serve_refuses_a_bad_thread_count_with_exit_2_before_it_listens(capsys):
    code, _, err = run(["serve", "--port", "0", "--threads", "0"], capsys)
    assert code == 2 and "threads must be a whole number from 1 to 1024, not 0" in err and "Traceback" not in err


def test_the_live_simulator_renders_the_same_state_with_any_thread_count():
    from reports import simulator as sim

    base = Scene.default()
    state = sim.default_state(base)
    one, two = sim.render_state(base, state, threads=1), sim.render_state(base, state, threads=2)
    assert one.symbolic.image.tobytes() == two.symbolic.image.tobytes()
    assert (one.symbolic.chambers == two.symbolic.chambers).all()
