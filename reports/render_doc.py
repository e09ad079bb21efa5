"""report.json -> report.md and index.html (one page, opens from disk, every figure local)."""

from __future__ import annotations

import html

from . import summary
from .accuracy import render_grid
from .timing import interval_cell


def _e(x) -> str:
    return html.escape(str(x))


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _census_rows(scene: dict) -> list[list]:
    rows = []
    for r in scene["census"]:
        arb = r["arbitration"] or {}
        by = ", ".join(f"{k}: {v}" for k, v in r["flips_by_boundary"].items()) or "none"
        rows.append([r["size"][0], f"{r['interior_max']:.3e}", f"{r['interior_max_eps']:.0f}", r["flips"],
                     f"{arb.get('a_right', 0)}/{arb.get('b_right', 0)}/{arb.get('neither', 0)}/{arb.get('tie', 0)}",
                     by, r["raw_assembly"]["nan_pixels"], r["raw_assembly"]["nan_on_surface"]])
    return rows


CENSUS_HEAD = ["size", "interior max |dI|", "in eps", "flips", "arbitration num/sym/neither/tie", "flips by boundary",
               "raw NaN px", "raw NaN on a sphere"]


def swell_rows(notes: dict) -> tuple[list[str], list[list]] | None:
    """Cell 8(a)'s swell, measured (the for-all theorem's evidence notes), as a table."""
    rows = notes.get("swell") if notes else None
    if not rows:
        return None
    head = ["blockers k", "monolithic (ops)", "staged (ops)", "monolithic after CSE", "staged after CSE"]
    return head, [[r["blockers"], r["monolithic"], r["staged"], r["monolithic_cse"], r["staged_cse"]] for r in rows]


def _theorem_rows(doc: dict) -> list[list]:
    out = []
    for t in doc["theorems"]["theorems"]:
        ev = t["evidence"]
        nec = t["necessity"]
        ctl = t.get("controls", [])
        out.append([t["id"], t["title"], t["proof"]["status"], f"{sum(c['rejected'] for c in ctl)}/{len(ctl)}",
                    ev["examples"], ev["hard_examples"], ev["failures"],
                    f"{sum(n['counterexample'] is not None for n in nec)}/{len(nec)}"])
    return out


THEOREM_HEAD = ["id", "theorem", "proof", "false statements rejected", "examples", "hard", "failures",
                "necessity found"]


def _accuracy_rows(acc: dict, key: str) -> tuple[list[str], list[list]]:
    rows = acc[key]
    fams = sorted({r["family"] for r in rows})
    methods = list(dict.fromkeys(r["method"] for r in rows))
    generic = "generic" if "generic" in fams else "camera-generic"
    out = []
    for m in methods:
        cells = {r["family"]: r for r in rows if r["method"] == m}
        out.append([m] + [cells[f]["wrong"] for f in fams] + [interval_cell(cells[generic]["seconds_per_million"], cells[generic]["seconds_per_million_low"],
                                  cells[generic]["seconds_per_million_high"])])
    return ["method"] + fams + ["s per 1e6 (generic) [95% interval]"], out


PENUMBRA_HEAD = ["surface", "pixels", "lit by every light", "penumbra (some)", "umbra (none)"]


def _penumbra_rows(scene: dict) -> list[list]:
    return [[r["surface"], r["pixels"], r["lit_by_all"], r["penumbra"], r["umbra"]] for r in scene["penumbra"]]


def _render_rows(acc: dict) -> list[list]:
    return [[r["scene"], r["method"], r["wrong_chambers"], r["ties"], f"{r['max_error_eps']:.1f}",
             interval_cell(r["seconds_per_megapixel"], r["seconds_per_megapixel_low"], r["seconds_per_megapixel_high"])]
            for r in acc["renders"]]


RENDER_HEAD = ["scene", "renderer", "wrong chambers", "ties", "max |dI| / eps", "s per megapixel [95% interval]"]


def _ms(v) -> str:
    return "-" if v is None else f"{v:.1f}"


def _interval(q) -> str:
    if not q or q.get("ratio") is None:
        return "not measured"
    return f"{q['ratio']:.2f}x [{q['low']:.2f}, {q['high']:.2f}] ({q['pairs']} pairs)"


def _percent(q) -> str:
    if not q or q.get("ratio") is None:
        return "not measured"
    return f"{100 * q['ratio']:.0f}% [{100 * q['low']:.0f}%, {100 * q['high']:.0f}%] ({q['pairs']} pairs)"


