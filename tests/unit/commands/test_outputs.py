"""Outputs never destroy anything: regular files only, never an input, whole or not at all."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reports._files import MANIFEST, OutputError, replace_folder
from reports.cli import main
from tests._processes import HAS_PROC, PARENT, processes

ROOT = Path(__file__).resolve().parents[3]


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".symrender-"))


def test_a_fifo_is_refused_and_left_a_fifo(tmp_path, capsys):
    fifo = tmp_path / "pipe.png"
    os.mkfifo(fifo)
    code, _, err = run(["render", "--size", "8", "--out", str(fifo)], capsys)
    assert code == 2 and "is a FIFO" in err and "Traceback" not in err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and leftovers(tmp_path) == []


def test_a_symbolic_link_is_refused_and_its_target_untouched(tmp_path, capsys):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    link = tmp_path / "link.png"
    link.symlink_to(target)
    code, _, err = run(["render", "--size", "8", "--out", str(link)], capsys)
    assert code == 2 and "symbolic link" in err
    assert link.is_symlink() and target.read_text() == "keep me"


def test_the_scene_file_is_never_an_output(tmp_path, capsys):
    scene = tmp_path / "scene.png"  # a scene file that happens to end in .png
    scene.write_text((ROOT / "scenes" / "chapter3.toml").read_text())
    before = scene.read_bytes()
    code, _, err = run(["render", "--scene", str(scene), "--size", "8", "--out", str(scene)], capsys)
    assert code == 2 and "input file" in err and scene.read_bytes() == before


def test_one_file_named_as_two_outputs_is_refused_with_nothing_left(tmp_path, capsys):
    same = tmp_path / "same.png"
    code, _, err = run(["render", "--size", "8", "--out", str(same), "--chambers", str(same)], capsys)
    assert code == 2 and "two outputs" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_name_at_the_file_name_limit_is_written(tmp_path, capsys):
    name = "x" * 246 + ".png"  # 250 characters: valid, and so is its temporary name
    code, _, err = run(["render", "--size", "4", "--out", str(tmp_path / name)], capsys)
    assert code == 0, err
    assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and leftovers(tmp_path) == []


def test_written_files_follow_the_umask(tmp_path):
    out = tmp_path / "x.png"
    code = "import os, sys; os.umask(0o022); from reports.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run([sys.executable, "-c", code, "render", "--size", "4", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o644


@pytest.mark.parametrize("name", ["x.jpg", "x.JPEG", "x", "x.png.txt"])
def test_only_png_images_are_written(tmp_path, capsys, name):
    code, _, err = run(["render", "--size", "4", "--out", str(tmp_path / name)], capsys)
    assert code == 2 and "PNG" in err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target, words", [("/proc/version.png", "cannot write"),
                                           ("/dev/null", "PNG")])
def test_system_places_are_refused(capsys, target, words):
    code, _, err = run(["render", "--size", "4", "--out", target], capsys)
    assert code == 2 and words in err and "Traceback" not in err


def test_a_folder_without_write_permission_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    # as root every folder is writable, so the permission the OS would refuse is refused here the way it reports it
    import reports._files as files

    real = os.access
    monkeypatch.setattr(files.os, "access", lambda p, mode: False if str(p) == str(tmp_path) else real(p, mode))
    code, _, err = run(["render", "--size", "4", "--out", str(tmp_path / "x.png")], capsys)
    assert code == 2 and "not writable" in err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("errno_name", ["ENOSPC", "EROFS", "EACCES"])
def test_a_write_that_fails_is_exit_2_with_nothing_left(tmp_path, capsys, monkeypatch, errno_name):
    import errno

    import reports._files as files

    def failing_fdopen(fd, mode):
        os.close(fd)
        raise OSError(getattr(errno, errno_name), os.strerror(getattr(errno, errno_name)))

    monkeypatch.setattr(files.os, "fdopen", failing_fdopen)
    code, _, err = run(["render", "--size", "4", "--out", str(tmp_path / "x.png")], capsys)
    assert code == 2 and os.strerror(getattr(errno, errno_name)) in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_kernel_cache_that_is_a_file_is_exit_2(tmp_path):
    cache = tmp_path / "cache"
    cache.write_text("not a folder")
    proc = subprocess.run([sys.executable, "-m", "reports", "render", "--size", "4", "--out", str(tmp_path / "x.png")],
                          cwd=ROOT, env={**os.environ, "SYMRENDER_CACHE": str(cache)}, capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 2 and "SYMRENDER_CACHE" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()


def test_a_report_never_replaces_a_folder_it_did_not_write(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputError, match="no report manifest"), replace_folder(out) as work:
        (work / "index.html").write_text("new")
    assert (out / "thesis.tex").read_text() == "years of work" and leftovers(tmp_path) == []


def test_a_report_replaces_what_a_report_wrote_and_nothing_more(tmp_path):
    out = tmp_path / "latest"
    with replace_folder(out) as work:
        (work / "index.html").write_text("first")
    assert json.loads((out / MANIFEST).read_text())["files"] == ["index.html"]
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o777 & ~_umask()
    with replace_folder(out) as work:
        (work / "index.html").write_text("second")
    assert (out / "index.html").read_text() == "second"
    (out / "notes.txt").write_text("the user's")
    with pytest.raises(OutputError, match=r"files no report wrote: notes\.txt"), replace_folder(out) as work:
        pass
    assert (out / "notes.txt").exists()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_failed_report_leaves_no_staging_folder_and_the_old_report_whole(tmp_path):
    out = tmp_path / "latest"
    with replace_folder(out) as work:
        (work / "index.html").write_text("previous")
    with pytest.raises(RuntimeError), replace_folder(out) as work:
        (work / "index.html").write_text("partial")
        raise RuntimeError("interrupted")
    assert (out / "index.html").read_text() == "previous" and leftovers(tmp_path) == []


@pytest.mark.slow
def test_sigterm_during_a_report_leaves_nothing_behind(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "reports", "report", "--quick", "--out", str(tmp_path / "r")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not leftovers(tmp_path) and time.time() < deadline:  # wait until its staging folder exists
        time.sleep(0.2)
    assert leftovers(tmp_path), "the report never started staging"
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err[-500:]
    assert "interrupted" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.skipif(not HAS_PROC, reason="reads the process tree from Linux's /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_the_report_s_sections_run_side_by_side_ends_it_at_once_and_every_worker_with_it(tmp_path,
                                                                                                       signum):
    proc = subprocess.Popen([sys.executable, "-m", "reports", "report", "--quick", "--out", str(tmp_path / "r")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    # the pool's workers (and its resource tracker)
    while len(processes(PARENT, proc.pid)) < 2 and time.time() < deadline:
        time.sleep(0.2)
    workers = processes(PARENT, proc.pid)
    assert len(workers) >= 2, "the report never started its side-by-side workers"
    time.sleep(3)  # well into the tasks: a pool that waits for its running tasks would take minutes
    proc.send_signal(signum)
    _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signum, err[-500:]
    assert "interrupted" in err and "Traceback" not in err
    deadline = time.time() + 10  # the resource tracker leaves once the parent's pipe closes
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if Path(f"/proc/{w}").exists()], "a worker outlived the report"
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_verify_writes_no_hypothesis_folder_where_it_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "reports", "verify", "--theorem", "3.4", "--profile", "dev"],
                          cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full, a device that is always full")
def test_messages_it_cannot_print_are_exit_2_saying_the_outputs_were_written(tmp_path):
    out = tmp_path / "x.png"
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "reports", "render", "--size", "8", "--out", str(out)], cwd=ROOT,
                              stdout=full, stderr=subprocess.PIPE, text=True, check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "standard output" in proc.stderr and "the outputs were written whole" in proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
