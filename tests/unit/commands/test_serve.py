"""``symrender serve``: the live simulator's API, its safety, and the page in a real Chromium."""

from __future__ import annotations

import json
import math
import socket
import statistics
import threading
import time
import urllib.error
import urllib.request
from fractions import Fraction

import numpy as np
import pytest

from renderers import Scene
from renderers.formulas import algebra
from renderers.predicates.exact import Oracle
from reports import serve
from reports import simulator as sim
from reports.live import chromium as _chromium

#: under -n, this module's tests share one worker, so its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_serve")


@pytest.fixture(scope="module")
def live():
    httpd = serve.server(Scene.default())
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield httpd, serve.url_of(httpd)
    httpd.shutdown()
    httpd.server_close()


def get(url: str, method: str = "GET") -> tuple[int, dict]:
    request = urllib.request.Request(url, method=method)
    try:
        with urllib.request.urlopen(request, timeout=120) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_it_binds_this_machine_only_unless_told_otherwise(live):
    httpd, url = live
    assert httpd.server_address[0] == "127.0.0.1" and url.startswith("http://127.0.0.1:")


@pytest.mark.parametrize(("query", "names"), [
    ("size=10000", "'size' must be a whole number from 64 to 512"),
    ("size=63", "'size' must be a whole number from 64 to 512"),
    ("size=%C2%B2", "'size' must be a whole number from 64 to 512"),  # a superscript 2: a Unicode digit
    ("size=" + "9" * 1000, "'size' must be a whole number from 64 to 512"),
    ("x=abc", "'x' must be a number"),
    ("x=nan", "'x' must be finite"),
    ("r=-1", "'r' must be positive"),
    ("lights=1", "'lights' must be 2 digits 0 or 1"),
    ("model=flat", "'model' must be one of blinn, phong"),
    ("sphere=7", "'sphere' must be a whole number from 0 to 1"),
    ("x=1&x=2", "'x' is given 2 times"),
    ("bogus=1", "unknown parameter 'bogus'"),
])
def test_a_bad_parameter_gets_a_400_naming_it_and_nothing_is_rendered(live, query, names):
    _, url = live
    status, doc = get(f"{url}api/render?{query}")
    assert status == 400 and names in doc["error"], doc
    assert "numeric" not in doc


def test_an_unknown_page_is_a_404_and_another_method_a_405(live):
    _, url = live
    assert get(f"{url}etc/passwd")[0] == 404
    assert get(f"{url}static/../serve.py")[0] == 404
    assert get(f"{url}api/render", method="POST")[0] == 405


def test_a_state_that_breaks_a_standing_assumption_gets_the_validator_s_messages_and_no_render(live):
    _, url = live
    status, doc = get(f"{url}api/render?z=0.2")
    assert status == 200 and "numeric" not in doc
    assert any("intersect" in m for m in doc["diagnostics"]), doc
    status, after = get(f"{url}api/render")  # the server goes on working
    assert status == 200 and after["ledger"]["flips"] == 0


def test_a_render_overtaken_by_a_newer_request_is_answered_superseded_without_rendering():
    app = serve.Simulator(Scene.default())
    answers: dict[str, dict] = {}
    app._render_lock.acquire()  # a slow render in progress
    older = threading.Thread(target=lambda: answers.setdefault("older", app.render({"x": ["0.4"], "size": ["64"]})))
    older.start()
    deadline = time.monotonic() + 30
    while app._newest < 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    newer = threading.Thread(target=lambda: answers.setdefault("newer", app.render({"x": ["0.3"], "size": ["64"]})))
    newer.start()
    while app._newest < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    app._render_lock.release()
    older.join(60)
    newer.join(60)
    assert answers["older"] == {"superseded": True, "seq": "0"}
    assert "numeric" in answers["newer"] and answers["newer"]["size"] == 64


