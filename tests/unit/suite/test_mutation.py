"""The mutation run's bookkeeping: its sample, its score and interval, and what docs/mutation.md says of survivors."""

from __future__ import annotations

import difflib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.mutation import catalogue, report


def _record(path, n, status, equivalent=None, by="failed"):
    return {"key": f"{path}:{n}:0", "path": path, "line_number": n, "index": 0, "line": f"x = {n}",
            "mutated": f"x = {n + 1}", "status": status, "by": by, "equivalent": equivalent, "sample": 10, "seed": 0,
            "commit": "abc1234"}


def _unsaid(text: str, *phrases: str) -> list[tuple[str, str]]:
    """Each phrase the document does not contain, with the document's line nearest to it (a failure's message)."""
    lines = [line for line in text.split("\n") if line.strip()] or ["(empty document)"]

    def shared(p: str, line: str) -> int:  # the longest run of characters the phrase and the line share
        return difflib.SequenceMatcher(None, p, line, autojunk=False).find_longest_match().size

    return [(p, max(lines, key=lambda line: shared(p, line))) for p in phrases if p not in text]


def _line_with(text: str, phrase: str) -> list[str]:
    return [line for line in text.split("\n") if phrase in line]


def test_a_missing_phrase_is_named_with_the_document_s_nearest_line():
    doc = "# Title\n\n- **Killed:** 3; **survived:** 1\n- other"
    assert _unsaid(doc, "**Killed:** 3", "**Killed:** 2; **survived:** 1") == [
        ("**Killed:** 2; **survived:** 1", "- **Killed:** 3; **survived:** 1")]
    assert _unsaid("", "x") == [("x", "(empty document)")]
    assert _line_with(doc, "survived") == ["- **Killed:** 3; **survived:** 1"]


def test_the_wilson_interval_is_the_textbook_one():
    low, high = catalogue.wilson(90, 100)
    assert low == pytest.approx(0.8256, abs=1e-4) and high == pytest.approx(0.9448, abs=1e-4)
    assert catalogue.wilson(0, 0) == (0.0, 1.0)


def test_the_sample_is_seeded_and_a_subset():
    pop = [catalogue.Mutant(f"m{i % 3}.py", i, 0, "", "") for i in range(100)]
    a, b = catalogue.sample(pop, 10, seed=7), catalogue.sample(list(reversed(pop)), 10, seed=7)
    assert a == b and len(set(a)) == 10 and set(a) <= set(pop)
    assert catalogue.sample(pop, 10, seed=8) != a
    assert sorted(catalogue.sample(pop, 1000, seed=7)) == sorted(pop)


def test_a_smaller_sample_is_the_start_of_a_larger_one_so_a_stopped_run_is_still_random():
    pop = [catalogue.Mutant("m.py", i, 0, "", "") for i in range(6000)]
    for small, large in ((20, 300), (150, 300), (299, 300)):
        assert catalogue.sample(pop, large, seed=0)[:small] == catalogue.sample(pop, small, seed=0), (small, large)


def test_the_score_leaves_argued_equivalents_out_and_reads_its_verdict_from_the_interval():
    records = ([_record("a.py", i, "killed") for i in range(95)] + [_record("a.py", 100, "survived")]
               + [_record("b.py", i, "survived", equivalent="same bits") for i in range(4)])
    s = report.score(records)
    assert (s["killed"], s["survived"], s["equivalent"], s["judged"]) == (95, 1, 4, 96)
    assert s["score"] == pytest.approx(95 / 96) and s["verdict"] == "met", s
    s = report.score([_record("a.py", i, "killed") for i in range(9)] + [_record("a.py", 9, "survived")])
    assert s["verdict"] == "undecided", s  # 90% of 10: the interval is wide
    s = report.score([_record("a.py", i, "killed") for i in range(50)]
                     + [_record("a.py", i, "survived") for i in range(50, 100)])
    assert s["verdict"] == "not met", s