def _target_cell(claim: dict) -> str:
    return f"{claim['target']}: {claim['verdict']}"


def performance_blocks(perf: dict) -> list[tuple]:
    """The performance and scale sections as blocks: ("h", text), ("p", text), ("table", head, rows), ("img", src)."""
    b = perf["benchmarks"]
    load = (f"Load average before {perf['load_before']['1min']}, after {perf['load_after']['1min']} (1 min)"
            + (": the machine was busy, read every timing with care." if perf.get("busy") else "."))
    if not b.get("ran"):
        return [("p", f"Benchmarks not run: {b['reason']}"), ("p", load)]
    c = perf["claims"]
    out: list[tuple] = [("p", "Every ratio is a median of pairs of rounds timed interleaved (A, B, A, B...), each "
                               "round started once no other thread of the process was running (a peer's threads may "
                               "spin on after its call returns), with a 95% bootstrap interval; a claim is stated only "
                               "when its interval is on one side of 1. " + load)]
    rows = [["certified / naive, 10^6 generic cases", _interval(c["certified_over_naive"]),
             _target_cell(c["certified_over_naive"]), c["certified_over_naive"]["sentence"]]]
    for size in (256, 1024):
        q = c.get(f"fused_speedup_{size}")
        if q and q.get("ratio") is not None:
            rows.append([f"numeric / fused, chapter scene {size}^2", _interval(q), "", q["sentence"]])
    for backend in ("fused", "numpy"):
        cu = c.get(f"culling_{backend}", {})
        if cu.get("culled_speedup"):
            rows.append([f"full / culled ({backend}), chapter scene", _interval(cu["culled_speedup"]), "",
                         cu["culling"]])
            rows.append([f"share of the shadow tests ({backend}): 1 - shadows off / full", _percent(cu["shadow_share"]),
                         "", cu["shadows"]])
            rows.append([f"full / one light ({backend})", _interval(cu["one_light_speedup"]), "", cu["one_light"]])
    if c["scale_target"].get("ratio") is not None:
        rows.append(["numeric / fused, ring N = 128, K = 4, 1024^2", _interval(c["scale_target"]),
                     _target_cell(c["scale_target"]), c["scale_target"]["sentence"]])
    for n in (128, 512):
        q = c.get(f"threads_grid_{n}")
        if q and q.get("ratio") is not None:
            rows.append([f"one thread / {q['cores']} threads, lattice N = {n}, K = 4, 1024^2", _interval(q),
                         _target_cell(q) if "target" in q else "", q["sentence"]])
    for name, label in (("chapter", "the chapter scene"), ("grid-512", "lattice N = 512, K = 4")):
        q = c.get(f"peer_1024_{name}")
        if q and q.get("ratio") is not None:
            rows.append([f"Mitsuba 3 / fused, {label}, 1024^2", _interval(q), _target_cell(q), q["sentence"]])
    out.append(("table", ["ratio", "median [95% interval]", "target", "what it supports"], rows))
    for st in perf.get("startup", []):
        warm = (f"{st['warm']['median_to_first_frame_s']:.2f} s, of which {st['warm']['median_overhead_s']:.2f} s (at "
                f"most {st['warm']['max_overhead_s']:.2f} s) is not the render (import, analysis, kernel load); "
                f"medians of {st['warm']['runs']} processes")
        if st["cold"] is not None:
            out.append(("p", f"A new process's first frame ({st['scene']}, 256^2): with a cold kernel cache "
                             f"{st['cold']['median_to_first_frame_s']:.2f} s (compiling "
                             f"{st['cold']['median_compile_s']:.1f} s; medians of {st['cold']['runs']} processes), "
                             f"with a warm one {warm}."))
        else:
            out.append(("p", f"A new process's first frame ({st['scene']}, 256^2), with the cache a process of "
                             f"another scene filled (the kernel is the same machine code for every scene, and these "
                             f"processes added nothing to the cache): {warm}."))
    for h in perf.get("help", []):
        out.append(("p", f"A new process answers `{h['command']}` in a median {h['median_s']:.2f} s (at most "
                         f"{h['max_s']:.2f} s over {h['runs']} processes): the command line loads no numba, sympy or "
                         "mpmath before it has a command to run."))
    mem = perf.get("memory")
    if mem:
        out.append(("p", f"Peak memory of a fused {mem['size']}^2 frame: {mem['peak_rss_mib']:.0f} MiB, of which the "
                         f"frame itself is {mem['frame_mib']:.0f} MiB ({mem['seconds']:.2f} s)."))
    sc = perf.get("scale")
    if sc and sc.get("series"):
        out.append(("h", "Scale: cost against the number of spheres"))
        timed = any(s["renderer"] == "mitsuba" for s in sc["series"])
        if timed:
            note = ("Mitsuba 3 (llvm_ad_rgb, Embree BVH) renders the same rings for timing, not for pixel equality: "
                    "1 sample per pixel at the pixel centre, K emitter samples (shadow rays) per pixel.")
        elif sc.get("peer_missing"):
            note = f"Mitsuba 3 is not in this run: {sc['peer_missing']}."
        else:
            note = "Mitsuba 3 is installed but was not timed in this run (its benchmark did not report)."
        out.append(("p", "Median milliseconds per frame of an unchanged scene; the exponent p fits milliseconds ~ "
                         "N^p over every round (95% bootstrap interval), over all N and over N >= 32 where the size, "
                         "not the fixed overhead, sets the cost. A scene's first frame (one measurement, no interval) "
                         "also pays its exact assumption check, effects analysis and tile lists, which are cached for "
                         "the frames after it. " + note))
        ns = sorted({n for s in sc["series"] for n in s["n"]})
        head = ["renderer", "layout", "K"] + [f"N={n}" for n in ns] + ["p (all N)", "p (N >= 32)"]
        rows = []
        for s in sc["series"]:
            by = dict(zip(s["n"], s["median_ms"], strict=True))

            def fit(f):
                return "-" if not f or f.get("exponent") is None else \
                    f"{f['exponent']:.2f} [{f['low']:.2f}, {f['high']:.2f}]"

            rows.append([s["renderer"], s["layout"], s["lights"]] + [_ms(by.get(n)) for n in ns]
                        + [fit(s["exponent"]), fit(s["exponent_n_ge_32"])])
            if s["renderer"] == "fused" and any(v is not None for v in s.get("first_ms", [])):
                first = dict(zip(s["n"], s["first_ms"], strict=True))
                rows.append(["  first frame", s["layout"], s["lights"]] + [_ms(first.get(n)) for n in ns] + ["", ""])
            if s.get("peer_over_fused"):
                rows.append(["mitsuba / fused", s["layout"], s["lights"]]
                            + [_interval(q).split(" (")[0] for q in s["peer_over_fused"]] + ["", ""])
        out.append(("table", head, rows))
        if sc.get("figure"):
            out.append(("img", sc["figure"]))
    return out


