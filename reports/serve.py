"""``symrender serve``: the live simulator (§4) as a local web page driven by the package's renderers.

The server is the standard library's :class:`http.server.ThreadingHTTPServer`:
one user on one machine needs a thread per request and nothing more, and a
framework (starlette, uvicorn) would be two dependencies for four JSON
routes.  Its surface:

* ``GET /`` and ``GET /static/<name>``: the page, its script and its style,
  package data read into memory once at start (no request touches the file
  system, and there is no CDN: the page works offline);
* ``GET /api/scene``: the scene, the first state, the sliders' ranges and the
  chapter's five experiments;
* ``GET /api/render?<state>&seq=N``: both renders and the readouts
  (:func:`reports.simulator.render_state`); renders run one at a time, and a
  request that waited while a newer one arrived is answered
  ``{"superseded": true}`` without rendering, so a dragged slider never queues
  up stale work;
* ``GET /api/probe?<state>&i=&j=``: one pixel (:func:`reports.simulator.probe`);
* ``GET /api/selftest``: Theorem 3.1 on 200 random segments against exact
  arithmetic.

Every parameter is validated (:func:`reports.simulator.parse_state`); a bad
one gets a 400 with a message naming it.  Sizes are bounded (64 to 512), so a
request's memory and time are bounded.  It binds 127.0.0.1 unless told
otherwise.  A client cannot hold the server either:

* a connection that sends nothing for :data:`READ_TIMEOUT` seconds (half-open,
  or too slow to finish a request) is closed;
* at most :data:`MAX_CONNECTIONS` connections are served at once; one past
  that gets a 503 at once and is closed;
* a request line over 64 KiB gets a 414, and more than 100 header lines or one
  over 64 KiB a 431 (the standard library's own limits); no request body is
  ever read.
"""

from __future__ import annotations

import itertools
import json
import math
import threading
import time
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

from renderers import InvalidArgument, Scene

from . import simulator as sim

#: the page's files: name -> content type
STATIC = {"simulator.html": "text/html; charset=utf-8", "simulator.js": "text/javascript; charset=utf-8",
          "simulator.css": "text/css; charset=utf-8"}
#: the longest query string taken (every parameter together is well under 1 kB)
MAX_QUERY = 2048
#: seconds a connection may stay silent before it is closed (a page's requests come within milliseconds)
READ_TIMEOUT = 30.0
#: connections served at once: the page keeps two or three open
MAX_CONNECTIONS = 32
_BUSY_BODY = b'{"error": "too many connections; retry later"}'
_BUSY = (b"HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nContent-Length: "
         + str(len(_BUSY_BODY)).encode() + b"\r\nConnection: close\r\n\r\n" + _BUSY_BODY)


def static_files() -> dict[str, bytes]:
    """The page's files, read from the package once."""
    folder = resources.files("reports") / "static"
    return {name: (folder / name).read_bytes() for name in STATIC}


#: slider ranges: a coordinate moves this many of the scene's lengths either way, a radius from a tenth to 3 times
SPAN, RADIUS_RANGE = 2.0, (0.1, 3.0)


def _experiments(base: Scene) -> list[dict[str, Any]]:
    """The chapter's "Try this" (§4), each as the state it sets and the claim it tests."""
    last = base.light_name(len(base.lights) - 1) if base.lights else None
    return [
        {"id": 1, "title": "Uncheck cast shadows", "set": {"shadows": False},
         "claim": "the shadow lifts; agreement is untouched: the symbolic path just substituted mask -> 1"},
        {"id": 2, "title": f"Uncheck light {last}", "set": {"light_off": len(base.lights) - 1},
         "claim": f"the fill of {last} dies and the shadowed patch plunges to ambient: penumbra -> umbra"},
        {"id": 3, "title": "Drag the blocker's b_x", "set": {"sweep": "x"},
         "claim": "the shadow slides across the sphere while the ellipse overlay migrates: Theorem 3.4's conic, "
                  "tracked live"},
        {"id": 4, "title": "Switch the view to visibility chambers", "set": {"view": "chambers"},
         "claim": "the chambers (surface x lit-masks, plus the background), flips in white: the algebraic "
                  "boundaries with no edge detector"},
        {"id": 5, "title": "Heaviside multiply (raw)", "set": {"assembly": "raw"},
         "claim": "NaNs come from the other chamber (0 * NaN poisons across chambers); the regularized mode "
                  "restores the identity"},
    ]


