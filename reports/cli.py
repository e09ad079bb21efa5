"""The ``symrender`` command.

Exit codes: 0 success; 1 an internal failure (a bug: the traceback is shown);
2 a user mistake (a bad scene, option or path), reported in one paragraph on
stderr with no traceback and no output file written.
"""

from __future__ import annotations

import argparse
import errno
import json
import shlex
import socket
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from renderers import InvalidArgument, Scene, methods
from renderers._render import DEFAULT_METHOD, method_options
from renderers.errors import shown
from renderers.machine.cache import cache_problem, threads_problem

from ._files import OutputError, atomic_outputs, check_folder, png_bytes, to_uint8
from ._signals import Interrupted, interrupted_message, interruptible, outputs_written, raised_signal, stop_raising


class UsageError(InvalidArgument):
    """A bad combination of options."""


class _Help(argparse.HelpFormatter):
    """Every option's help ends with its default, unless the help already names it or there is none to name."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (action.option_strings and default not in (None, False, argparse.SUPPRESS) and "default" not in text
                and not isinstance(action, argparse._HelpAction)):
            text += (" " if text else "") + "(default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:  # argparse's own: exit 2, but one paragraph
        self.exit(2, f"symrender: error: {message} (see '{self.prog} --help')\n")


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


#: render options on the command line, and the flag that sets each
RENDER_FLAGS = {"backend": "--backend", "assembly": "--assembly", "shadow": "--shadow", "threads": "--threads"}


def _render_options(args: argparse.Namespace) -> dict:
    """The options given, each checked against what the method takes (the values are the renderer's to check)."""
    opts = {}
    for option, flag in RENDER_FLAGS.items():
        value = getattr(args, option)
        if value is None:
            continue
        if option not in method_options(args.method):
            takers = [m for m in methods() if option in method_options(m)]
            raise UsageError(f"{flag} applies to --method {' or '.join(takers)}, not {args.method}")
        opts[option] = value
    return opts


def _warm_kernels(steps: int | None = None) -> list[tuple[str, float]]:
    """Load or compile the kernels (the first ``steps`` of them, or all), with a bar once a step takes a second."""
    from renderers import _warm

    from ._progress import Progress

    done = []
    todo = _warm.STEPS[:steps]
    with Progress(len(todo), "kernels (compiled once per machine)", delay=1.0) as bar:
        for name, seconds in _warm.warm(todo, bar.now):
            bar.step(name)
            done.append((name, seconds))
    return done


def cmd_warm(args: argparse.Namespace) -> int:
    from renderers.machine.cache import cache_root

    t0 = time.perf_counter()
    for name, seconds in _warm_kernels():
        print(f"{name}: {seconds:.2f} s")
    print(f"every kernel is in {cache_root()} ({time.perf_counter() - t0:.1f} s); later processes load it")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from renderers import _warm, render
    from renderers.effects.analysis import analyse
    from renderers.formulas.chambers import chamber_colours
    from renderers.machine.memory import check_memory

    scene = toggled(load_scene(args.scene), args)
    width, height = _size(args, 256)
    opts = _render_options(args)
    warmed = 0.0
    outputs = [Path(args.out)] + ([Path(args.chambers)] if args.chambers else [])
    inputs = (Path(args.scene),) if args.scene else ()
    with atomic_outputs(outputs, inputs=inputs, images=tuple(outputs)) as write:  # the outputs checked first
        check_memory(scene, width, height, cull=opts.get("cull", True) is not False)
        if args.method == "symbolic" and opts.get("backend") != "numpy" and _warm.needed():
            warmed = sum(s for _, s in _warm_kernels(steps=1))  # the fused tile kernel: a new machine compiles it
        t0 = time.perf_counter()
        frame = render(scene, width, height, method=args.method, **opts)
        seconds = time.perf_counter() - t0
        pixels, bad = to_uint8(frame.image)
        write(Path(args.out), png_bytes(pixels))
        if args.chambers:
            pic = chamber_colours(frame.chambers, len(scene.spheres), len(scene.lights))
            write(Path(args.chambers), png_bytes(pic))
    kernel = frame.stats.get("compile_seconds", 0.0)
    compiled = warmed + kernel
    timing = f"{seconds - kernel:.3f} s" + (f" after {compiled:.1f} s loading or compiling the kernel"
                                              if compiled else "")
    print(f"wrote {args.out} ({width}x{height}, method {args.method}"
          + (f", backend {frame.backend}" if frame.backend else "") + f", {timing})"
          + (f" and {args.chambers}" if args.chambers else ""))
    if bad:
        print(f"{bad} pixel(s) are NaN or infinite (the raw assembly's cross-chamber poisoning): written in magenta")
    if args.verbose:
        report = frame.effects or analyse(scene)
        if frame.effects is not None:
            px = width * height
            n, k = len(scene.spheres), len(report.plan.lights)
            print(f"effects ({args.method}: simulates only what the plan and its tiles call for; per pixel "
                  f"{frame.stats['surface_tests'] / px:.2f} hit tests of {n} and {frame.stats['shadow_tests'] / px:.2f} "
                  f"shadow tests of {k * max(n - 1, 0)} in the full form)")
        else:
            print(f"effects ({args.method}: per-pixel branching: honours the declared toggles, evaluates the rest "
                  "(the baseline))")
        print(report.describe())
    return 0


def cmd_derivative(args: argparse.Namespace) -> int:
    from renderers import derivative
    from renderers.derivatives.image import validate

    from . import figures

    scene = toggled(load_scene(args.scene), args)
    width, height = _size(args, 64)
    validate(scene, args.param, width, height)
    inputs = (Path(args.scene),) if args.scene else ()
    out = Path(args.out)
    with atomic_outputs([out], inputs=inputs, images=(out,)) as write:
        print(f"differentiating a {width}x{height} render by {args.param} (seconds to a minute: every pixel a "
              "curve crosses is integrated adaptively)", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        d = derivative(scene, args.param, width, height)
        seconds = time.perf_counter() - t0
        write(out, figures.derivative(d))
    pieces = sum(len(c.points) for c in d.curves)
    kinds = sorted({c.kind for c in d.curves})
    print(f"wrote {args.out} (d/d {args.param} at {width}x{height}, {seconds:.1f} s): smooth part in "
          f"[{d.smooth.min():.4g}, {d.smooth.max():.4g}], boundary part on {len(d.curves)} traced curve(s) "
          f"({', '.join(kinds) or 'none'}; {pieces} pieces), largest |total| {abs(d.total).max():.4g}")
    return 0


def _methods_pair(text: str) -> tuple[str, str]:
    parts = [m.strip() for m in text.split(",") if m.strip()]
    if len(parts) != 2:
        raise UsageError(f"--methods takes two renderer names separated by a comma, not {text!r}")
    for m in parts:
        if m not in methods():
            raise UsageError(f"unknown method {m!r} in --methods; choose from {', '.join(methods())}")
    return parts[0], parts[1]


def cmd_census(args: argparse.Namespace) -> int:
    from .ledger import census_ledger, format_ledger, markdown

    pair = _methods_pair(args.methods)
    sizes = args.size or [256]
    for n in sizes:
        if n <= 0:
            raise UsageError(f"--size must be positive, not {n}")
    scenes = args.scene or [None]
    outputs = [Path(p) for p in (args.json, args.markdown) if p]
    with atomic_outputs(outputs, inputs=tuple(Path(p) for p in scenes if p)) as write:
        ledgers = []
        for path in scenes:
            scene = toggled(load_scene(path), args)
            ledger = census_ledger(scene, sizes, pair, arbiter=None if args.arbiter == "none" else "exact",
                                   label=(path or "chapter-3 default scene") + _toggle_note(args),
                                   threads=args.threads)
            print(format_ledger(ledger), flush=True)
            ledgers.append(ledger)
        if args.json:
            write(Path(args.json), (json.dumps({"census": ledgers}, indent=2) + "\n").encode())
        if args.markdown:
            command = "symrender " + " ".join(shlex.quote(a) for a in args.argv)
            write(Path(args.markdown), markdown(ledgers, command, time.strftime("%Y-%m-%d")).encode())
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    from theorems import profiles

    from .verify import format_verify, verify_failed, verify_theorems

    args.profile = args.profile or profiles.default_profile()
    outputs = [Path(args.json)] if args.json else []
    with atomic_outputs(outputs) as write:
        doc = verify_theorems(args.theorem, args.profile)
        print(format_verify(doc))
        if args.json:
            write(Path(args.json), (json.dumps(doc, indent=2, default=str) + "\n").encode())
    bad = verify_failed(doc)
    for b in bad:
        print(f"FAILED {b}", file=sys.stderr)
    return 1 if bad else 0


def cmd_accuracy(args: argparse.Namespace) -> int:
    from . import accuracy
    from ._progress import Progress

    outputs = [Path(args.plot)] + ([Path(args.json)] if args.json else [])
    with atomic_outputs(outputs, images=(Path(args.plot),)) as write:
        cfg = accuracy.Config.quick() if args.quick else accuracy.Config()
        scenes = accuracy.default_scenes()
        with Progress(accuracy.steps(scenes), "accuracy") as bar:
            doc = accuracy.measure(scenes, cfg, bar.step)
        print(accuracy.format_tables(doc))
        write(Path(args.plot), accuracy.plot(doc))
        if args.json:
            write(Path(args.json), (json.dumps(doc, indent=2) + "\n").encode())
    print(f"wrote {args.plot}" + (f" and {args.json}" if args.json else ""))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from . import report
    from ._progress import Progress
    from .accuracy import default_scenes

    if args.scene:
        scenes = [(Path(p).stem, load_scene(p)) for p in args.scene]
        labels = [label for label, _ in scenes]
        if len(set(labels)) != len(labels):
            raise UsageError(f"two --scene files share a name: {labels}")
    else:
        scenes = default_scenes()
    out = Path(args.out)
    check_folder(out)
    _warm_kernels()  # up front, with its bar: the report's side-by-side processes then load them from the cache
    plan = report.Settings.make(args.quick)
    with Progress(report.progress_steps(scenes, plan), "report") as bar:
        doc = report.write(scenes, out, quick=args.quick, progress=bar.step)
    th = doc["theorems"]["theorems"]
    proved = sum(t["proof"]["status"] == "proved" for t in th)
    failures = doc["theorems"]["failures"]
    chapter = doc["scenes"][0]["census"][-1]
    cert = doc["performance"].get("claims", {}).get("certified_over_naive", {})
    ratio = f", certified/naive {cert['ratio']:.2f}x [{cert['low']:.2f}, {cert['high']:.2f}]" \
        if cert.get("ratio") is not None else ""
    print(f"report: {out}/index.html - {proved}/{len(th)} theorems proved, "
          f"{sum(t['evidence']['examples'] for t in th)} examples, {len(failures)} failures; "
          f"{doc['scenes'][0]['scene']} at {chapter['size'][0]}^2: interior max {chapter['interior_max']:.2e}, "
          f"{chapter['flips']} flips{ratio}; {doc['environment']['seconds']} s")
    for f in failures:
        print(f"FAILED {f}", file=sys.stderr)
    return 1 if failures else 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .serve import run

    if not 0 <= args.port <= 65535:
        raise UsageError(f"--port must be from 0 (any free port) to 65535, not {args.port}")
    scene = load_scene(args.scene)
    try:
        return run(scene, args.host, args.port, args.open, threads=args.threads)
    except OSError as exc:
        if exc.errno in (errno.EADDRINUSE, errno.EADDRNOTAVAIL, errno.EACCES) or isinstance(exc, socket.gaierror):
            raise UsageError(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}; choose another "
                             "--port or --host") from None
        raise


def _toggles(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-shadows", action="store_true", help="cast shadows off: every lit mask is 1 (Try 1)")
    p.add_argument("--disable-light", action="append", metavar="NAME",
                   help="turn the named light off, e.g. L2 (repeatable; Try 2)")


def toggled(scene: Scene, args: argparse.Namespace) -> Scene:
    """The scene with the command line's --no-shadows and --disable-light applied."""
    return scene.toggled(shadows=False if args.no_shadows else None, disabled=args.disable_light or ())


def _toggle_note(args: argparse.Namespace) -> str:
    notes = (["shadows off"] if args.no_shadows else []) + [f"{n} off" for n in args.disable_light or ()]
    return f" ({', '.join(notes)})" if notes else ""


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="symrender", description="Chapter 3 of Symbolic Rendering, proved by testing.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("render", help="render a scene to PNG")
    r.add_argument("--scene", metavar="FILE", help="scene TOML file (default: the chapter-3 scene)")
    r.add_argument("--size", type=int, metavar="N", help="square image of N x N pixels (default 256)")
    r.add_argument("--width", type=int, metavar="W", help="image width, with --height (instead of --size)")
    r.add_argument("--height", type=int, metavar="H", help="image height, with --width")
    r.add_argument("--method", default=DEFAULT_METHOD, choices=methods(),
                   help=f"the renderer (default {DEFAULT_METHOD}: the fused kernel where numba is present, certified "
                        "shadows; numeric is the chapter's per-pixel baseline, exact the Q(sqrt(D)) oracle)")
    r.add_argument("--out", default="render.png", metavar="FILE.png", help="image output (default render.png)")
    r.add_argument("--chambers", metavar="FILE.png", help="also write the chamber map (seed's 9-colour palette)")
    r.add_argument("--backend", choices=("auto", "numpy", "fused"),
                   help="symbolic renderer's backend: auto (default: fused unless --assembly is raw or regularized), "
                        "numpy (the reference) or fused (one kernel, compiled once per machine)")
    r.add_argument("--assembly", choices=("select", "regularized", "raw"),
                   help="symbolic chamber assembly (default select; Try 5: raw shows the cross-chamber NaNs, "
                        "regularized heals them)")
    r.add_argument("--threads", type=int, metavar="N",
                   help="the fused kernel's threads (default: every core this process may use, within its CPU quota; "
                        "the image is the same for any N)")
    r.add_argument("--shadow", choices=("certified", "naive", "stable", "roots"),
                   help="the shadow test's formulation (default certified: exact for the float inputs; the "
                        "chapter's naive, stable and roots tests can be wrong near a skin, and are kept to measure)")
    _toggles(r)
    r.add_argument("--verbose", action="store_true", help="say which effects were simulated and why others were culled")
    r.set_defaults(run=cmd_render)

    dv = sub.add_parser("derivative", help="Cell 6: the image's derivative by one scene parameter, smooth and "
                        "boundary parts, as a figure")
    dv.add_argument("--param", required=True, metavar="P", help="the parameter, e.g. B.center.x, B.radius, "
                    "L1.position.y or e (a wrong name lists the scene's)")
    dv.add_argument("--scene", metavar="FILE", help="scene TOML file (default: the chapter-3 scene)")
    dv.add_argument("--size", type=int, metavar="N", help="square image of N x N pixels (default 64)")
    dv.add_argument("--width", type=int, metavar="W", help="image width, with --height (instead of --size)")
    dv.add_argument("--height", type=int, metavar="H", help="image height, with --width")
    dv.add_argument("--out", default="derivative.png", metavar="FILE.png",
                    help="the figure: the smooth map and the boundary curves coloured by [I] v_n (default "
                         "derivative.png)")
    _toggles(dv)
    dv.set_defaults(run=cmd_derivative)

    c = sub.add_parser("census", help="interior agreement, flip census and arbitration of two renderers")
    c.add_argument("--scene", metavar="FILE", action="append", help="scene file (repeatable; default chapter 3)")
    c.add_argument("--size", type=int, metavar="N", action="append", help="square size (repeatable; default 256)")
    c.add_argument("--methods", default="numeric,symbolic", metavar="A,B", help="the two renderers compared")
    c.add_argument("--arbiter", default="exact", choices=("exact", "none"), help="who decides each flip")
    c.add_argument("--threads", type=int, metavar="N",
                   help="the fused kernel's threads for a symbolic render (default: every core this process may use)")
    c.add_argument("--json", metavar="FILE", help="write the ledger as JSON")
    c.add_argument("--markdown", metavar="FILE.md", help="write the ledger and its findings as Markdown "
                   "(how docs/census.md is made)")
    _toggles(c)
    c.set_defaults(run=cmd_census)

    v = sub.add_parser("verify", help="prove and check the theorems (the pytest checks, outside pytest)")
    v.add_argument("--theorem", metavar="ID", help="one theorem, e.g. 3.1 (default: all)")
    v.add_argument("--profile", default=None, metavar="P", help="dev, ci or deep (default: ci when CI is set)")
    v.add_argument("--json", metavar="FILE", help="write the results as JSON")
    v.set_defaults(run=cmd_verify)

    a = sub.add_parser("accuracy", help="what accuracy costs in time: every formulation on the same inputs")
    a.add_argument("--json", metavar="FILE", help="write the tables as JSON")
    a.add_argument("--plot", default="accuracy.png", metavar="FILE.png", help="accuracy-versus-time plot")
    a.add_argument("--quick", action="store_true", help="smaller populations and frames (about a minute)")
    a.set_defaults(run=cmd_accuracy)

    sv = sub.add_parser("serve", help="the chapter's live simulator (§4) in the browser, driven by these renderers")
    sv.add_argument("--scene", metavar="FILE", help="scene TOML file (default: the chapter-3 scene)")
    sv.add_argument("--port", type=int, default=8765, metavar="N", help="port (default 8765; 0 picks a free one)")
    sv.add_argument("--host", default="127.0.0.1", metavar="HOST",
                    help="address to bind (default 127.0.0.1: this machine only)")
    sv.add_argument("--open", action="store_true", help="open the page in the default browser")
    sv.add_argument("--threads", type=int, metavar="N",
                    help="the fused kernel's threads per render (default: every core this process may use)")
    sv.set_defaults(run=cmd_serve)

    w = sub.add_parser("warm", help="load or compile every kernel now, once per machine, with a progress bar "
                       "(a first render or report does it otherwise)")
    w.set_defaults(run=cmd_warm)

    rp = sub.add_parser("report", help="the main job: theorems, ledger, effects, accuracy, performance as a report")
    rp.add_argument("--scene", metavar="FILE", action="append", help="scene file (repeatable; default: the chapter "
                    "scene and the hard scenes in scenes/)")
    rp.add_argument("--out", default="reports/latest", metavar="DIR", help="output folder (default reports/latest)")
    rp.add_argument("--quick", action="store_true", help="small sizes, ci profile: about 2 minutes on 2 cores")
    rp.set_defaults(run=cmd_report)
    return p


#: errors of the file system that are the user's situation, not a bug: exit 2 with the message
USER_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOTDIR, errno.EISDIR,
               errno.ENAMETOOLONG, errno.ELOOP}


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: its exit code (0; 2 for a user's mistake; 128 + the signal's number when SIGINT or SIGTERM
    ends it, each with its own status every time)."""
    try:
        with interruptible():
            code = _run(argv)
            stop_raising()
        return code
    except KeyboardInterrupt as exc:
        stop_raising()
        code, line = interrupted_message(exc)
        print(line, file=sys.stderr)
        return code


def _run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    problem = cache_problem()
    if problem:
        print(f"symrender: error: {shown(problem, 4000)}; unset SYMRENDER_CACHE or point it at a folder",
              file=sys.stderr)
        return 2
    problem = threads_problem()
    if problem:
        print(f"symrender: error: {shown(problem, 4000)}; unset it to use every core", file=sys.stderr)
        return 2
    try:
        return int(args.run(args))
    except (InvalidArgument, OutputError) as exc:
        print(f"symrender: error: {shown(str(exc), 4000)}", file=sys.stderr)
        return 2
    except OSError as exc:
        if (signum := raised_signal()) is not None:  # the interrupt, reported by a library as an error of its own
            raise Interrupted(signum) from None
        if exc.errno not in USER_ERRNOS:
            raise
        where = f" {exc.filename!r}" if exc.filename else " its messages (standard output)"
        done = "the outputs were written whole before that" if outputs_written() else "nothing was written"
        print(f"symrender: error: cannot write{where}: {exc.strerror}; {done}", file=sys.stderr)
        return 2
    except Exception:  # a bug, not a user mistake, unless it is the interrupt reported as an error of its own
        if (signum := raised_signal()) is not None:
            raise Interrupted(signum) from None
        traceback.print_exc()
        print("symrender: internal error (exit 1): please report the traceback above", file=sys.stderr)
        return 1
