"""``python -m reports.theorem_doc``: writes docs/theorems.md whole, or exits 2 with one line and writes nothing.

What the document says is checked block by block by tests/theorems/test_registry.py; here, its writing.
"""

from __future__ import annotations

import os

import pytest

from reports import theorem_doc


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(theorem_doc, "document", lambda progress=True: "# The theorems\n")


def test_it_writes_the_document_as_one_whole_file(tmp_path, quick, capsys):
    out = tmp_path / "theorems.md"
    out.write_text("an older document\n")
    assert theorem_doc.main([str(out)]) == 0
    assert out.read_text() == "# The theorems\n" and sorted(os.listdir(tmp_path)) == ["theorems.md"]
    assert f"wrote {out}" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "words"), [
    ([], "usage: python -m reports.theorem_doc OUT.md"),
    (["a.md", "b.md"], "usage:"),
    (["--help"], "usage:"),
    (["{tmp}/missing/theorems.md"], "does not exist"),
])
def test_a_bad_command_line_exits_2_with_one_line_and_writes_nothing(tmp_path, quick, capsys, argv, words):
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert theorem_doc.main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert os.listdir(tmp_path) == []


def test_it_does_not_write_through_a_symbolic_link(tmp_path, quick, capsys):
    target = tmp_path / "elsewhere.md"
    target.write_text("not ours\n")
    link = tmp_path / "theorems.md"
    link.symlink_to(target)
    assert theorem_doc.main([str(link)]) == 2
    assert "symbolic link" in capsys.readouterr().err and target.read_text() == "not ours\n"


def _negated(x):
    """A docstring, which is not the statement."""
    y = -x
    return y


def test_a_control_is_shown_fed_its_own_source_text_whichever_lambda_of_a_line_it_is():
    import sympy as sp
    import z3

    from theorems.proof import Control
    pair = {"f": lambda a, b: a + b, "g": lambda a, b: a - b}  # two lambdas on one line, told apart

    def local(x):
        """Its docstring is left out."""
        return x * 2

    s = sp.Symbol("s")
    control = Control(_a_step, {**pair, "h": local, "k": frozenset({"b", "a"}), "m": (s + 1,), "z": z3.And,
                                "n": _negated, "o": {"x": 1.5}}, "a false statement")
    assert theorem_doc.fed(control) == (
        "f=lambda a, b: a + b, g=lambda a, b: a - b, h=def local(x): return x * 2, k={'a', 'b'}, m=(s + 1,), "
        "z=z3.z3.And, n=tests.unit.commands.test_theorem_doc._negated, o={'x': 1.5}")


def _a_step(**_):
    raise AssertionError("not run")