def test_concurrent_requests_each_get_a_whole_answer(live):
    _, url = live
    results: list[tuple[int, dict]] = []
    threads = [threading.Thread(target=lambda k=k: results.append(get(f"{url}api/probe?size=64&i={k}&j=30")))
               for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert len(results) == 8 and all(status == 200 and "chambers" in doc for status, doc in results)


def _shadowed_pixel(scene: Scene, size: int) -> tuple[int, int]:
    """A pixel on A where L1 is blocked by B (chamber 9 of the chapter's code), with its 5 x 5 neighbours too (a
    click lands within a screen pixel of where it is aimed)."""
    from renderers import render

    codes = render(scene, size, method="symbolic").chambers
    inside = np.ones(codes.shape, dtype=bool)
    for dj in range(-2, 3):
        for di in range(-2, 3):
            inside &= np.roll(codes, (dj, di), axis=(0, 1)) == 1 + 8
    rows, cols = np.nonzero(inside)
    k = len(rows) // 2
    return int(cols[k]), int(rows[k])


def test_the_probe_s_chambers_and_shadow_signs_are_the_exact_oracle_s_for_that_pixel(live):
    _, url = live
    scene = Scene.default()
    i, j = _shadowed_pixel(scene, 128)
    status, p = get(f"{url}api/probe?size=128&i={i}&j={j}")
    assert status == 200, p
    oracle = Oracle(scene)
    x, y = oracle.pixel_centre(i, j, 128, 128)
    decision = oracle.decide(x, y)
    assert p["chambers"]["exact"]["code"] == decision.code == 9
    assert p["chambers"]["symbolic"]["code"] == p["chambers"]["numeric"]["code"] == 9
    exact_p = algebra.hit_point(oracle.e, Fraction(x), Fraction(y), decision.t)
    for s in p["shadows"]:
        l = [scene.light_name(m) for m in range(len(scene.lights))].index(s["light"])
        b = scene.sphere_index(s["blocker"])
        signs = oracle.shadow_signs(exact_p, l, b)
        assert [s["exact"]["signs"][k] for k in ("delta_s", "b2", "ab")] == list(signs)
        assert s["certified"]["blocked"] == s["exact"]["blocked"] == (s["light"] == "L1")
        assert s["certified"]["route"].startswith(("decided by stage", "fell back"))
    assert np.allclose(p["colour"]["symbolic"], p["colour"]["exact"], rtol=0, atol=1e-12)


def test_the_conic_overlay_lies_on_delta_b_equal_to_zero():
    scene = Scene.default()
    size = 256
    c = sim.ellipse(scene, 1, size, size)
    assert c["ellipse"] and c["identity"]
    h = scene.half_width
    b = scene.spheres[1]
    worst = 0.0
    for u in np.linspace(0.0, 2.0 * math.pi, 17)[:-1]:
        # the page's ellipse (canvas: angle clockwise on a y-down screen), back to the image plane
        dx, dy = c["axes"][0] * math.cos(u), c["axes"][1] * math.sin(u)
        col = c["centre"][0] + dx * math.cos(c["angle"]) - dy * math.sin(c["angle"])
        row = c["centre"][1] + dx * math.sin(c["angle"]) + dy * math.cos(c["angle"])
        x, y = (2.0 * col / size - 1.0) * h, (1.0 - 2.0 * row / size) * h
        q = algebra.camera_quadratic(scene.e, x, y, b.center, b.radius)
        # Delta against its own terms' size: 0 on the conic up to rounding of the ellipse's parameters
        worst = max(worst, abs(algebra.discriminant(q)) / (q.b * q.b + abs(q.a * q.c)))
    assert worst < 1e-12, f"the drawn ellipse is {worst:.3g} off Delta_B = 0"


def test_the_self_test_checks_200_segments_that_meet_the_theorem_s_hypotheses():
    r = sim.self_test()
    assert r["cases"] == 200 and r["passed"] and r["certified_agree"] == 200
    for p, l, c, radius in sim.self_test_cases():
        assert algebra.power(tuple(p), tuple(c), radius) > 0 and algebra.power(tuple(l), tuple(c), radius) > 0
    assert 0 < r["blocked"] < 200


def test_serve_refuses_a_bad_port_with_exit_2(capsys):
    from reports.cli import main

    assert main(["serve", "--port", "70000"]) == 2
    err = capsys.readouterr().err
    assert "--port must be from 0" in err and "Traceback" not in err


def test_serve_says_the_port_is_taken_with_exit_2(live, capsys):
    from reports.cli import main

    httpd, _ = live
    assert main(["serve", "--port", str(httpd.server_address[1])]) == 2
    err = capsys.readouterr().err
    assert "cannot listen on 127.0.0.1" in err and "Traceback" not in err


# ---------------------------------------------------------------------------------------
# The page in Chromium
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def page(live):
    browser_path = _chromium()
    if browser_path is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's chromium)")
    playwright = pytest.importorskip("playwright.sync_api")
    _, url = live
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=browser_path, args=["--no-sandbox", "--disable-gpu"])
        pg = browser.new_page(viewport={"width": 1500, "height": 1200})
        errors: list[str] = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.goto(url)
        pg.wait_for_selector("body[data-ready='1']", timeout=120_000)
        pg.errors = errors
        yield pg
        browser.close()


