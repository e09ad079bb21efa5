"""docs/scene-errors.md: every way a scene is refused, with the message, as the scene checks say it now."""

from __future__ import annotations

import difflib
import re
from pathlib import Path

import pytest

from reports import error_doc

ROOT = Path(__file__).resolve().parents[3]
DOC = ROOT / "docs" / "scene-errors.md"


def test_docs_scene_errors_md_is_what_the_scene_checks_say_now():
    now, committed = error_doc.document(), DOC.read_text()
    diff = "".join(list(difflib.unified_diff(committed.splitlines(True), now.splitlines(True), "committed", "now"))[:60])
    assert now == committed, (f"docs/scene-errors.md is stale: a message or a verdict changed. Read the diff, then "
                              f"regenerate with `python -m reports.error_doc docs/scene-errors.md`:\n{diff}")


def _keys_in_code() -> set[str]:
    """Every assumption key the scene checks can report, read from their source."""
    text = (ROOT / "renderers" / "scene" / "assumptions.py").read_text() + (ROOT / "renderers" / "scene" / "model.py").read_text()
    keys = set(re.findall(r'Violation\(\s*"([a-z-]+)"', text))
    keys |= set(re.findall(r'self\.fail\(.*, "([a-z-]+)"\)$', text, flags=re.MULTILINE))
    return keys | {"format"}  # fail()'s default


def test_every_assumption_key_the_checks_can_report_has_a_case():
    documented = {key for c in error_doc.FILE_CASES for key, _ in error_doc.file_violations(
        c, error_doc.CHAPTER3.read_text())} | {key for c in error_doc.API_CASES for key, _ in error_doc.api_violations(c)}
    keys = _keys_in_code()
    assert len(keys) >= 15, keys  # the regular expressions still read the checks
    assert keys <= documented, f"no case in reports/error_doc.py reports {sorted(keys - documented)}"


def test_each_case_is_a_scene_the_checks_refuse_and_names_are_unique():
    for cases in (error_doc.FILE_CASES, error_doc.API_CASES, error_doc.READ_CASES):
        names = [c.name for c in cases]
        assert len(names) == len(set(names)), names
    accepted = error_doc.FileCase("nothing-wrong", "the chapter's scene as it is", (("e = 4.0", "e = 4.0"),))
    with pytest.raises(ValueError, match="nothing-wrong: the checks accept this scene"):
        error_doc.file_block(accepted, error_doc.CHAPTER3.read_text())
    readable = error_doc.ReadCase("readable", "the chapter's file", lambda path: path.write_text(
        error_doc.CHAPTER3.read_text()))
    with pytest.raises(ValueError, match="readable: the file is read without an error"):
        error_doc.read_error(readable)
    stale = error_doc.FileCase("stale", "an edit of text the file lacks", (("e = 5.0", "e = 6.0"),))
    with pytest.raises(ValueError, match=re.escape("the edit of 'e = 5.0' no longer applies")):
        error_doc.file_violations(stale, error_doc.CHAPTER3.read_text())


def test_the_command_writes_the_document_whole_and_refuses_a_bad_command_line(tmp_path, capsys):
    out = tmp_path / "errors.md"
    assert error_doc.main([str(out)]) == 0 and out.read_text() == DOC.read_text()
    assert error_doc.main([]) == 2 and "usage: python -m reports.error_doc OUT.md" in capsys.readouterr().err
    link = tmp_path / "link.md"
    link.symlink_to(tmp_path / "elsewhere.md")
    assert error_doc.main([str(link)]) == 2 and "python -m reports.error_doc:" in capsys.readouterr().err
    assert not (tmp_path / "elsewhere.md").exists() and sorted(p.name for p in tmp_path.iterdir()) == [
        "errors.md", "link.md"]