def _anchor(name: str) -> str:
    return f'<a id="{name}"></a>'


def _theorem_anchor(t: dict) -> str:
    return "theorem-" + t["id"].replace(".", "-")


def _effects_work_text(eff: list) -> str:
    return " ".join(
        f"{s['scene']} at {w['size']}^2: the culled frame ran {w['shadow_tests']['culled']:,} shadow tests and "
        f"{w['surface_tests']['culled']:,} hit tests, the full form {w['shadow_tests']['full']:,} and "
        f"{w['surface_tests']['full']:,}: " + ("the same frame bit for bit." if w["identical"] else "a DIFFERENT frame.")
        for s in eff for w in [s["work"]])


def _effects_rows(eff: list | None) -> list[list]:
    rows = []
    for s in eff or []:
        for kind, recs in (("simulated", s["simulated"]), ("culled", s["culled"])):
            for r in recs:
                rows.append([s["scene"], kind, r["kind"], r.get("receiver") or "", r.get("blocker") or "",
                             r.get("light") or "", r["reason"]])
    return rows


EFFECTS_HEAD = ["scene", "", "effect", "receiver", "blocker", "light", "reason"]


# -- Markdown -------------------------------------------------------------------------------


def _md_table(head, rows) -> str:
    out = ["| " + " | ".join(map(str, head)) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_fmt(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(out)


DERIVATIVE_HEAD = ["pixel (row, column)", "FD of pixel averages", "total", "boundary part", "|total - FD|",
                   "tolerance", "within", "FD of point samples", "|points - FD|"]


def _derivative_text(d: dict) -> list[str]:
    """The Derivatives section's paragraphs (the numbers of this run)."""
    sm, sw = d["smooth_vs_numeric"], d["swept"]
    curves = ", ".join(f"{n} {k}" for k, n in sorted(d["curves"].items())) or "none"
    return [
        f"d I / d {d['parameter']} on the chapter scene at {d['size']}^2 (Cell 6): the smooth part is sympy's "
        "derivative of each pixel's chamber expression; the boundary part integrates [I] v_n along the traced "
        f"curves ({curves}).",
        f"Smooth part against central differences of the numeric renderer (step {_fmt(sm['step'])}) at "
        f"{sm['pixels']} interior pixels (where the largest channel's derivative is at least 1% of the frame's "
        f"largest): median relative difference {_fmt(sm['median_relative'])}, largest {_fmt(sm['max_relative'])}.",
        f"Swept pixels for a step of {_fmt(sw['step'])}: {sw['predicted']} predicted to first order, {sw['exact']} "
        f"by the exact oracle; {sw['disagree']} disagree, {sw['disagree_outside_ambiguous']} of them outside the "
        f"{sw['ambiguous']} pixels where the linearization is not guaranteed (orange: predicted; blue: missed; "
        "magenta: predicted wrongly). The oracle's chambers, before and after the step: "
        + _stages(sw["decided_by"]) + ".",
        "Check (c) of theorem 3.C6 on the pixels with the largest boundary part: `total` against central "
        "differences of the pixel averages integrated independently, within the check's a posteriori tolerance "
        "(the worst channel; the other columns sum the channels), and the differences of point samples at the "
        "same step:",
    ]


def _stages(decided_by: dict[str, int]) -> str:
    """How many decisions each stage of a filtered oracle made, in words."""
    return ", ".join(f"{n:,} decided by {stage}" for stage, n in decided_by.items()) or "no decisions"


def _stages_sentence(evidence: dict) -> str:
    """The oracles' decisions by stage, as a sentence after the evidence line (empty where none was counted)."""
    decided = evidence.get("decided_by") or {}
    return f" Oracle decisions: {_stages(decided)}." if decided else ""


def _derivative_rows(d: dict) -> list[list]:
    return [[f"({r['pixel'][0]}, {r['pixel'][1]})", r["fd_averages"], r["total"], r["boundary"], r["total_error"],
             r["tolerance"], "yes" if r["within"] else "NO", r["fd_points"], r["points_error"]] for r in d["window"]]


def _simulator_text(d: dict) -> list[str]:
    """The Live simulator section's paragraphs (the numbers of this run)."""
    st = d["self_test"]
    return [
        f"`symrender serve` started in this run. {d['steps']} steps of the blocker's b_x at {d['size']}^2 through "
        f"its HTTP API: the server's work per step (both renders, the census, the pictures) took median "
        f"{_fmt(d['server_ms']['median'])} ms (range {_fmt(d['server_ms']['min'])}-{_fmt(d['server_ms']['max'])}), "
        f"the whole request median {_fmt(d['round_trip_ms']['median'])} ms. The browser's own slider-to-image "
        "time is measured by tests/unit/commands/test_serve.py in a real Chromium.",
        f"Self-test at load: Theorem 3.1 on {st['cases']} random segments, the certified predicate agreeing with "
        f"exact arithmetic on {st['certified_agree']} ({'passed' if st['passed'] else 'FAILED'}), the chapter's "
        f"float formula on {st['naive_agree']}.",
    ] + ([d["note"]] if d.get("note") else [])


TIME_HEAD = ["part", "seconds", "proof", "property check", "necessity", "controls"]


def _time_text(env: dict) -> str:
    sec = env["sections"]
    side = sec["side_by_side"]
    return (f"The run took {env['seconds']} s. Its theorems, scenes, derivatives and ledger ran side by side on "
            f"{side['processes']} processes: {side['busy_seconds']:.1f} s of work in {side['wall_seconds']:.1f} s. "
            "The sections that publish timings then ran one at a time, so that no neighbour's load is in them.")


def _time_rows(env: dict) -> list[list]:
    """Where the run's time went: each theorem by part, the other side-by-side tasks, then the timed sections."""
    sec = env["sections"]
    side = sec["side_by_side"]
    rows: list[list] = [[f"theorem {tid}", f"{t['seconds']:.1f}", f"{t['proof']:.2f}", f"{t['property']:.2f}",
                         f"{t['necessity']:.2f}", f"{t['controls']:.2f}"] for tid, t in side["theorems"].items()]
    rows += [[name, f"{seconds:.1f}", "", "", "", ""] for name, seconds in side["sections"].items()]
    rows += [[f"{name} (alone)", f"{seconds:.1f}", "", "", "", ""] for name, seconds in sec["one_at_a_time"].items()]
    return rows


def _environment_rows(env: dict) -> list[list]:
    return [[k, v] for k, v in env.items() if k != "sections"]


def to_markdown(doc: dict) -> str:
    env = doc["environment"]
    lines = ["# Chapter 3, proved by testing — report", "",
             f"Generated {env['date']} in {env['seconds']} s ({'quick' if env['quick'] else 'full'}; "
             f"Hypothesis profile {env['hypothesis_profile']}). Every number below was computed in this run.", "",
             *summary.markdown(doc["summary"]),
             _anchor("theorems"), "## Theorems", "", _md_table(THEOREM_HEAD, _theorem_rows(doc)), ""]
    for t in doc["theorems"]["theorems"]:
        lines += [_anchor(_theorem_anchor(t)), f"### {t['id']} {t['title']}", "", t["statement"], "",
                  "Hypotheses: " + "; ".join(f"**{h['name']}** {h['statement']}" for h in t["hypotheses"]), "",
                  "Proof steps:", ""]
        lines += [f"1. {s['establishes']} — *{s['method']}*" for s in t["proof"]["steps"]]
        if t.get("controls"):
            lines += ["", "Negative controls (each step run on a statement known to be false; it must reject it):", ""]
            lines += [f"- `{c['step']}` on \"{c['statement']}\": "
                      + (f"rejected (`{c['message']}`)" if c["rejected"] else "**accepted**") for c in t["controls"]]
        lines += ["", f"Evidence: {t['evidence']['examples']} examples ({t['evidence']['hard_examples']} hard), "
                  f"{t['evidence']['failures']} failures; oracle: {t['evidence']['oracle']}."
                  + _stages_sentence(t["evidence"]), ""]
        sw = swell_rows(t["evidence"].get("notes"))
        if sw:
            lines += ["Swell, measured (sympy count_ops of the lit mask):", "", _md_table(*sw), ""]
        elif t["evidence"].get("notes"):
            lines += [f"Measured alongside: `{t['evidence']['notes']}`", ""]
        lines += [f"- without **{n['hypothesis']}**: `{n['counterexample']}`" for n in t["necessity"]]
        if t["findings"]:
            lines += ["", "Corrections to the seed:"] + [f"- {f}" for f in t["findings"]]
        lines.append("")
    lines += [_anchor("renders"), "## Renders and the ledger", ""]
    for s in doc["scenes"]:
        lines += [f"### {s['scene']}", "", _md_table(CENSUS_HEAD, _census_rows(s)), ""]
        if s.get("penumbra"):
            lines += ["Cell 5(b), penumbra as XOR (pixels at the figure size):", "",
                      _md_table(PENUMBRA_HEAD, _penumbra_rows(s)), ""]
        lines += [f"![{k}]({v})" for k, v in s["figures"].items()]
        lines.append("")
    if doc.get("derivatives"):
        d = doc["derivatives"]
        text = _derivative_text(d)
        lines += ["## Derivatives", ""] + [x for t in text for x in (t, "")]
        lines += [_md_table(DERIVATIVE_HEAD, _derivative_rows(d)), ""]
        lines += [f"![{k}]({v})" for k, v in d["figures"].items()] + [""]
    if doc.get("simulator"):
        d = doc["simulator"]
        lines += ["## Live simulator", ""] + [x for t in _simulator_text(d) for x in (t, "")]
        lines += [f"![the live simulator]({d['figure']})", ""] if d.get("figure") else []
    if doc.get("effects"):
        lines += [_anchor("effects"), "## Effects", "", _effects_work_text(doc["effects"]), "",
                  _md_table(EFFECTS_HEAD, _effects_rows(doc["effects"])), ""]
    acc = doc["accuracy"]
    for key, title in (("predicate", "Shadow Predicate: wrong answers"), ("hit_test", "Camera hit test: wrong answers")):
        head, rows = _accuracy_rows(acc, key)
        lines += ([_anchor("accuracy")] if key == "predicate" else []) + [
            f"## What accuracy costs — {title}", "", _md_table(head, rows), ""]
    lines += [_anchor("renders-like-for-like"), "### Renders against the exact oracle, like for like", "",
              "Each row is one backend, run with every shadow test; each cell gives the wrong chambers against the "
              "exact oracle and the seconds per megapixel.", "", _md_table(*render_grid(acc)), "",
              "Each render in detail:", "", _md_table(RENDER_HEAD, _render_rows(acc)), "",
              f"![accuracy]({acc['figure']})", "", _anchor("performance"), "## Performance", ""]
    for block in performance_blocks(doc["performance"]):
        if block[0] == "h":
            lines += [f"## {block[1]}", ""]
        elif block[0] == "p":
            lines += [block[1], ""]
        elif block[0] == "table":
            lines += [_md_table(block[1], block[2]), ""]
        else:
            lines += [f"![scale]({block[1]})", ""]
    pit = doc["pitfalls"]
    lines += ["", "## Pitfalls, measured", "", _md_table(["claim (seed)", "measured here"],
                                                        [[r["claim"], r["measured"]] for r in pit["seed_vs_measured"]]),
              "", "Seed Cell 2 re-measured: " + ", ".join(f"{k} {_fmt(v)}" for k, v in pit["cell2"].items()), "",
              "## Where this run's time went", "", _time_text(env), "", _md_table(TIME_HEAD, _time_rows(env)), "",
              "## Environment", "", _md_table(["", ""], _environment_rows(env)), ""]
    return "\n".join(lines)


# -- HTML -----------------------------------------------------------------------------------


def _html_table(head, rows) -> str:
    h = "".join(f"<th>{_e(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{_e(_fmt(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


CSS = """body{font:14px/1.45 system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0 1.2em}td,th{border:1px solid #ccc;padding:3px 7px;text-align:left}
th{background:#f2f2f2}.grid{display:flex;flex-wrap:wrap;gap:8px}.grid img{width:270px}
code{background:#f6f6f6;padding:1px 4px;font-size:12px}h2{border-bottom:1px solid #ddd;padding-top:.6em}"""

CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }
  document.getElementById('image-check').textContent = 'decoded ' + ok + ' of ' + imgs.length + ' images';
});
</script>"""


def _notes_html(notes) -> str:
    sw = swell_rows(notes)
    if sw:
        return "<p>Swell, measured (sympy count_ops of the lit mask):</p>" + _html_table(*sw)
    return f"<p>Measured alongside: <code>{_e(notes)}</code></p>" if notes else ""


def to_html(doc: dict) -> str:
    env = doc["environment"]
    parts = [f"<!doctype html><html lang=en><head><meta charset=utf-8><title>Chapter 3 report</title>"
             f"<style>{CSS}</style></head><body>",
             "<h1>Chapter 3, proved by testing</h1>",
             f"<p>Generated {_e(env['date'])} in {_e(env['seconds'])} s ({'quick' if env['quick'] else 'full'}; "
             f"Hypothesis profile {_e(env['hypothesis_profile'])}). Every number was computed in this run. "
             f"<span id=image-check>images not yet checked</span></p>",
             summary.html(doc["summary"], _e),
             "<h2 id=theorems>Theorems</h2>", _html_table(THEOREM_HEAD, _theorem_rows(doc))]
    for t in doc["theorems"]["theorems"]:
        steps = "".join(f"<li>{_e(s['establishes'])} — <i>{_e(s['method'])}</i></li>" for s in t["proof"]["steps"])
        nec = "".join(f"<li>without <b>{_e(n['hypothesis'])}</b>: <code>{_e(n['counterexample'])}</code></li>"
                      for n in t["necessity"])
        ctl = "".join(f"<li><code>{_e(c['step'])}</code> on &ldquo;{_e(c['statement'])}&rdquo;: "
                      + (f"rejected (<code>{_e(c['message'])}</code>)" if c["rejected"] else "<b>accepted</b>")
                      + "</li>" for c in t.get("controls", []))
        ctl = (f"<details><summary>Negative controls: {sum(c['rejected'] for c in t.get('controls', []))} of "
               f"{len(t.get('controls', []))} steps rejected a false statement</summary><ul>{ctl}</ul></details>"
               if ctl else "")
        finds = "".join(f"<li>{_e(f)}</li>" for f in t["findings"])
        parts.append(f"<h3 id='{_theorem_anchor(t)}'>{_e(t['id'])} {_e(t['title'])}</h3><p>{_e(t['statement'])}</p><ol>{steps}</ol>{ctl}"
                     f"<p>Evidence: {t['evidence']['examples']} examples ({t['evidence']['hard_examples']} hard), "
                     f"{t['evidence']['failures']} failures; oracle: {_e(t['evidence']['oracle'])}."
                     f"{_e(_stages_sentence(t['evidence']))}</p>"
                     + _notes_html(t["evidence"].get("notes")) + f"<ul>{nec}</ul>"
                     + (f"<p>Corrections to the seed:</p><ul>{finds}</ul>" if finds else ""))
    parts.append("<h2 id=renders>Renders and the ledger</h2>")
    for s in doc["scenes"]:
        imgs = "".join(f"<img src='{_e(v)}' alt='{_e(k)}'>" for k, v in s["figures"].items())
        pen = (f"<p>Cell 5(b), penumbra as XOR (pixels at the figure size):</p>"
               f"{_html_table(PENUMBRA_HEAD, _penumbra_rows(s))}") if s.get("penumbra") else ""
        parts.append(f"<h3>{_e(s['scene'])}</h3>{_html_table(CENSUS_HEAD, _census_rows(s))}{pen}"
                     f"<div class=grid>{imgs}</div>")
    if doc.get("derivatives"):
        d = doc["derivatives"]
        parts += ["<h2>Derivatives</h2>"] + [f"<p>{_e(t)}</p>" for t in _derivative_text(d)]
        parts += [_html_table(DERIVATIVE_HEAD, _derivative_rows(d)), "<div class=grid>"
                  + "".join(f"<img src='{_e(v)}' alt='{_e(k)}' style='width:auto;max-width:560px'>"
                            for k, v in d["figures"].items()) + "</div>"]
    if doc.get("simulator"):
        d = doc["simulator"]
        parts += ["<h2>Live simulator</h2>"] + [f"<p>{_e(t)}</p>" for t in _simulator_text(d)]
        if d.get("figure"):
            parts.append(f"<img src='{_e(d['figure'])}' alt='the live simulator' style='width:auto;max-width:100%'>")
    if doc.get("effects"):
        parts += ["<h2 id=effects>Effects</h2>", f"<p>{_e(_effects_work_text(doc['effects']))}</p>",
                  _html_table(EFFECTS_HEAD, _effects_rows(doc["effects"]))]
    acc = doc["accuracy"]
    for key, title in (("predicate", "Shadow Predicate: wrong answers"), ("hit_test", "Camera hit test: wrong answers")):
        head, rows = _accuracy_rows(acc, key)
        anchor = " id=accuracy" if key == "predicate" else ""
        parts += [f"<h2{anchor}>What accuracy costs — {_e(title)}</h2>", _html_table(head, rows)]
    parts += ["<h3 id=renders-like-for-like>Renders against the exact oracle, like for like</h3>",
              "<p>Each row is one backend, run with every shadow test; each cell gives the wrong chambers against "
              "the exact oracle and the seconds per megapixel.</p>", _html_table(*render_grid(acc)),
              "<details><summary>Each render in detail</summary>", _html_table(RENDER_HEAD, _render_rows(acc)),
              "</details>",
              f"<img src='{_e(acc['figure'])}' alt='accuracy against time' style='max-width:720px'>",
              "<h2 id=performance>Performance</h2>"]
    for block in performance_blocks(doc["performance"]):
        if block[0] == "h":
            parts.append(f"<h2>{_e(block[1])}</h2>")
        elif block[0] == "p":
            parts.append(f"<p>{_e(block[1])}</p>")
        elif block[0] == "table":
            parts.append(_html_table(block[1], block[2]))
        else:
            parts.append(f"<img src='{_e(block[1])}' alt='cost against scene size' style='max-width:720px'>")
    pit = doc["pitfalls"]
    parts += ["<h2>Pitfalls, measured</h2>",
              _html_table(["claim (seed)", "measured here"], [[r["claim"], r["measured"]] for r in pit["seed_vs_measured"]]),
              "<p>Seed Cell 2 re-measured:</p>", _html_table(["", ""], [[k, v] for k, v in pit["cell2"].items()]),
              "<h2>Where this run's time went</h2>", f"<p>{_e(_time_text(env))}</p>",
              _html_table(TIME_HEAD, _time_rows(env)),
              "<h2>Environment</h2>", _html_table(["", ""], _environment_rows(env)), CHECK, "</body></html>"]
    return "\n".join(parts)
