"""Writing outputs safely: whole regular files, never over something the program didn't write.

Rules (each refusal is an :class:`OutputError`, exit code 2 on the command line):

* an output is written only as a whole regular file: it is staged under a short
  temporary name in the same folder (so a 250-character name still fits the
  file-name limit) and renamed over the target only when every output of the
  command is complete;
* the target must be absent or a regular file: a device (``/dev/null``), a FIFO,
  a socket, a folder or a symbolic link is refused, never replaced;
* no output may be an input of the same command (``--out`` naming the
  ``--scene`` file), and no two outputs may be the same file;
* only ``.png`` images are written (``--out x.jpg`` is refused, never written as PNG bytes);
* written files get the permissions the umask gives a new file (0644 under 022),
  a written folder the umask's folder permissions;
* on an exception, SIGINT or SIGTERM nothing staged is left behind, and a
  signal that arrives while the staged files are renamed into place waits
  until the last rename is done: the outputs are all written or none is.

A report folder (:func:`replace_folder`) is replaced only if it is empty or
holds a manifest (``MANIFEST``) a previous report wrote, listing every file in
it: a folder holding anything else is refused.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import stat
import struct
import sys
import zlib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from renderers import InvalidArgument

from ._signals import committing, interruptible

MANIFEST = ".symrender-report.json"
IMAGE_SUFFIXES = (".png",)


class OutputError(InvalidArgument):
    """An output path cannot or must not be written (a user mistake: exit code 2)."""


def png_bytes(rgb: np.ndarray, level: int = 6) -> bytes:
    """Encode an (H, W, 3) uint8 array as an 8-bit RGB PNG (zlib at ``level``, stdlib only)."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"png_bytes needs (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), rgb.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, level)) + chunk(b"IEND", b"")


#: the colour a NaN pixel is written in (raw assembly), so it is never silently black
NAN_COLOUR = (255, 0, 255)


def to_uint8(image: np.ndarray) -> tuple[np.ndarray, int]:
    """[0, 1] floats to 8-bit, rounding to nearest; NaN or inf pixels become NAN_COLOUR. Returns (image, count)."""
    bad = ~np.isfinite(image).all(axis=-1)
    with np.errstate(invalid="ignore"):
        out = np.clip(np.rint(np.nan_to_num(image) * 255.0), 0, 255).astype(np.uint8)
    out[bad] = NAN_COLOUR
    return out, int(bad.sum())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _describe(mode: int) -> str:
    for test, name in ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a folder")):
        if test(mode):
            return name
    return "not a regular file"


def check_target(path: Path, *, image: bool = False) -> None:
    """Refuse, before any work, a target that is not absent-or-regular, or sits in a folder we cannot write."""
    if image and path.suffix.lower() not in IMAGE_SUFFIXES:
        raise OutputError(f"cannot write {str(path)!r}: symrender writes PNG images, so the name must end in .png")
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: {exc.strerror}") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputError(f"cannot write {str(path)!r}: it is a symbolic link, and symrender replaces only "
                              "regular files")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"cannot write {str(path)!r}: it is {_describe(st.st_mode)}, and symrender writes only "
                              "regular files")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"cannot write {str(path)!r}: the folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {str(path)!r}: the folder {str(parent)!r} is not writable")


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def _temporary(folder: Path, suffix: str) -> Path:
    return folder / f".symrender-{secrets.token_hex(6)}{suffix}"


