"""What the mutation run mutates, which tests judge each mutant, and how a mutant is made.

The mutants are mutmut's (its operators and its ids: a line's text, the index of
the mutation on it, the line number), taken from mutmut 2.5.1's library
(``pip install -e ".[mutation]"``).  mutmut 3 rewrites every function into a
trampoline that numba cannot compile, so the ``@jit`` kernels would be out of
its reach; 2.5.1 mutates the source text, which every kernel is compiled from.

The core is the renderers' modules in ``CORE``, and the
proof steps of the theorem modules (each one's section headed ``# Proof``:
its steps and their negative controls, :func:`proof_lines`).  A theorem
module's other sections, its Hypothesis strategies, its checks against an
oracle and its necessity cases, are the tests' own code: a mutant there
changes what is tested, not what runs.

Each core module is judged by the tests written for it (``CORE``), so the score
says how well those tests guard their module; the whole suite can only kill
more.  The run takes a seeded random sample of all mutants of the core
(:func:`sample`), so its score is an estimate with a stated interval.
"""

from __future__ import annotations

import importlib
import math
import random
import re
import subprocess
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

from theorems import READING_ORDER, profiles

ROOT = Path(__file__).resolve().parents[2]
#: the argued equivalent mutants (file, line text, index, why), read by :func:`equivalents`
EQUIVALENTS = Path(__file__).with_name("equivalent.toml")

#: each core module and the tests that judge its mutants: the tests written for it
CORE: dict[str, tuple[str, ...]] = {
    # shadow.lit is Cell 8(a)'s product, whose property (3.C8a) is its test
    "renderers/predicates/shadow.py": ("tests/property/predicates/test_shadow_methods.py", "tests/unit/predicates/test_oracle.py",
                            "tests/theorems/test_registry.py::test_property[3.C8a]", "tests/unit/scene/test_bad_input.py"),
    # half_width is the camera's, tested with the scene
    # and the proofs that run its formulas symbolically (Theorems 3.1, 3.2, 3.3c, 3.4, 3.C8b)
    "renderers/formulas/algebra.py": ("tests/property/predicates/test_shadow_methods.py", "tests/property/effects/test_rounding_radii.py",
                             "tests/unit/predicates/test_oracle.py", "tests/unit/scene/test_scene.py",
                             *(f"tests/theorems/test_registry.py::test_proof[{t}]" for t in ("3.1", "3.2", "3.3c",
                                                                                              "3.4", "3.C8b")),
                             # its Vector alias is read only by the type checker
                             "tests/unit/suite/test_style.py::test_mypy_finds_no_type_error_in_the_package"),
    # the standard model's u and gamma(n), which the shadow filter's and the scene checks' bounds are built from
    "renderers/formulas/floats.py": ("tests/property/predicates/test_shadow_methods.py", "tests/unit/scene/test_bad_input.py"),
    "renderers/predicates/exact.py": ("tests/unit/predicates/test_oracle.py", "tests/property/symbolic/test_symbolic_agreement.py",
                           "tests/unit/suite/test_records.py"),
    "renderers/audit/census.py": ("tests/unit/predicates/test_oracle.py", "tests/property/symbolic/test_symbolic_agreement.py",
                            "tests/property/audit/test_boundaries.py", "tests/unit/scene/test_bad_input.py", "tests/unit/suite/test_records.py"),
    "renderers/effects/analysis.py": ("tests/property/effects/test_effects.py", "tests/unit/scene/test_scene.py", "tests/unit/suite/test_records.py",
                             "tests/unit/machine/test_memory.py"),
    # docs/scene-errors.md states every message of the checks
    "renderers/scene/assumptions.py": ("tests/unit/scene/test_scene.py", "tests/unit/scene/test_bad_input.py",
                                 "tests/unit/scene/test_error_doc.py"),
    "renderers/scene/model.py": ("tests/unit/scene/test_scene.py", "tests/unit/scene/test_bad_input.py", "tests/unit/scene/test_error_doc.py",
                           "tests/unit/suite/test_records.py"),
    "renderers/formulas/expressions.py": ("tests/unit/formulas/test_codegen.py", "tests/unit/symbolic/test_symbolic.py", "tests/unit/suite/test_records.py"),
}
#: the theorem modules of this repository, read from the registry's reading order (a new theorem is mutated with
#: no edit here): each judged by the registry's tests of its own theorem (:func:`tests_for`)
THEOREM_MODULES = tuple(name.removeprefix("theorems.") for name in READING_ORDER)
#: the registry's tests parametrized by a theorem's id
REGISTRY_TESTS = ("test_proof", "test_every_proof_step_rejects_a_statement_known_to_be_false", "test_property",
                  "test_necessity", "test_pinned_counterexamples_still_break_the_claim",
                  "test_docs_theorems_md_states_each_theorem_and_its_corrections_as_its_module_does",
                  "test_every_step_that_checks_a_z3_verdict_records_the_question_it_asked")