def _frame(pg) -> int:
    return int(pg.evaluate("window.symrender.renders"))


def _await_frame(pg, after: int) -> dict:
    pg.wait_for_function(f"window.symrender.renders > {after} && window.symrender.pending.size === 0",
                         timeout=120_000)
    return pg.evaluate("window.symrender.last")


def _reset(pg) -> dict:
    before = _frame(pg)
    pg.click("#reset")
    return _await_frame(pg, before)


@pytest.mark.slow
def test_the_page_loads_and_shows_the_self_test_passing(page):
    assert page.inner_text("#selftest").startswith("self-test passed: Theorem 3.1 on 200 random segments")
    assert not page.errors, page.errors


@pytest.mark.slow
def test_dragging_b_x_changes_the_image_moves_the_conic_and_updates_the_ledger(page):
    first = _reset(page)
    ledger = page.inner_text("#ledger-frame")
    page.focus("#slider-x")
    frame = _frame(page)
    for _ in range(10):
        page.keyboard.press("ArrowRight")
    after = _await_frame(page, frame)
    assert after["main"] != first["main"] and after["numeric"] != first["numeric"]
    assert after["conic"]["centre"][0] > first["conic"]["centre"][0] + 1.0, (first["conic"], after["conic"])
    assert page.inner_text("#ledger-frame") != ledger
    assert page.inner_text("#ledger-flips") == f"flips\t{after['ledger']['flips']}"


@pytest.mark.slow
def test_turning_shadows_off_leaves_the_agreement_untouched(page):
    _reset(page)
    frame = _frame(page)
    page.uncheck("#shadows")
    after = _await_frame(page, frame)
    assert after["ledger"]["flips"] == 0 and page.inner_text("#ledger-flips") == "flips\t0"
    assert after["ledger"]["interior_max"] < 1e-12
    assert {c["code"] for c in after["chambers"]} <= {0, 1 + 4 + 8, 2 + 4 + 8}, after["chambers"]  # every mask 1


@pytest.mark.slow
def test_turning_light_2_off_changes_the_chamber_set(page):
    before = _reset(page)
    frame = _frame(page)
    page.uncheck("#light-1")
    after = _await_frame(page, frame)
    codes_before = {c["code"] for c in before["chambers"]}
    codes_after = {c["code"] for c in after["chambers"]}
    assert codes_after != codes_before and not any(code & 8 for code in codes_after)
    assert "L2" not in page.inner_text("#chambers")