def scene_description(base: Scene) -> dict[str, Any]:
    start = sim.default_state(base)
    scale = sim.scale_of(base)
    spheres = []
    for s in base.spheres:
        spheres.append({"name": s.name, "center": list(s.center), "radius": s.radius,
                        "ranges": {axis: [s.center[i] - SPAN * scale, s.center[i] + SPAN * scale]
                                   for i, axis in enumerate("xyz")}
                        | {"r": [RADIUS_RANGE[0] * s.radius, RADIUS_RANGE[1] * s.radius]},
                        "step": scale / 200.0})
    return {"e": base.e, "spheres": spheres, "lights": [base.light_name(i) for i in range(len(base.lights))],
            "state": {"sphere": start.sphere, "model": start.model, "size": start.size, "shadows": start.shadows,
                      "lights": list(start.lights), "assembly": start.assembly, "view": start.view},
            "choices": {"model": list(sim.MODELS), "assembly": list(sim.ASSEMBLIES), "view": list(sim.VIEWS),
                        "size": [sim.MIN_SIZE, sim.MAX_SIZE]},
            "experiments": _experiments(base)}


class Simulator:
    """The server's state: the base scene, the render lock, the newest render ticket and the last render
    (which the probe reads)."""

    def __init__(self, base: Scene, threads: int | None = None) -> None:
        self.base = base.check()
        self.threads = threads
        self.files = static_files()
        self.description = scene_description(self.base)
        self._render_lock = threading.Lock()
        self._ticket_lock = threading.Lock()
        self._tickets = itertools.count()
        self._newest = -1
        self._last: sim.Rendered | None = None

    def warm_up(self) -> None:
        """Compile (or load) the kernels and build the probe's expressions before the first request."""
        start = sim.default_state(self.base)
        rendered = sim.render_state(self.base, start, self.threads)
        if rendered.numeric is not None:
            sim.probe(rendered, start.size // 2, start.size // 2)
        self._last = rendered

    def _ticket(self) -> int:
        with self._ticket_lock:
            ticket = next(self._tickets)
            self._newest = ticket
            return ticket

    def render(self, query: dict[str, list[str]]) -> dict[str, Any]:
        state = sim.parse_state(self.base, query, extra=("seq",))
        seq = query.get("seq", ["0"])[0]
        ticket = self._ticket()
        with self._render_lock:
            if ticket < self._newest:
                return {"superseded": True, "seq": seq}
            rendered = sim.render_state(self.base, state, self.threads)
            if rendered.numeric is not None:
                self._last = rendered
        return {**rendered.answer, "seq": seq}

    def probe(self, query: dict[str, list[str]]) -> dict[str, Any]:
        state = sim.parse_state(self.base, query, extra=("i", "j"))
        i = sim.whole(query, "i", -1, 0, state.size - 1)
        j = sim.whole(query, "j", -1, 0, state.size - 1)
        if i < 0 or j < 0:
            raise InvalidArgument("the probe needs the pixel: parameters 'i' (column) and 'j' (row)")
        with self._render_lock:
            rendered = self._last if self._last is not None and self._last.state == state else None
            if rendered is None:
                rendered = sim.render_state(self.base, state, self.threads)
            if rendered.numeric is None:
                return {"diagnostics": rendered.answer["diagnostics"]}
            return sim.probe(rendered, i, j)

    def self_test(self, query: dict[str, list[str]]) -> dict[str, Any]:
        if query:
            raise InvalidArgument(f"the self-test takes no parameters, not {sorted(query)[0][:40]!r}")
        return sim.self_test()


class _Server(ThreadingHTTPServer):
    """The standard library's threading server, with a cap on the connections served at once."""

    daemon_threads = True

    def __init__(self, address: tuple[str, int], handler: type[BaseHTTPRequestHandler], slots: int) -> None:
        super().__init__(address, handler)
        self._slots = threading.BoundedSemaphore(slots)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            try:
                request.sendall(_BUSY)
            except OSError:
                pass
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()


def make_handler(app: Simulator, read_timeout: float = READ_TIMEOUT) -> type[BaseHTTPRequestHandler]:
    routes: dict[str, Callable[[dict[str, list[str]]], dict[str, Any]]] = {
        "/api/render": app.render, "/api/probe": app.probe, "/api/selftest": app.self_test,
        "/api/scene": lambda q: app.description if not q else _no_parameters("/api/scene", q)}

    class Handler(BaseHTTPRequestHandler):
        server_version = "symrender"
        protocol_version = "HTTP/1.1"

        timeout = read_timeout  # every read of a connection waits at most this long (StreamRequestHandler.setup)

        def log_message(self, format: str, *args: Any) -> None:  # quiet: the terminal shows only errors
            pass

        def _send(self, status: int, body: bytes, kind: str) -> None:
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command != "HEAD":
                try:
                    self.wfile.write(body)
                except (BrokenPipeError, ConnectionResetError):  # the page aborted it: a newer one supersedes it
                    self.close_connection = True

        def _json(self, status: int, doc: dict[str, Any]) -> None:
            self._send(status, json.dumps(_finite(doc), allow_nan=False).encode(), "application/json")

        def do_HEAD(self) -> None:
            self.do_GET()

        def do_GET(self) -> None:
            url = urlsplit(self.path)
            if url.path in ("/", "/index.html"):
                return self._send(HTTPStatus.OK, app.files["simulator.html"], STATIC["simulator.html"])
            if url.path.startswith("/static/"):
                name = url.path[len("/static/"):]
                if name in STATIC:
                    return self._send(HTTPStatus.OK, app.files[name], STATIC[name])
                return self._json(HTTPStatus.NOT_FOUND, {"error": f"no such file {name[:60]!r}"})
            route = routes.get(url.path)
            if route is None:
                return self._json(HTTPStatus.NOT_FOUND, {"error": f"no such page {url.path[:60]!r}"})
            if len(url.query) > MAX_QUERY:
                return self._json(HTTPStatus.BAD_REQUEST, {"error": f"the query is longer than {MAX_QUERY} "
                                                                    "characters"})
            try:
                query = parse_qs(url.query, keep_blank_values=True, strict_parsing=bool(url.query),
                                 max_num_fields=32)
                doc = route(query)
            except (InvalidArgument, ValueError) as exc:
                return self._json(HTTPStatus.BAD_REQUEST, {"error": str(exc)})
            return self._json(HTTPStatus.OK, doc)

        def _refuse(self) -> None:
            self._json(HTTPStatus.METHOD_NOT_ALLOWED, {"error": f"{self.command} is not served; the page uses GET"})

        do_POST = do_PUT = do_DELETE = do_PATCH = _refuse

    return Handler


def _no_parameters(path: str, query: dict[str, list[str]]) -> dict[str, Any]:
    raise InvalidArgument(f"{path} takes no parameters, not {sorted(query)[0][:40]!r}")


def _finite(v: Any) -> Any:
    """The document with numpy scalars as Python numbers and every NaN or infinity as null (JSON has neither)."""
    import numpy as np

    if isinstance(v, dict):
        return {str(k): _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def server(base: Scene, host: str = "127.0.0.1", port: int = 0, *, timeout: float = READ_TIMEOUT,
           connections: int = MAX_CONNECTIONS, threads: int | None = None) -> ThreadingHTTPServer:
    """A bound, warmed-up server (not yet serving): ``serve_forever()`` runs it, ``server_address`` has its port.
    ``threads``: the fused kernel's threads per render (default: every usable core)."""
    app = Simulator(base, threads)
    app.warm_up()
    return _Server((host, port), make_handler(app, timeout), connections)


def url_of(httpd: ThreadingHTTPServer) -> str:
    host, port = httpd.server_address[:2]
    name = host.decode() if isinstance(host, bytes) else str(host)
    shown = f"[{name}]" if ":" in name else name
    return f"http://{shown}:{port}/"


def run(base: Scene, host: str, port: int, open_browser: bool, say: Callable[[str], None] = print,
        threads: int | None = None) -> int:
    t0 = time.perf_counter()
    say("symrender serve: loading the kernels and rendering the first state ...")
    httpd = server(base, host, port, threads=threads)
    url = url_of(httpd)
    say(f"serving the live simulator at {url} (ready in {time.perf_counter() - t0:.1f} s; Ctrl-C stops it)")
    if host not in ("127.0.0.1", "localhost", "::1"):
        say(f"note: bound to {host}, so other machines that can reach it can use it")
    if open_browser:
        import webbrowser

        webbrowser.open(url)
    try:
        httpd.serve_forever()
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the command ends with the signal's status
        say("stopped")
        raise
    finally:
        httpd.server_close()
    return 0
