"""SIGINT and SIGTERM end a command with their own status, every time, and leave nothing behind.

The race is the point: a signal can land anywhere in a run, in the
interpreter's start-up, in the work, in the cleanups or while the outputs are
renamed into place.  Only the interpreter's own start-up, before the
program's first line (about 20 ms), is Python's: there the signal's default
action ends the process, killed by that very signal (a SIGINT in the site
module's import makes the interpreter stop with exit 1 and "Fatal Python
error"), with nothing written.  The end-to-end tests send each signal at delays spread
over a whole run (seeded, so a failure repeats); the commit window, too narrow
to hit by timing, is entered on purpose by a signal sent from inside it.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reports import _files
from reports._files import atomic_outputs
from reports._signals import Interrupted, interruptible
from tests._processes import HAS_PROC, SESSION, processes

ROOT = Path(__file__).resolve().parents[3]
PNG = b"\x89PNG\r\n\x1a\n"
#: runs per signal: each lands at its own seeded delay across one run's length
RUNS = 8


def _render(out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "reports", "render", "--size", "8", "--chambers",
                             str(out.with_name("chambers.png")), "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _one_run_seconds(tmp_path: Path) -> float:
    t0 = time.perf_counter()
    proc = _render(tmp_path / "timing.png")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return time.perf_counter() - t0


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_anywhere_in_a_run_ends_it_with_that_signal_s_status_and_leaves_no_partial_output(tmp_path, signum):
    length = _one_run_seconds(tmp_path)
    rng = random.Random(f"signals {int(signum)}")
    outcomes = []
    for k in range(RUNS):
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        out = folder / "render.png"
        delay = rng.uniform(0.0, 1.1 * length)
        proc = _render(out)
        time.sleep(delay)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
        written = sorted(p.name for p in folder.iterdir())
        where = f"run {k}, signal after {delay:.2f} s of a {length:.2f} s run: exit {proc.returncode}, {err[-400:]!r}"
        assert "internal error" not in err, where
        startup = proc.returncode == -signum or (signum == signal.SIGINT and proc.returncode == 1 and
                                                 "Fatal Python error: init_import_site" in err)
        if startup:  # in the interpreter's own start-up, before the program's first line
            assert not [line for line in err.splitlines() if line.strip().startswith('File "') and
                        any(f"{os.sep}{pkg}{os.sep}" in line for pkg in ("renderers", "theorems"))], where
            assert not any(f"{os.sep}reports{os.sep}{m}" in err for m in ("cli.py", "_files.py", "report.py")), where
        else:
            assert "Traceback" not in err, where
        assert not [n for n in written if n.startswith(".symrender-")], where
        if proc.returncode == 0 or "outputs were written whole" in err:  # ended, or interrupted after its renames
            assert written == ["chambers.png", "render.png"], where
            assert all((folder / n).read_bytes()[:8] == PNG for n in written), where
        else:
            assert written == [], where
        if proc.returncode == 128 + signum:
            assert f"interrupted by {signal.Signals(signum).name}" in err, where
        else:  # finished first, or ended by the interpreter in its own start-up
            assert proc.returncode == 0 or startup, where
        outcomes.append(proc.returncode)
    assert 128 + signum in outcomes, f"no run was interrupted by the program itself: {outcomes}"


def _send_while_renaming(monkeypatch, signum: int) -> list[str]:
    """Make the first rename into place deliver ``signum`` to this process; the names renamed, in order."""
    renamed: list[str] = []
    real = os.replace

    def replace(src, dst):
        if not renamed:
            os.kill(os.getpid(), signum)
        real(src, dst)
        renamed.append(Path(dst).name)

    monkeypatch.setattr(_files.os, "replace", replace)
    return renamed


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_outputs_are_renamed_waits_until_every_one_is_in_place(tmp_path, monkeypatch, signum):
    renamed = _send_while_renaming(monkeypatch, signum)
    targets = [tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.json"]
    with pytest.raises(Interrupted) as caught, atomic_outputs(targets) as write:
        for t in targets:
            write(t, t.name.encode())
    assert caught.value.signum == signum and caught.value.written
    assert renamed == ["a.png", "b.png", "c.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png", "c.json"]
    assert all(t.read_bytes() == t.name.encode() for t in targets)


def test_a_signal_while_a_report_folder_is_swapped_in_leaves_the_new_report_and_no_old_one(tmp_path, monkeypatch):
    out = tmp_path / "latest"
    with _files.replace_folder(out) as work:
        (work / "index.html").write_text("previous")
    renamed = _send_while_renaming(monkeypatch, signal.SIGTERM)
    with pytest.raises(Interrupted) as caught, _files.replace_folder(out) as work:
        (work / "index.html").write_text("new")
    assert caught.value.written and len(renamed) == 2  # the old report aside, the new one in
    assert (out / "index.html").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["latest"]


def test_a_signal_outside_any_commit_is_raised_at_once_and_a_second_one_is_not_raised_in_the_cleanup():
    with pytest.raises(Interrupted) as caught, interruptible():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises before this ends
        finally:
            os.kill(os.getpid(), signal.SIGINT)  # during the cleanup: recorded, not raised
            time.sleep(0.05)
    assert caught.value.signum == signal.SIGTERM and not caught.value.written


class _SignalsWhenFinalized:
    """Sends ``signum`` to this process from its finalizer and waits there, so the handler raises inside it, where
    the interpreter drops the exception (as it does in a C library's callback into Python)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum

    def __del__(self) -> None:
        os.kill(os.getpid(), self.signum)
        time.sleep(0.05)


def test_a_signal_that_lands_where_python_drops_exceptions_is_delivered_again_to_the_program():
    t0 = time.perf_counter()
    with pytest.raises(Interrupted) as caught, interruptible():
        _SignalsWhenFinalized(signal.SIGTERM)  # finalized at once
        time.sleep(5)
    assert caught.value.signum == signal.SIGTERM and time.perf_counter() - t0 < 4


def test_after_interruptible_the_previous_handlers_are_back():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    hook = sys.unraisablehook
    with interruptible():
        assert signal.getsignal(signal.SIGTERM) is not before[1] and sys.unraisablehook is not hook
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert sys.unraisablehook is hook


def test_an_interrupt_a_library_reports_as_an_error_of_its_own_still_ends_with_the_signal_s_status(monkeypatch,
                                                                                                     capsys):
    import reports.cli as cli

    def converting(args):  # as a C extension's import does: the KeyboardInterrupt becomes an ImportError
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except KeyboardInterrupt:
            raise ImportError("PyCapsule_Import could not import module") from None
        return 0

    monkeypatch.setattr(cli, "cmd_render", converting)
    code = cli.main(["render", "--size", "8"])
    err = capsys.readouterr().err
    assert code == 128 + signal.SIGTERM and "interrupted by SIGTERM" in err and "Traceback" not in err
    monkeypatch.undo()
    assert cli.main(["render", "--size", "0"]) == 2, "a later command in the same process is not an interrupt"


#: a report's side-by-side pool with a signal sent to the parent alone (as ``kill`` does) or to its whole
#: process group (as Ctrl-C does) the moment each worker process exists, before the parent has sent it what to
#: run and once its interpreter is up: the narrowest window a pool has
_SIGNAL_AS_EACH_WORKER_STARTS = """
import os, signal, sys, time
import multiprocessing.util as util
from reports import report
from reports._signals import Interrupted, interruptible, interrupted_message

signum, send, spawn = int(sys.argv[1]), sys.argv[2], util.spawnv_passfds

def interpreter_up(pid):  # has the worker's own interpreter (after exec) installed its SIGINT handler?
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            if b"spawn_main" not in f.read():
                return False
        with open(f"/proc/{pid}/status") as f:
            caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    except OSError:
        return True  # ended
    return bool(caught >> (signal.SIGINT - 1) & 1)

def spawn_then_signal(path, args, passfds):
    pid = spawn(path, args, passfds)
    if any("spawn_main" in os.fsdecode(a) for a in args):  # a pool worker, not the pool's resource tracker
        deadline = time.time() + 20
        while not interpreter_up(pid) and time.time() < deadline:
            time.sleep(0.001)
        os.kill(os.getpid(), signum) if send == "parent" else os.killpg(0, signum)
    return pid

util.spawnv_passfds = spawn_then_signal
try:
    with interruptible():
        report._run_side_by_side([("nap", time.sleep, 60), ("nap too", time.sleep, 60)], 2, print)
except Interrupted as exc:
    code, line = interrupted_message(exc)
    sys.exit(print(line, file=sys.stderr) or code)
sys.exit("the pool ran to its end: the signal was lost")
"""


@pytest.mark.skipif(not HAS_PROC, reason="reads the process tree from Linux's /proc")
@pytest.mark.parametrize("send", ["parent", "group"])
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_as_a_report_s_workers_start_ends_it_with_one_line_and_no_process_left(signum, send):
    proc = subprocess.Popen([sys.executable, "-c", _SIGNAL_AS_EACH_WORKER_STARTS, str(int(signum)), send], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    assert err.strip() == f"symrender: interrupted by {signal.Signals(signum).name}; no output was written", err
    deadline = time.time() + 10  # the resource tracker ends when it sees the parent gone
    while processes(SESSION, proc.pid) and time.time() < deadline:
        time.sleep(0.1)
    assert processes(SESSION, proc.pid) == []
