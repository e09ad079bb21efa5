"""SIGINT and SIGTERM as the command's own: each ends it with its status, every time, and never mid-commit.

* the first signal raises :class:`Interrupted` in the main thread, so every
  cleanup runs; a second one, during those cleanups, is only recorded;
* a signal that arrives while outputs are renamed into place
  (:func:`committing`) waits until the last rename is done, then raises,
  marked as written: the outputs are all in place or none is;
* an :class:`Interrupted` raised where the interpreter drops exceptions (a C
  library's callback into Python, such as LLVM's when numba loads a kernel,
  or a finalizer) reaches ``sys.unraisablehook``: the signal is sent again a
  moment later, to land in the program proper;
* once the command has its result, signals are only recorded
  (:func:`stop_raising`), then ignored through the interpreter's teardown
  (:func:`ignore_from_now`), which would otherwise put back the default actions.

No numpy here: the program installs this before it imports anything heavy.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterator


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised in the main thread.  ``written``: it arrived while outputs were renamed into place,
    and was held until every one of them was."""

    def __init__(self, signum: int, *, written: bool = False) -> None:
        super().__init__(f"signal {signum}")
        self.signum, self.written = int(signum), written


#: the signals' state: whether the first signal raises (only the first ever does), the blocks that hold signals
#: (commits, imports) in progress, a signal held until they end, how many commits this process finished, and
#: the signal last raised (a library may turn the exception into another: it is still an interrupt)
_SIGNALS: dict = {"raising": False, "holding": 0, "held": None, "commits": 0, "raised": None,
                  "unraisable": sys.unraisablehook}


def _on_signal(signum, frame) -> None:
    if _SIGNALS["holding"]:
        _SIGNALS["held"] = _SIGNALS["held"] or signum
    elif _SIGNALS["raising"]:
        _SIGNALS["raising"] = False  # a second signal, during the cleanups, is not raised in the middle of them
        _SIGNALS["raised"] = signum
        raise Interrupted(signum)


def raised_signal() -> int | None:
    """The signal raised as :class:`Interrupted` in this process, if any: an exception that escapes after it may
    be the interrupt turned into another by a library (a C extension's import reports an ImportError)."""
    return _SIGNALS["raised"]


def outputs_written() -> bool:
    """Has this process renamed any outputs into place?"""
    return _SIGNALS["commits"] > 0


def stop_raising() -> None:
    """From here on a signal is only recorded: the command has its result and ends with it."""
    _SIGNALS["raising"] = False


def _deliver_again(signum: int) -> None:
    os.kill(os.getpid(), signum)


def _unraisable(unraisable) -> None:
    """An :class:`Interrupted` raised where Python cannot raise (a C library's callback into Python, a finalizer)
    is dropped by the interpreter: the signal is sent again a moment later, to land in the program proper."""
    exc = unraisable.exc_value
    if isinstance(exc, Interrupted) and not exc.written:
        import threading

        _SIGNALS["raising"] = True
        timer = threading.Timer(0.01, _deliver_again, (exc.signum,))
        timer.daemon = True
        timer.start()
        return
    _SIGNALS["unraisable"](unraisable)


def install_interrupts() -> bool:
    """SIGINT and SIGTERM raise :class:`Interrupted` in this (main) thread from now on; False where they cannot
    (not the main thread), and nothing changes."""
    try:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, _on_signal)
    except ValueError:
        return False
    if sys.unraisablehook is not _unraisable:
        _SIGNALS["unraisable"], sys.unraisablehook = sys.unraisablehook, _unraisable
    _SIGNALS["raising"] = True
    return True


@contextmanager
def interruptible() -> Iterator[None]:
    """Inside the block SIGINT and SIGTERM raise :class:`Interrupted`, so cleanups run; as it was after it."""
    try:
        previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:
        previous = {}
    was, hook = _SIGNALS["raising"], sys.unraisablehook
    if not was:  # the outermost block: no signal raised yet
        _SIGNALS["raised"] = None
    if not install_interrupts():
        yield
        return
    try:
        yield
    finally:
        _SIGNALS["raising"] = was and _SIGNALS["raising"]  # once a signal was raised, none is again
        for signum, handler in previous.items():
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
        if hook is not _unraisable:
            sys.unraisablehook = hook


@contextmanager
def _holding(written: bool) -> Iterator[None]:
    _SIGNALS["holding"] += 1
    try:
        yield
    finally:
        _SIGNALS["holding"] -= 1
        held = None
        if not _SIGNALS["holding"]:
            held, _SIGNALS["held"] = _SIGNALS["held"], None
    if written:
        _SIGNALS["commits"] += 1
    if held and _SIGNALS["raising"]:
        _SIGNALS["raising"], _SIGNALS["raised"] = False, held
        raise Interrupted(held, written=written)


def committing() -> contextlib.AbstractContextManager[None]:
    """A signal that arrives in the block is held until it ends, then raised as written (if it raises at all)."""
    return _holding(True)


def holding() -> contextlib.AbstractContextManager[None]:
    """A signal that arrives in the block (imports of C extensions, which would report it as an ImportError) is
    held until it ends, then raised."""
    return _holding(False)


#: the signal a spawned worker is born blocking, where the platform has signal masks
_MASKED = {signal.SIGINT} if hasattr(signal, "pthread_sigmask") else set()


@contextmanager
def spawning() -> Iterator[None]:
    """Signals that arrive in the block are held until it ends, then raised, and processes started in it are born
    blocking SIGINT.

    Held: a worker is started, then sent what it runs; an interrupt between the two would leave it reading a
    closed pipe, and printing so.  Born blocking SIGINT (a signal mask is inherited through fork and exec, as a
    handler is not): Ctrl-C reaches the whole process group, and would land in a worker's interpreter start-up as
    a KeyboardInterrupt and its traceback, before :func:`worker_start` ignores it.  SIGTERM keeps its default
    action there, so a worker the parent terminates ends at once, silently, wherever it is in its start.  The
    standard library starts its resource tracker the same way."""
    with _holding(False):
        if not _MASKED:
            yield
            return
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, _MASKED)
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def worker_start() -> None:
    """A pool worker's first step: it ignores Ctrl-C, which the parent answers by ending the pool, then lets
    through the SIGINT it was born blocking (one that arrived meanwhile is dropped)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if _MASKED:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _MASKED)


def ignore_from_now() -> None:
    """SIGINT and SIGTERM ignored for the rest of the process (the command has its exit code)."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)


def interrupted_message(exc: BaseException) -> tuple[int, str]:
    """The exit code and the one line for an interrupted command."""
    signum = getattr(exc, "signum", signal.SIGINT)
    done = "its outputs were written whole before it stopped" if outputs_written() else "no output was written"
    return 128 + signum, f"symrender: interrupted by {signal.Signals(signum).name}; {done}"