def test_docs_mutation_md_lists_every_survivor_with_its_argument_or_as_a_gap():
    records = [_record("a.py", 1, "killed"), _record("a.py", 2, "survived"),
               _record("b.py", 3, "survived", equivalent="never read"), _record("b.py", 4, "killed", by="timeout")]
    text = report.markdown(records, population=123)
    assert "`a.py:2` (mutation 0, number): `x = 2` → `x = 3`" in text and "**not argued**" in text
    assert "Not argued, by what the mutation changed: number 1." in text
    assert "**equivalent:** never read" in text
    assert "from the core's 123 mutants" in text and "commit `abc1234`" in text
    assert "| `a.py` | 2 | 1 | 1 | 0 | 50.0% |" in text and "| `b.py` | 2 | 1 | 0 | 1 | 100.0% |" in text
    assert "by running past the time limit: 1" in text
    assert "pytest tests/mutation/mutants.py -n auto" in text
    assert "MUTATION_SAMPLE=10 MUTATION_SEED=0" in text  # the rerun draws the same sample


def test_every_core_module_and_its_judging_tests_exist():
    root = catalogue.ROOT
    for path in catalogue.core_paths():
        assert (root / path).is_file(), path
        for node in catalogue.tests_for(path):
            assert (root / node.split("::")[0]).is_file(), (path, node)
    ids = {t for p in catalogue.core_paths() if p.startswith("theorems/") for t in catalogue.tests_for(p)}
    assert "tests/theorems/test_registry.py::test_proof[3.1]" in ids and len(ids) >= 9 * 6


def test_every_registry_test_that_judges_a_theorem_module_is_one_pytest_collects_under_ci():
    # a node id pytest does not collect fails the unmutated baseline, so no mutant of that module could be judged
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                           "tests/theorems/test_registry.py"], cwd=catalogue.ROOT, capture_output=True, text=True,
                          env={**os.environ, "CI": "true"}, check=False)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    collected = set(proc.stdout.split())
    named = {t for p in catalogue.core_paths() if p.startswith("theorems/") for t in catalogue.tests_for(p)
             if t.startswith("tests/theorems/test_registry.py::")}
    assert named and not named - collected, sorted(named - collected)


def test_a_mutant_argued_equivalent_twice_is_refused_by_name(tmp_path):
    entry = '[[equivalent]]\npath = "a.py"\nline = "x = 1"\nmutated = "x = 2"\nwhy = "{}"\n\n'
    one = tmp_path / "one.toml"
    one.write_text(entry.format("first"))
    assert catalogue.equivalents(one) == {("a.py", "x = 1", "x = 2"): "first"}
    two = tmp_path / "two.toml"
    two.write_text(entry.format("first") + entry.format("second"))
    with pytest.raises(ValueError, match=r"two.toml argues a.py's mutant 'x = 2' \(of 'x = 1'\) more than once"):
        catalogue.equivalents(two)


def test_every_argued_equivalent_names_a_line_of_a_core_module():
    for (path, line, _mutated), why in catalogue.equivalents().items():
        assert path in catalogue.core_paths() and why.strip(), (path, line)
        assert line in Path(catalogue.ROOT / path).read_text(), f"{path} no longer has the line {line!r}"


def test_each_survivor_is_told_by_what_its_mutation_changed():
    assert report.kind('f("a b")', 'f("XXa bXX")') == "string"
    assert report.kind("q = conic()", "q = None") == "value to None"
    assert report.kind("x * 2.0**-53", "x * 2.0**-54") == "number"
    assert report.kind("a < b", "a <= b") == "operator or keyword"


def test_a_result_is_reused_only_for_the_same_mutation_on_the_same_committed_code():
    m = catalogue.Mutant("a.py", 1, 0, "x = 1", "x = 2")
    record = {"commit": "abc1234", "line": "x = 1", "mutated": "x = 2", "status": "killed"}
    assert catalogue.reusable(record, m, "abc1234")
    assert not catalogue.reusable(record, m, "def5678")  # the code changed: judge it again
    assert not catalogue.reusable({**record, "mutated": "x = 3"}, m, "abc1234")  # another mutation at that place
    assert not catalogue.reusable({**record, "commit": "abc1234 with uncommitted changes"}, m,
                                  "abc1234 with uncommitted changes")  # uncommitted code is never the same twice


