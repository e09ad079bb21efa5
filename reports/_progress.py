"""A progress bar on stderr for long steps (tqdm), silent when stderr is not a terminal.

The bar is redrawn twice a second from a background thread, so that a step
that takes seconds in one call (a kernel compiling, a report section) still
shows its elapsed time moving.  With ``delay`` it appears only once a step
has taken that long: a kernel loaded from the disk cache in a tenth of a
second draws nothing.
"""

from __future__ import annotations

import sys
import threading
import time

from tqdm import tqdm

#: seconds between redraws of a bar whose step is still running
TICK = 0.5


class Progress:
    def __init__(self, total: int, desc: str, *, delay: float = 0.0) -> None:
        self.bar = tqdm(total=total, desc=desc, unit="step", leave=False, file=sys.stderr, delay=delay,
                        disable=not sys.stderr.isatty())
        self._shown_after = time.monotonic() + delay
        self._stop = threading.Event()
        self._ticker = threading.Thread(target=self._tick, name="progress", daemon=True)
        if not self.bar.disable:
            self._ticker.start()

    def _tick(self) -> None:
        while not self._stop.wait(TICK):
            if time.monotonic() >= self._shown_after:
                self.bar.refresh()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._ticker.is_alive():
            self._ticker.join()
        self.bar.close()

    def now(self, message: str) -> None:
        """Name the step that is starting, without counting one."""
        self.bar.set_postfix_str(message[:48], refresh=False)

    def step(self, message: str) -> None:
        self.bar.set_postfix_str(message[:48], refresh=False)
        self.bar.update(1)