@pytest.mark.slow
def test_the_raw_assembly_shows_nans_and_the_regularized_none(page):
    _reset(page)
    frame = _frame(page)
    page.select_option("#assembly", "raw")
    raw = _await_frame(page, frame)
    assert raw["ledger"]["nan_pixels"] > 0
    assert page.inner_text("#ledger-nan") == f"NaN pixels (raw assembly)\t{raw['ledger']['nan_pixels']}"
    frame = _frame(page)
    page.select_option("#assembly", "regularized")
    assert _await_frame(page, frame)["ledger"]["nan_pixels"] == 0


@pytest.mark.slow
def test_a_state_that_breaks_an_assumption_shows_the_diagnostics_and_the_page_keeps_working(page):
    _reset(page)
    page.evaluate("""() => { const s = document.getElementById('slider-z');
                             s.value = 0.2; s.dispatchEvent(new Event('input')); }""")
    page.wait_for_selector("#diagnostics:not([hidden])", timeout=120_000)
    assert "intersect" in page.inner_text("#diagnostics")
    back = _reset(page)
    assert page.is_hidden("#diagnostics") and back["ledger"]["flips"] == 0


@pytest.mark.slow
def test_a_probed_pixel_shows_the_exact_oracle_s_chamber_for_it(page):
    _reset(page)
    scene = Scene.default()
    size = int(page.evaluate("window.symrender.last.size"))
    i, j = _shadowed_pixel(scene, size)
    box = page.locator("#main").bounding_box()
    page.evaluate("window.symrender.lastProbe = null")
    page.locator("#main").click(position={"x": (i + 0.5) * box["width"] / size,
                                          "y": (j + 0.5) * box["height"] / size})
    page.wait_for_function("window.symrender.lastProbe !== null", timeout=120_000)
    p = page.evaluate("window.symrender.lastProbe")
    assert abs(p["pixel"][0] - i) <= 1 and abs(p["pixel"][1] - j) <= 1, (p["pixel"], (i, j))
    i, j = p["pixel"]  # the pixel the click landed on
    oracle = Oracle(scene)
    decision = oracle.decide(*oracle.pixel_centre(i, j, size, size))
    assert p["pixel"] == [i, j] and p["chambers"]["exact"]["code"] == decision.code
    assert f"chamber (exact)\t{decision.code}: A, lit by L2" in page.inner_text("#probe")
    assert "certified: blocked" in page.inner_text("#probe") and "exact oracle: blocked" in page.inner_text("#probe")


@pytest.mark.slow
def test_each_of_the_five_experiments_runs_and_reports_what_it_measured(page):
    for k in range(1, 6):
        page.click(f"#try-{k}")
        page.wait_for_function(f"!document.querySelector('#measured-{k}').textContent.startsWith('running')"
                               f" && document.querySelector('#measured-{k}').textContent !== ''", timeout=300_000)
        text = page.inner_text(f"#measured-{k}")
        assert text.startswith("measured: ") and "ok" in page.get_attribute(f"#measured-{k}", "class"), text
    assert not page.errors, page.errors


@pytest.mark.slow
def test_slider_step_to_image_latency_is_measured_at_256(page, record_property):
    # a measurement, not a timed assert: this machine is shared.  The page times each step from the input event
    # to both images decoded and drawn; the numbers go to the test report (record_property) and the README
    _reset(page)
    page.focus("#slider-x")
    page.evaluate("window.symrender.latencies = []")
    for _ in range(20):
        frame = _frame(page)
        page.keyboard.press("ArrowLeft")
        _await_frame(page, frame)
    ms = page.evaluate("window.symrender.latencies")
    assert len(ms) == 20 and all(v > 0 for v in ms)
    record_property("slider_to_image_ms_median", statistics.median(ms))
    record_property("slider_to_image_ms_max", max(ms))
    print(f"slider step -> image drawn at 256^2: median {statistics.median(ms):.0f} ms, "
          f"range {min(ms):.0f}-{max(ms):.0f} ms over {len(ms)} steps")


