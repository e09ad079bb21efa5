"""Evidence into artifacts: the ``symrender`` command and its report."""

from .cli import main

__all__ = ["main"]
