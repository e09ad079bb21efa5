"""A progress bar on stderr for long steps (tqdm), silent when stderr is not a terminal."""

from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    def __init__(self, total: int, desc: str) -> None:
        self.bar = tqdm(total=total, desc=desc, unit="step", leave=False, file=sys.stderr,
                        disable=not sys.stderr.isatty())

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.bar.close()

    def step(self, message: str) -> None:
        self.bar.set_postfix_str(message[:48], refresh=False)
        self.bar.update(1)