@pytest.mark.slow
def test_the_newest_request_asks_again_when_the_server_skipped_it_for_an_older_one_arriving_later(page):
    # requests can reach the server out of order: an older slider step arriving after the newest makes the server
    # answer the newest {"superseded": true} while the page has dropped the older one, so the page stayed without
    # its frame (a CI run timed out here).  The server's reply is played back for the newest request once
    _reset(page)
    answered: list[str] = []

    def skip_once(route):
        if answered:
            route.continue_()
            return
        answered.append(route.request.url)
        seq = route.request.url.rsplit("seq=", 1)[1].split("&")[0]
        route.fulfill(status=200, content_type="application/json", body=json.dumps({"superseded": True, "seq": seq}))

    page.route("**/api/render?*", skip_once)
    try:
        frame = _frame(page)
        page.focus("#slider-x")
        page.keyboard.press("ArrowRight")
        try:
            page.wait_for_function(f"window.symrender.renders > {frame} && window.symrender.pending.size === 0",
                                   timeout=60_000)
        except Exception as exc:  # playwright's TimeoutError
            raise AssertionError(f"no frame within 60 s after the server skipped the newest request "
                                 f"({answered}): {exc}") from None
    finally:
        page.unroute("**/api/render?*")
    assert len(answered) == 1 and not page.errors, (answered, page.errors)


@pytest.fixture(scope="module")
def guarded():
    """A server with a short read timeout and room for two connections, to test both without waiting long."""
    httpd = serve.server(Scene.default(), timeout=0.5, connections=2)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield httpd.server_address[:2]
    httpd.shutdown()
    httpd.server_close()


def _connect(address) -> socket.socket:
    return socket.create_connection(address, timeout=10)


def _closed_within(sock, seconds: float) -> bool:
    """Whether the server closes the connection (a read returns nothing) within ``seconds``."""
    sock.settimeout(seconds)
    try:
        while sock.recv(4096):
            pass
        return True
    except TimeoutError:
        return False
    finally:
        sock.close()


@pytest.mark.parametrize("sent", [b"", b"GET /api/sce"], ids=["half-open", "slow"])
def test_a_connection_that_goes_silent_is_closed_after_the_read_timeout(guarded, sent):
    sock = _connect(guarded)
    sock.sendall(sent)
    t0 = time.perf_counter()
    assert _closed_within(sock, 5.0), "the server kept a silent connection open"
    assert time.perf_counter() - t0 >= 0.4  # not before its timeout


def test_past_the_connection_cap_a_client_gets_503_at_once_and_a_slot_frees_when_one_ends(guarded):
    held = [_connect(guarded) for _ in range(2)]
    time.sleep(0.1)  # both accepted and holding their slots
    extra = _connect(guarded)
    extra.settimeout(5)
    reply = extra.recv(4096)
    extra.close()
    assert reply.startswith(b"HTTP/1.1 503") and b"too many connections" in reply
    for sock in held:
        sock.close()
    time.sleep(0.7)  # the held connections end (closed by their clients, or by the timeout)
    status, _ = get(f"http://{guarded[0]}:{guarded[1]}/api/scene")
    assert status == 200


# each request ends where the server stops reading it, so that no unread byte turns its close into a reset
@pytest.mark.parametrize("request_bytes, status", [
    (b"GET /?" + b"a" * (65_537 - 6), b"414"),
    (b"GET / HTTP/1.1\r\n" + b"".join(b"X-%d: 1\r\n" % k for k in range(101)), b"431"),
    (b"GET / HTTP/1.1\r\nX-Big: " + b"b" * (65_537 - 7), b"431"),
], ids=["long request line", "too many headers", "a header too long"])
def test_an_oversized_request_is_refused_with_its_status(guarded, request_bytes, status):
    sock = _connect(guarded)
    sock.sendall(request_bytes)
    reply = sock.recv(4096)
    sock.close()
    assert reply.split(b" ")[1] == status, reply[:200]
