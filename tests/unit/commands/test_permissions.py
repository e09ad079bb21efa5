"""Permissions, really enforced: read-only folders and caches as an unprivileged process meets them.

The suite usually runs as root, for whom the kernel grants every write
(CAP_DAC_OVERRIDE), so a read-only folder tested as root proves nothing.
These tests run each command without any capability (``setpriv`` clears the
bounding set, so the command is root by number only and the permission bits
bind it as they bind any user); run as a user already, they run it directly.
Where neither is possible they are skipped with the reason, never passed.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from renderers.machine.cache import cache_root
from renderers.machine.jit import source_digest

ROOT = Path(__file__).resolve().parents[3]
DROP = ["setpriv", "--bounding-set=-all", "--inh-caps=-all", "--no-new-privs"]
READ_ONLY = stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP | stat.S_IROTH | stat.S_IXOTH


@pytest.fixture
def place() -> Iterator[Path]:
    """A folder an unprivileged process can reach (pytest's own tmp_path is root's, mode 0700)."""
    folder = Path(tempfile.mkdtemp(prefix="symrender-permissions-"))
    folder.chmod(0o755)
    yield folder
    for p in [folder, *folder.rglob("*")]:
        if p.is_dir() and not p.is_symlink():
            p.chmod(0o755)
    shutil.rmtree(folder)


def _prefix(place: Path) -> list[str]:
    """How to run a command unprivileged here, or skip with the reason."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        pytest.skip("running as root and setpriv (util-linux) is not installed: no way to drop the capabilities")
    probe = place / "probe"
    probe.mkdir()
    probe.chmod(READ_ONLY)
    proc = subprocess.run([*DROP, sys.executable, "-c", f"open({str(probe / 'x')!r}, 'w')"], capture_output=True,
                          text=True, check=False)
    if proc.returncode == 0 or "PermissionError" not in proc.stderr:
        pytest.skip(f"setpriv could not drop this root process's capabilities here: {proc.stderr.strip()[-300:]}")
    return DROP


def _symrender(place: Path, *args: str, cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "SYMRENDER_CACHE": str(cache), "HOME": str(place)}
    return subprocess.run([*_prefix(place), sys.executable, "-m", "reports", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, check=False, timeout=300)


def _clean_error(proc: subprocess.CompletedProcess, *words: str) -> None:
    assert proc.returncode == 2, proc.stderr[-800:]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    for w in words:
        assert w in proc.stderr, proc.stderr


def _files(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_a_read_only_output_folder_is_refused_with_exit_2_and_nothing_written(place):
    out = place / "out"
    out.mkdir()
    out.chmod(READ_ONLY)
    (place / "cache").mkdir()
    proc = _symrender(place, "render", "--size", "8", "--out", str(out / "x.png"), cache=place / "cache")
    _clean_error(proc, "not writable")
    assert list(out.iterdir()) == []


def test_a_report_into_a_read_only_folder_is_refused_before_any_work(place):
    parent = place / "reports"
    parent.mkdir()
    parent.chmod(READ_ONLY)
    (place / "cache").mkdir()
    proc = _symrender(place, "report", "--quick", "--out", str(parent / "latest"), cache=place / "cache")
    _clean_error(proc, "latest")
    assert list(parent.iterdir()) == []


def test_a_scene_file_it_may_not_read_is_refused_with_exit_2(place):
    scene = place / "scene.toml"
    shutil.copy(ROOT / "scenes" / "chapter3.toml", scene)
    scene.chmod(0)
    (place / "cache").mkdir()
    out = place / "out"
    out.mkdir()
    proc = _symrender(place, "render", "--size", "8", "--scene", str(scene), "--out", str(out / "x.png"),
                      cache=place / "cache")
    _clean_error(proc, "scene.toml")
    assert list(out.iterdir()) == []


def test_a_cache_folder_it_may_not_create_is_refused_with_exit_2(place):
    cache = place / "cache"
    cache.mkdir()
    cache.chmod(READ_ONLY)
    proc = _symrender(place, "render", "--size", "8", "--out", str(place / "x.png"), cache=cache)
    _clean_error(proc, "SYMRENDER_CACHE", "not writable")
    assert list(cache.iterdir()) == [] and not (place / "x.png").exists()


def test_a_read_only_kernel_cache_is_read_its_kernels_loaded_and_nothing_written_anywhere(place):
    cache = place / "cache"
    ours = cache_root() / "numba" / source_digest()
    if ours.is_dir():  # this checkout's cache: only what it lacks is compiled below
        shutil.copytree(ours, cache / "numba" / source_digest())
    reference = place / "reference.png"
    warm = subprocess.run([sys.executable, "-m", "reports", "render", "--size", "16", "--out", str(reference)],
                          cwd=ROOT, env={**os.environ, "SYMRENDER_CACHE": str(cache)}, capture_output=True,
                          text=True, check=False, timeout=600)
    assert warm.returncode == 0, warm.stderr[-800:]
    for p in [*cache.rglob("*")]:
        if p.is_dir():
            p.chmod(READ_ONLY)
    before, package = _files(cache), _files(ROOT / "renderers")
    out = place / "out"
    out.mkdir(mode=0o777)
    out.chmod(0o777)
    proc = _symrender(place, "render", "--size", "16", "--out", str(out / "x.png"), cache=cache)
    assert proc.returncode == 0, proc.stderr[-800:]
    assert "Traceback" not in proc.stderr
    assert (out / "x.png").read_bytes() == reference.read_bytes()
    assert _files(cache) == before, "the read-only cache was changed"
    assert _files(ROOT / "renderers") == package, "a kernel was cached inside the package instead"
