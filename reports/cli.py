"""The ``symrender`` command.

Exit codes: 0 success; 1 an internal failure (a bug: the traceback is shown);
2 a user mistake (a bad scene, option or path), reported in one paragraph on
stderr with no traceback and no output file written.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

from renderers import Scene, SceneError, chamber_colours, methods, render

from ._files import OutputError, atomic_outputs, png_bytes, to_uint8


class UsageError(Exception):
    """A bad combination of options."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own: exit 2, but one paragraph
        self.exit(2, f"symrender: error: {message} (see 'symrender {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"symrender: error: {message} (see 'symrender --help')\n")


def load_scene(path: str | None) -> Scene:
    return Scene.default() if path is None else Scene.from_toml(path)


def _size(args: argparse.Namespace, default: int) -> tuple[int, int]:
    if args.size is not None and (args.width is not None or args.height is not None):
        raise UsageError("give either --size or --width and --height, not both")
    if (args.width is None) != (args.height is None):
        raise UsageError("--width and --height go together")
    if args.width is not None:
        return args.width, args.height
    n = default if args.size is None else args.size
    return n, n


def cmd_render(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    width, height = _size(args, 256)
    outputs = [Path(args.out)] + ([Path(args.chambers)] if args.chambers else [])
    with atomic_outputs(outputs) as write:
        frame = render(scene, width, height, method=args.method)
        write(Path(args.out), png_bytes(to_uint8(frame.image)))
        if args.chambers:
            pic = chamber_colours(frame.chambers, len(scene.spheres), len(scene.lights))
            write(Path(args.chambers), png_bytes(pic))
    print(f"wrote {args.out} ({width}x{height}, method {args.method})"
          + (f" and {args.chambers}" if args.chambers else ""))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="symrender", description="Chapter 3 of Symbolic Rendering, proved by testing.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("render", help="render a scene to PNG")
    r.add_argument("--scene", metavar="FILE", help="scene TOML file (default: the chapter-3 scene)")
    r.add_argument("--size", type=int, metavar="N", help="square image of N x N pixels (default 256)")
    r.add_argument("--width", type=int, metavar="W")
    r.add_argument("--height", type=int, metavar="H")
    r.add_argument("--method", default="numeric", choices=methods())
    r.add_argument("--out", default="render.png", metavar="FILE.png", help="image output (default render.png)")
    r.add_argument("--chambers", metavar="FILE.png", help="also write the chamber map (seed's 9-colour palette)")
    r.set_defaults(run=cmd_render)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (SceneError, OutputError, UsageError) as exc:
        print(f"symrender: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("symrender: interrupted; no output was written", file=sys.stderr)
        return 130
    except Exception:  # a bug, not a user mistake
        traceback.print_exc()
        print("symrender: internal error (exit 1): please report the traceback above", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
