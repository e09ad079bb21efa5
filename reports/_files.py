"""Writing output files atomically: a failed run never leaves a partial file."""

from __future__ import annotations

import os
import struct
import tempfile
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np


class OutputError(OSError):
    """An output path cannot be written (a user mistake: exit code 2)."""


def png_bytes(rgb: np.ndarray) -> bytes:
    """Encode an (H, W, 3) uint8 array as an 8-bit RGB PNG (zlib, stdlib only)."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"png_bytes needs (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), rgb.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def to_uint8(image: np.ndarray) -> np.ndarray:
    """[0, 1] floats to 8-bit, rounding to nearest."""
    return np.clip(np.rint(image * 255.0), 0, 255).astype(np.uint8)


def _check_parent(path: Path) -> None:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"cannot write {str(path)!r}: the folder {str(parent)!r} does not exist")
    if path.is_dir():
        raise OutputError(f"cannot write {str(path)!r}: it is a folder")
    if not os.access(parent, os.W_OK):
        raise OutputError(f"cannot write {str(path)!r}: the folder {str(parent)!r} is not writable")


@contextmanager
def atomic_outputs(paths: list[Path]) -> Iterator[Callable[[Path, bytes], None]]:
    """Stage every output in a temporary file; rename them all only on success.

    Paths are checked before any work, so a bad ``--out`` fails fast.
    """
    for p in paths:
        _check_parent(p)
    staged: dict[Path, str] = {}

    def write(path: Path, data: bytes) -> None:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent if str(path.parent) else ".")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        staged[path] = tmp

    try:
        yield write
    except BaseException:
        for tmp in staged.values():
            with _suppress():
                os.unlink(tmp)
        raise
    for path, tmp in staged.items():
        os.replace(tmp, path)


@contextmanager
def _suppress() -> Iterator[None]:
    try:
        yield
    except OSError:
        pass