@dataclass(frozen=True, order=True)
class Mutant:
    """One mutmut mutant: ``path``'s line ``line_number`` (0-based), the ``index``-th mutation on it."""

    path: str
    line_number: int
    index: int
    line: str
    mutated: str

    @property
    def key(self) -> str:
        return f"{self.path}:{self.line_number + 1}:{self.index}"


def core_paths() -> tuple[str, ...]:
    return tuple(CORE) + tuple(f"theorems/{m}.py" for m in THEOREM_MODULES)


#: the heading of the section of a theorem module that the core holds
PROOF_HEADING = "# Proof"


def proof_lines(source: str) -> range:
    """The 0-based numbers of the lines of a theorem module's proof section: after its ``# Proof`` heading (a line
    under a ``# ----`` rule), up to the next such heading."""
    lines = source.split("\n")
    heads = [i for i, text in enumerate(lines) if i > 0 and lines[i - 1].startswith("# ----")
             and re.fullmatch(r"# \w.*", text)]
    start = [i for i in heads if lines[i].rstrip() == PROOF_HEADING]
    if len(start) != 1:
        raise ValueError(f"a theorem module has one {PROOF_HEADING!r} section, not {len(start)}")
    return range(start[0] + 1, min((i for i in heads if i > start[0]), default=len(lines)))


def in_core(path: str, line_number: int, source: str) -> bool:
    """Whether the 0-based line ``line_number`` of ``path`` (whose text is ``source``) is in the core."""
    return path in CORE or line_number in proof_lines(source)


def tests_for(path: str, root: Path = ROOT) -> tuple[str, ...]:
    """The pytest node ids that judge ``path``'s mutants, in the copy of the repository at ``root`` (a run's scratch
    copy: a test file added to the repository during the run is not in it)."""
    if path in CORE:
        return CORE[path]
    name = Path(path).stem
    theorem = importlib.import_module(f"theorems.{name}").THEOREM
    ids = [f"tests/theorems/test_registry.py::{t}[{part}]" for t in REGISTRY_TESTS
           for part in (profiles.part_ids(theorem, "ci") if t == "test_property" else [theorem.id])]
    ids.append(f"tests/theorems/test_registry.py::test_every_registered_module_is_complete[theorems.{name}]")
    own = root / "tests" / "theorems" / f"test_{name}.py"
    return (*ids, *([f"tests/theorems/{own.name}"] if own.exists() else []))


def _mutmut():
    try:
        import mutmut
    except ImportError:
        raise SystemExit('the mutation run needs mutmut 2.5.1: pip install -e ".[mutation]"') from None
    return mutmut


def mutants_of(path: str, root: Path = ROOT) -> list[Mutant]:
    """Every mutant mutmut makes of ``path``, in the file's order (``mutated`` is filled in by :func:`described`)."""
    mm = _mutmut()
    source = (root / path).read_text()
    ids = mm.list_mutations(mm.Context(source=source, filename=path))
    return [Mutant(path, i.line_number, i.index, i.line.strip(), "") for i in ids]


def described(m: Mutant, root: Path = ROOT) -> Mutant:
    """``m`` with its mutated line's text."""
    source = (root / m.path).read_text()
    lines, new = source.split("\n"), apply(source, m).split("\n")
    return replace(m, mutated=new[m.line_number].strip() if len(new) == len(lines) else "(lines changed)")


def mutate(source: str, path: str, line: str, index: int, line_number: int, mm=None) -> str:
    """``source`` with the one mutation mutmut names (line text, index, line number) applied."""
    mm = mm or _mutmut()
    mid = mm.RelativeMutationID(line=line, index=index, line_number=line_number, filename=path)
    context = mm.Context(source=source, mutation_id=mid, filename=path)
    mutated, count = mm.mutate(context)
    if count != 1:
        raise ValueError(f"mutmut applied {count} mutations for {path}:{line_number + 1}:{index}, not one")
    return mutated


def apply(source: str, m: Mutant) -> str:
    """``source`` (the file ``m.path`` as it is) with mutant ``m`` applied."""
    line = source.split("\n")[m.line_number]
    return mutate(source, m.path, line, m.index, m.line_number)


