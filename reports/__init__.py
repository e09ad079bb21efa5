"""Evidence into artifacts: the ``symrender`` command and its report."""

__all__ = ["main"]


def __getattr__(name: str) -> object:
    """``main`` is imported on first use, so the program's entry can take its signals before numpy loads."""
    if name == "main":
        from .cli import main

        return main
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