@contextmanager
def atomic_outputs(paths: list[Path], *, inputs: tuple[Path, ...] = (),
                   images: tuple[Path, ...] = ()) -> Iterator[Callable[[Path, bytes], None]]:
    """Stage every output in a temporary file; rename them all only on success.

    Paths are checked before any work, so a bad ``--out`` fails fast.
    """
    for p in paths:
        check_target(p, image=p in images)
        for q in inputs:
            if Path(q).exists() and _same(p, Path(q)):
                raise OutputError(f"cannot write {str(p)!r}: it is the input file {str(q)!r}, which would be destroyed")
    for i, p in enumerate(paths):
        for q in paths[i + 1:]:
            if _same(p, q):
                raise OutputError(f"{str(p)!r} is named as two outputs; give each its own file")
    staged: dict[Path, Path] = {}
    mode = 0o666 & ~_umask()

    def write(path: Path, data: bytes) -> None:
        folder = path.parent if str(path.parent) else Path(".")
        tmp = _temporary(folder, ".tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.chmod(tmp, mode)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        staged[path] = tmp

    try:
        with interruptible():
            yield write
            for path in staged:
                check_target(path)  # nothing else took the name meanwhile
            with committing():
                for path, tmp in staged.items():
                    os.replace(tmp, path)
                staged.clear()
    except BaseException:
        for tmp in staged.values():
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise


def _owned_by_a_report(folder: Path) -> tuple[bool, str]:
    entries = sorted(p.name for p in folder.iterdir())
    if not entries:
        return True, ""
    manifest = folder / MANIFEST
    if not manifest.is_file() or manifest.is_symlink():
        return False, f"it holds {len(entries)} entr{'y' if len(entries) == 1 else 'ies'} and no report manifest " \
                      f"({MANIFEST})"
    try:
        listed = set(json.loads(manifest.read_text())["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return False, f"its manifest {MANIFEST} is unreadable"
    found = {str(p.relative_to(folder)) for p in folder.rglob("*") if not p.is_dir()} - {MANIFEST}
    extra = sorted(found - listed)
    if extra:
        return False, f"it holds files no report wrote: {', '.join(extra[:5])}" + (" ..." if len(extra) > 5 else "")
    return True, ""


def check_folder(out: Path) -> None:
    """Refuse, before any work, a report folder we must not replace."""
    try:
        st = os.lstat(out)
    except FileNotFoundError:
        parent = out.parent if str(out.parent) else Path(".")
        if parent.exists() and not os.access(parent, os.W_OK | os.X_OK):
            raise OutputError(f"cannot write the report to {str(out)!r}: {str(parent)!r} is not writable") from None
        return
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"--out {str(out)!r} exists and is {'a symbolic link' if stat.S_ISLNK(st.st_mode) else _describe(st.st_mode)}"
                          ", not a report folder")
    ok, why = _owned_by_a_report(out)
    if not ok:
        raise OutputError(f"refusing to replace {str(out)!r}: {why}; give --out an empty or new folder")


@contextmanager
def replace_folder(out: Path) -> Iterator[Path]:
    """A staging folder next to ``out``; on success it replaces ``out`` (checked by :func:`check_folder`).

    The staging folder gets a manifest of what it holds; on any failure, SIGINT
    or SIGTERM it is removed and ``out`` is left as it was.
    """
    out = Path(out)
    check_folder(out)
    parent = out.parent if str(out.parent) else Path(".")
    work, owned = _temporary(parent, ""), True  # not owned only if its random name was taken
    try:
        # SIGTERM is an interrupt from before the staging folder exists: one arriving just after mkdir would
        # otherwise kill the process with the folder left behind
        with interruptible():
            try:
                parent.mkdir(parents=True, exist_ok=True)
                work.mkdir(mode=0o700)
            except OSError as exc:
                owned = not isinstance(exc, FileExistsError)
                raise OutputError(f"cannot write the report to {str(out)!r}: {exc.strerror or exc}") from None
            yield work
            files = sorted(str(p.relative_to(work)) for p in work.rglob("*") if p.is_file())
            (work / MANIFEST).write_text(json.dumps({"files": files}, indent=1) + "\n")
            dir_mode, file_mode = 0o777 & ~_umask(), 0o666 & ~_umask()
            for p in work.rglob("*"):
                os.chmod(p, dir_mode if p.is_dir() else file_mode)
            os.chmod(work, dir_mode)
            check_folder(out)
            with committing():
                old = None
                if out.exists():
                    old = _temporary(parent, ".old")
                    os.replace(out, old)
                os.replace(work, out)
                owned = False  # it is the report now
                if old is not None:
                    shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        if owned:
            shutil.rmtree(work, ignore_errors=True)
        raise


def write_document(argv: list[str], prog: str, default: str, document: Callable[[], str]) -> int:
    """The command line of a generated document (``python -m reports.theorem_doc OUT.md``): ``document()``'s text
    written whole to the one path given, after the target is checked; exit code 2 with one line on a bad command
    line or a target it may not replace, and nothing written."""
    if len(argv) != 1 or argv[0].startswith("-"):
        print(f"usage: {prog} OUT.md ({default} in the repository)", file=sys.stderr)
        return 2
    out = Path(argv[0])
    try:
        with atomic_outputs([out]) as write:  # the target is checked before the document is computed
            write(out, document().encode("utf-8"))
    except OutputError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}", file=sys.stderr)
    return 0