def population(root: Path = ROOT, paths: list[str] | None = None) -> list[Mutant]:
    """Every mutant of the core (or of its files ``paths``): of the renderers' core modules, and of the theorem
    modules' proof sections."""
    out = []
    for path in core_paths() if paths is None else paths:
        source = (root / path).read_text()
        out += [m for m in mutants_of(path, root) if in_core(path, m.line_number, source)]
    return out


def population_at(commit: str, root: Path = ROOT) -> list[Mutant]:
    """The :func:`population` of the core as it was at ``commit`` (its files read with git)."""
    import tempfile

    commit = commit.split()[0]
    subprocess.run(["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=root, capture_output=True, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        held = []
        for path in core_paths():
            if subprocess.run(["git", "cat-file", "-e", f"{commit}:{path}"], cwd=root, capture_output=True).returncode:
                continue  # a core module added since: the core then had none of its mutants (its code was elsewhere)
            text = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=root, capture_output=True, text=True,
                                  check=True).stdout
            (Path(tmp) / path).parent.mkdir(parents=True, exist_ok=True)
            (Path(tmp) / path).write_text(text)
            held.append(path)
        return population(Path(tmp), held)


def recorded_in_core(record: dict, root: Path = ROOT) -> bool:
    """Whether a run's record is of a mutant in the core, as its file was at the record's (first) commit: a run
    before the core was narrowed to the proof sections also judged the theorem modules' other sections."""
    if record["path"] not in core_paths():
        return False
    if record["path"] in CORE:
        return True
    commit = (record.get("first") or record)["commit"].split()[0]
    source = subprocess.run(["git", "show", f"{commit}:{record['path']}"], cwd=root, capture_output=True,
                            text=True, check=True).stdout
    return in_core(record["path"], (record.get("first") or record)["line_number"] - 1, source)


def sample(mutants: list[Mutant], n: int, seed: int) -> list[Mutant]:
    """A seeded simple random sample of ``n`` mutants (all of them if there are fewer), in the order drawn.

    ``random.sample`` draws one by one, so with one seed the first k of a
    larger sample are the sample of k: a run stopped early is still a random
    sample, and a run with a larger ``n`` reuses a smaller one's results.
    """
    ordered = sorted(mutants)
    return random.Random(seed).sample(ordered, min(n, len(ordered)))


def sampled(n: int, seed: int, root: Path = ROOT) -> list[Mutant]:
    """The run's mutants: :func:`sample` of the :func:`population`, each :func:`described`."""
    return [described(m, root) for m in sample(population(root), n, seed)]


def relocate(record: dict, root: Path = ROOT, before: str | None = None) -> Mutant | None:
    """A recorded mutant in the current files: the same mutation of the same line text between the same neighbours
    as in ``before`` (the file when the mutant was recorded; by default read from git at the record's commit),
    nearest the recorded line, since lines move as code is added above them.  None when no such line is left."""
    if not (root / record["path"]).exists():
        return None
    if before is None:
        before = subprocess.run(["git", "show", f"{record['commit'].split()[0]}:{record['path']}"], cwd=root,
                                capture_output=True, text=True, check=True).stdout
    then, now = before.split("\n"), (root / record["path"]).read_text().split("\n")

    def neighbours(lines: list[str], i: int) -> tuple[str, str]:
        return (lines[i - 1].strip() if i > 0 else "", lines[i + 1].strip() if i + 1 < len(lines) else "")

    context = neighbours(then, record["line_number"] - 1)
    same = [described(m, root) for m in mutants_of(record["path"], root)
            if m.line == record["line"].strip() and m.index == record["index"]
            and neighbours(now, m.line_number) == context]
    same = [m for m in same if m.mutated == record["mutated"].strip()]
    return min(same, key=lambda m: abs(m.line_number + 1 - record["line_number"]), default=None)


def reusable(record: dict, m: Mutant, commit: str) -> bool:
    """Whether an earlier result stands for ``m`` now: the same mutation judged on the same committed code."""
    same = (record.get("commit"), record.get("line"), record.get("mutated")) == (commit, m.line, m.mutated)
    return same and "uncommitted" not in commit


def equivalents(path: Path = EQUIVALENTS) -> dict[tuple[str, str, str], str]:
    """(file, line text, mutated line text) -> the argument that the mutant changes no behaviour."""
    if not path.exists():
        return {}
    out: dict[tuple[str, str, str], str] = {}
    for e in tomllib.loads(path.read_text()).get("equivalent", []):
        key = (e["path"], e["line"].strip(), e["mutated"].strip())
        if key in out:  # one mutant, one argument: a second would silently replace the first
            raise ValueError(f"{path.name} argues {e['path']}'s mutant {key[2]!r} (of {key[1]!r}) more than once")
        out[key] = e["why"]
    return out


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval (95% by default) for k successes in n trials."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))
