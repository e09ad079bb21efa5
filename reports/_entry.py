"""The ``symrender`` program: the signals are the command's before anything heavy is imported."""

from __future__ import annotations

import sys

from ._signals import holding, ignore_from_now, install_interrupts, interrupted_message, stop_raising


def entry() -> int:
    """Run the command line; SIGINT and SIGTERM end it with their own status from its first line to its last."""
    install_interrupts()
    try:
        with holding():  # numpy's and the renderers' imports: a signal meanwhile waits until they are done
            from .cli import main

        code = main()
    except KeyboardInterrupt as exc:
        stop_raising()
        code, line = interrupted_message(exc)
        print(line, file=sys.stderr)
    ignore_from_now()
    return code