def test_the_report_command_refuses_a_missing_or_empty_results_folder_and_a_missing_out_folder(tmp_path, capsys):
    for argv, words in (([str(tmp_path / "nowhere")], "is not a folder of mutation results"),
                        ([str(tmp_path)], "no mutation results in"),):
        with pytest.raises(SystemExit) as info:
            report.main(argv)
        assert info.value.code == 2 and words in capsys.readouterr().err, argv
    (tmp_path / "r.json").write_text(json.dumps(_record("a.py", 1, "killed")))
    with pytest.raises(SystemExit) as info:
        report.main([str(tmp_path), "--out", str(tmp_path / "no" / "mutation.md")])
    assert info.value.code == 2 and "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()
    (tmp_path / "r.json").write_text(json.dumps({**_record("theorems/self_shadow.py", 1, "killed"),
                                                "commit": "0000000"}))
    with pytest.raises(SystemExit) as info:
        report.main([str(tmp_path), "--out", str(tmp_path / "mutation.md")])
    assert info.value.code == 2 and "the results name a commit this repository does not hold" in capsys.readouterr().err
    assert not (tmp_path / "mutation.md").exists()


def test_a_survivor_judged_again_keeps_its_first_verdict_and_the_report_gives_both_scores():
    records = [_record("a.py", i, "killed") for i in range(8)]
    again = {**_record("a.py", 8, "killed"), "commit": "def5678",
             "first": {"status": "survived", "commit": "abc1234", "line_number": 8}}
    gone = {**_record("a.py", 9, "removed"), "commit": "def5678",
            "first": {"status": "survived", "commit": "abc1234", "line_number": 9}}
    records += [again, gone]
    now, before = report.score(records), report.score(report.first(records))
    assert (now["killed"], now["judged"], now["removed"]) == (9, 9, 1), now
    assert (before["killed"], before["judged"], before["removed"]) == (8, 10, 0), before
    text = report.markdown(records, population=50)
    # the verdict on the core is the first judgement's; the survivors' new verdicts are reported without one
    assert not (gap := _unsaid(
        text, "**Score of the core, as first judged** (`abc1234`: 10): 8 killed of 10 non-equivalent, **80.0%**",
        "2 of the first verdicts' survivors were judged again on `def5678`",
        "(1 now killed, 1 on lines deleted since): 9 killed of 9, 100.0%", "so it is no evidence on the target",
        "(killed / sampled, as first judged): 80.0%")), gap
    assert not _line_with(text, "**Score** (killed / non-equivalent)"), _line_with(text, "**Score** (killed")
    assert "**line deleted since** (def5678): survived on abc1234" in text
    # and the table by module counts the first verdicts too, saying so
    assert ("Each mutant's first verdict, as the score of the core counts it.\n\n"
            "| module | sampled | killed | survived | equivalent | score |\n|---|---|---|---|---|---|\n"
            "| `a.py` | 10 | 8 | 2 | 0 | 80.0% |") in text, _unsaid(text, "| `a.py` | 10 | 8 | 2 | 0 | 80.0% |",
                                                      "Each mutant's first verdict, as the score of the core counts it.")


def test_a_recorded_mutant_is_found_again_after_its_line_has_moved(tmp_path):
    (tmp_path / "m.py").write_text("a = 1\nb = a + 2\n")
    (m,) = [catalogue.described(x, tmp_path) for x in catalogue.mutants_of("m.py", tmp_path) if x.line == "b = a + 2"
            and x.index == 0]
    record = {"path": "m.py", "line_number": m.line_number + 1, "index": 0, "line": m.line, "mutated": m.mutated}
    before = "a = 1\nb = a + 2\n"
    (tmp_path / "m.py").write_text("z = 0\n\na = 1\nb = a + 2\n")
    moved = catalogue.relocate(record, tmp_path, before)
    assert moved is not None and (moved.line_number, moved.mutated) == (m.line_number + 2, m.mutated)
    (tmp_path / "m.py").write_text("a = 1\n")
    assert catalogue.relocate(record, tmp_path, before) is None
    # the same line elsewhere, between other lines, is another mutant: not the recorded one
    (tmp_path / "m.py").write_text("c = 3\nb = a + 2\nd = 4\n")
    assert catalogue.relocate(record, tmp_path, before) is None


