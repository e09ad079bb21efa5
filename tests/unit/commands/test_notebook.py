"""``notebooks/lab.ipynb``: committed without outputs, and executed end to end (Jupyter's nbclient).

The notebook follows the chapter's Cells 1-8 through the package; executed here, every code cell must
run without an error and show its figures and numbers.  Its budget: about 75 s on 2 cores (measured),
at most 15 minutes per cell before nbclient gives up.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

#: under -n, this module's tests share one worker, so its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_notebook")

nbformat = pytest.importorskip("nbformat", reason="the notebook test needs the test extras (nbformat)")
nbclient = pytest.importorskip("nbclient", reason="the notebook test needs the test extras (nbclient)")

LAB = Path(__file__).resolve().parents[3] / "notebooks" / "lab.ipynb"


def test_the_lab_notebook_is_committed_without_outputs():
    nb = nbformat.read(LAB, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code), \
        "strip the outputs before committing: python3 tests/unit/commands/test_notebook.py --strip"


@pytest.fixture(scope="module")
def executed():
    nb = nbformat.read(LAB, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=900, kernel_name="python3",
                                     resources={"metadata": {"path": str(LAB.parent)}})
    client.execute()
    return nb


def _text(cell) -> str:
    return "".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream")


def _images(cell) -> int:
    return sum("image/png" in o.get("data", {}) for o in cell.outputs)


@pytest.mark.slow
def test_every_cell_of_the_lab_runs_and_shows_its_figures_and_numbers(executed):
    code = [c for c in executed.cells if c.cell_type == "code"]
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    by_cell = {}
    for md, cell in zip(executed.cells, executed.cells[1:], strict=False):
        m = re.match(r"## Cell (\d)", md.source) if md.cell_type == "markdown" else None
        if m and cell.cell_type == "code":
            by_cell[int(m.group(1))] = cell
    assert sorted(by_cell) == list(range(1, 9)), "a heading '## Cell N' before each of the chapter's 8 cells"
    for n, images in {1: 1, 3: 2, 5: 4, 6: 2, 7: 1}.items():
        assert _images(by_cell[n]) >= images, f"Cell {n} shows {_images(by_cell[n])} figures"
    assert re.search(r"200,000 configurations; certified and explicit roots disagree on \d+; the exact answer "
                     r"sides with certified on (\d+)", _text(by_cell[2]))
    assert re.search(r"interior max \|dI\| = \d\.\d{3}e-1\d", _text(by_cell[3]))
    assert "symbolic, fused backend" in _text(by_cell[4])
    assert re.search(r"swept pixels for b_x \+ 0\.02, to first order: [1-9]\d*", _text(by_cell[6]))
    assert re.search(r"raw assembly: .*'nan_pixels': [1-9]\d*", _text(by_cell[7]))
    theorem_lines = re.findall(r"Theorem (\S+) .*: proof (\w+); (\d+) (?:Hypothesis )?examples.*?, (\d+) failures",
                               "".join(_text(c) for c in code))
    assert {t[0] for t in theorem_lines} == {"3.1", "3.2", "3.4", "3.C8a", "3.C8b"}
    assert all(status == "proved" and failures == "0" for _, status, _, failures in theorem_lines)


@pytest.mark.slow
def test_the_lab_s_cell_2_agrees_with_the_exact_answer_wherever_the_two_formulations_disagree(executed):
    cell = next(c for c in executed.cells if c.cell_type == "code" and "cell2_population()" in c.source)
    m = re.search(r"disagree on (\d+); the exact answer sides with certified on (\d+)", _text(cell))
    assert m and m.group(1) == m.group(2)


def strip(path: Path = LAB) -> None:
    """Clear every code cell's outputs and execution count, in place."""
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    nbformat.write(nb, path)


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--strip"]:
        sys.exit("usage: python3 tests/unit/commands/test_notebook.py --strip")
    strip()