def test_a_theorem_module_is_judged_by_the_test_files_of_the_copy_being_run(tmp_path):
    (tmp_path / "tests" / "theorems").mkdir(parents=True)
    without = catalogue.tests_for("theorems/self_shadow.py", tmp_path)
    assert not any(t.startswith("tests/theorems/test_self_shadow.py") for t in without), without
    (tmp_path / "tests" / "theorems" / "test_self_shadow.py").write_text("")
    assert catalogue.tests_for("theorems/self_shadow.py", tmp_path)[-1] == "tests/theorems/test_self_shadow.py"


_MODULE = '''"""A theorem."""

import math

# ----
# Proof
# ----


def a_step():
    return 1 + 1


# ----
# Strategies
# ----

X = 2 + 2
'''


def test_a_theorem_module_s_core_is_its_proof_section_alone():
    lines = _MODULE.split("\n")
    core = catalogue.proof_lines(_MODULE)
    assert [lines[i] for i in core if lines[i].strip()] == ["# ----", "def a_step():", "    return 1 + 1", "# ----"]
    assert not catalogue.in_core("theorems/self_shadow.py", lines.index("X = 2 + 2"), _MODULE)
    assert catalogue.in_core("theorems/self_shadow.py", lines.index("    return 1 + 1"), _MODULE)
    assert catalogue.in_core("renderers/scene/model.py", lines.index("X = 2 + 2"), _MODULE)  # a renderer's whole module
    with pytest.raises(ValueError, match="one '# Proof' section, not 0"):
        catalogue.proof_lines(_MODULE.replace("# Proof", "# Steps"))


def test_every_proof_step_and_negative_control_of_a_theorem_module_lies_in_its_core():
    import importlib
    import inspect

    for name in catalogue.THEOREM_MODULES:
        module = importlib.import_module(f"theorems.{name}")
        core = catalogue.proof_lines(inspect.getsource(module))
        steps = {c.step for c in module.THEOREM.controls()} | {module.THEOREM.controls, module.THEOREM.prove}
        own = [f for f in steps if f.__module__ == module.__name__]
        assert own, name
        for f in own:
            first, length = inspect.getsourcelines(f)[1] - 1, len(inspect.getsourcelines(f)[0])
            assert first in core and first + length - 1 in core, (name, f.__name__, first + 1, core)


def test_the_population_holds_the_renderers_whole_and_the_theorem_modules_proof_sections_only():
    pop = catalogue.population()
    for path in catalogue.core_paths():
        mine = [m for m in pop if m.path == path]
        every = catalogue.mutants_of(path)
        if path in catalogue.CORE:
            assert len(mine) == len(every), path
        else:
            core = catalogue.proof_lines((catalogue.ROOT / path).read_text())
            assert mine and all(m.line_number in core for m in mine) and len(mine) < len(every), path


def test_a_record_of_a_strategy_line_judged_before_the_core_was_narrowed_is_reported_apart(tmp_path):
    import subprocess

    def git(*a):
        subprocess.run(["git", *a], cwd=tmp_path, check=True, capture_output=True)

    (tmp_path / "theorems").mkdir()
    (tmp_path / "theorems" / "self_shadow.py").write_text(_MODULE)
    git("init", "-q")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "--allow-empty", "-m", "0")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "1")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=tmp_path, capture_output=True,
                            text=True).stdout.strip()
    lines = _MODULE.split("\n")
    step = {**_record("theorems/self_shadow.py", lines.index("    return 1 + 1") + 1, "killed"), "commit": commit}
    data = {**_record("theorems/self_shadow.py", lines.index("X = 2 + 2") + 1, "survived"), "commit": commit}
    (tmp_path / "theorems" / "self_shadow.py").write_text("")  # the file now: the record is read at its commit
    assert catalogue.recorded_in_core(step, tmp_path) and not catalogue.recorded_in_core(data, tmp_path)
    assert catalogue.recorded_in_core(_record("renderers/scene/model.py", 1, "killed"), tmp_path)
    assert not catalogue.recorded_in_core(_record("a.py", 1, "killed"), tmp_path)
    text = report.markdown([step], population=5, outside=[data])
    assert not (gap := _unsaid(text, "**Killed:** 1; **survived:** 0", "1 of them fall outside the core (below)",
                               "## Outside the core", "0 killed of 1 (0 argued equivalent): 0.0%")), gap
    assert f"`theorems/self_shadow.py:{data['line_number']}` (mutation 0)" in text.split("## Outside the core")[1]


def test_the_population_at_a_commit_is_read_from_that_commit_not_from_the_files_now(tmp_path):
    import shutil
    import subprocess

    def git(*a):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *a], cwd=tmp_path, check=True,
                       capture_output=True)

    for path in catalogue.core_paths():
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(catalogue.ROOT / path, tmp_path / path)
    git("init", "-q")
    git("add", ".")
    git("commit", "-q", "-m", "core")
    then = len(catalogue.population(tmp_path))
    with open(tmp_path / "renderers" / "formulas" / "algebra.py", "a") as f:
        f.write("\n\nEXTRA = 1 + 2\n")  # two more mutants now, none at the commit
    assert len(catalogue.population(tmp_path)) > then
    assert len(catalogue.population_at("HEAD", tmp_path)) == then
    # a core module added after the commit had no mutants then: the population at the commit is the other files'
    floats = [m for m in catalogue.population(tmp_path) if m.path == "renderers/formulas/floats.py"]
    git("rm", "-q", "renderers/formulas/floats.py")
    git("commit", "-q", "-m", "before floats.py")
    assert floats and len(catalogue.population_at("HEAD", tmp_path)) == then - len(floats)
    with pytest.raises(subprocess.CalledProcessError):  # and a commit the repository does not hold is an error
        catalogue.population_at("0" * 40, tmp_path)


def test_the_report_command_scores_the_core_and_lists_a_run_s_other_records_apart(tmp_path, capsys):
    import subprocess

    text = subprocess.run(["git", "show", "HEAD:theorems/self_shadow.py"], cwd=catalogue.ROOT, capture_output=True,
                          text=True, check=True).stdout
    proof = catalogue.proof_lines(text)
    outside = next(i for i in range(proof.stop + 5, len(text.split("\n"))) if text.split("\n")[i].strip())
    records = [{**_record("renderers/scene/model.py", 10, "killed"), "commit": "HEAD"},
               {**_record("theorems/self_shadow.py", proof.start + 5, "killed"), "commit": "HEAD"},
               {**_record("theorems/self_shadow.py", outside + 1, "survived"), "commit": "HEAD"}]
    for k, r in enumerate(records):
        (tmp_path / f"{k}.json").write_text(json.dumps(r))
    out = tmp_path / "mutation.md"
    assert report.main([str(tmp_path), "--out", str(out)]) == 0
    doc = out.read_text()
    assert not (gap := _unsaid(doc, "**Killed:** 2; **survived:** 0", "1 of them fall outside the core (below)",
                               "## Outside the core")), gap
    below = doc.split("## Outside the core")[1]
    assert f"`theorems/self_shadow.py:{outside + 1}`" in below, _unsaid(below, f"`theorems/self_shadow.py:{outside + 1}`")
    assert "2/2 killed as first judged, 100.0%" in capsys.readouterr().out


def _argnames(names) -> tuple[str, ...]:
    """pytest.mark.parametrize's argument names, given as "a", "a, b" or ("a", "b")."""
    return tuple(n.strip() for n in names.split(",")) if isinstance(names, str) else tuple(names)


def test_a_theorem_module_s_mutants_are_judged_by_every_registry_test_parametrized_by_theorem():
    # a registry test added for each theorem and left out of REGISTRY_TESTS would judge no mutant (as the z3-question
    # test was, until seed 5)
    import inspect

    from tests.theorems import test_registry

    per_theorem = {name for name, f in inspect.getmembers(test_registry, inspect.isfunction) if name.startswith("test_")
                   and any(m.name == "parametrize" and "theorem" in _argnames(m.args[0])
                           for m in getattr(f, "pytestmark", []))}
    assert len(per_theorem) >= 7 and per_theorem == set(catalogue.REGISTRY_TESTS), (
        sorted(per_theorem ^ set(catalogue.REGISTRY_TESTS)))


def test_every_theorem_module_of_the_registry_is_in_the_core_with_no_list_to_keep():
    import theorems

    ours = [name for name in theorems.modules() if name.startswith("theorems.")]
    assert len(ours) >= 9
    assert {f"{name.replace('.', '/')}.py" for name in ours} <= set(catalogue.core_paths())
