"""report.json -> report.md and index.html (one page, opens from disk, every figure local)."""

from __future__ import annotations

import html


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


def _theorem_rows(doc: dict) -> list[list]:
    out = []
    for t in doc["theorems"]["theorems"]:
        ev = t["evidence"]
        nec = t["necessity"]
        out.append([t["id"], t["title"], t["proof"]["status"], ev["examples"], ev["hard_examples"], ev["failures"],
                    f"{sum(n['counterexample'] is not None for n in nec)}/{len(nec)}"])
    return out


THEOREM_HEAD = ["id", "theorem", "proof", "examples", "hard", "failures", "necessity found"]


def _accuracy_rows(acc: dict, key: str) -> tuple[list[str], list[list]]:
    rows = acc[key]
    fams = sorted({r["family"] for r in rows})
    methods = list(dict.fromkeys(r["method"] for r in rows))
    generic = "generic" if "generic" in fams else "camera-generic"
    out = []
    for m in methods:
        cells = {r["family"]: r for r in rows if r["method"] == m}
        out.append([m] + [cells[f]["wrong"] for f in fams] + [f"{cells[generic]['seconds_per_million']:.3g}"])
    return ["method"] + fams + ["s per 1e6 (generic)"], out


def _render_rows(acc: dict) -> list[list]:
    return [[r["scene"], r["method"], r["wrong_chambers"], r["ties"], f"{r['max_error_eps']:.1f}",
             f"{r['seconds_per_megapixel']:.3f}"] for r in acc["renders"]]


RENDER_HEAD = ["scene", "renderer", "wrong chambers", "ties", "max |dI| / eps", "s per megapixel"]


def _perf_rows(perf: dict) -> list[list]:
    b = perf["benchmarks"]
    if not b.get("ran"):
        return []
    return [[r["group"], r["name"], f"{r['min_s'] * 1e3:.2f}", f"{r['median_s'] * 1e3:.2f}", r["rounds"],
             "-" if r["ratio_to_baseline"] is None else f"{r['ratio_to_baseline']:.2f}x", r["baseline"]]
            for r in b["rows"]]


def _targets(b: dict) -> str:
    def f(v):
        return "not measured" if v is None else f"{v:.2f}x"

    def pct(v):
        return "not measured" if v is None else f"{100 * v:.0f}%"

    text = (f"Targets, measured in this run: certified / naive on 10^6 generic cases "
            f"{f(b.get('certified_over_naive'))} (target <= 1.5x); fused symbolic over numeric at 1024^2 "
            f"{f(b.get('fused_speedup_over_numeric_1024'))} faster (target >= 15x); culled over full at 1024^2 "
            f"(fused) {f(b.get('culled_speedup_over_full_1024'))} faster (target >= 1.3x).")
    for backend, c in (b.get("culling") or {}).items():
        if c["culled_speedup_over_full"] is None:
            continue
        text += (f" {backend}: culled over full {f(c['culled_speedup_over_full'])}; shadows off saves "
                 f"{f(c['shadows_off_speedup'])}, one light {f(c['one_light_speedup'])}; all shadow tests are "
                 f"{pct(c['shadow_share_of_full'])} of the full render, which bounds what culling shadow tests "
                 "on the chapter scene can save.")
    return text


PERF_HEAD = ["group", "benchmark", "min ms", "median ms", "rounds", "ratio", "baseline"]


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


def to_markdown(doc: dict) -> str:
    env = doc["environment"]
    lines = ["# Chapter 3, proved by testing — report", "",
             f"Generated {env['date']} in {env['seconds']} s ({'quick' if env['quick'] else 'full'}; "
             f"Hypothesis profile {env['hypothesis_profile']}). Every number below was computed in this run.", "",
             "## Theorems", "", _md_table(THEOREM_HEAD, _theorem_rows(doc)), ""]
    for t in doc["theorems"]["theorems"]:
        lines += [f"### {t['id']} {t['title']}", "", t["statement"], "",
                  "Hypotheses: " + "; ".join(f"**{h['name']}** {h['statement']}" for h in t["hypotheses"]), "",
                  "Proof steps:", ""]
        lines += [f"1. {s['establishes']} — *{s['method']}*" for s in t["proof"]["steps"]]
        lines += ["", f"Evidence: {t['evidence']['examples']} examples ({t['evidence']['hard_examples']} hard), "
                  f"{t['evidence']['failures']} failures; oracle: {t['evidence']['oracle']}.", ""]
        if t["evidence"].get("notes"):
            lines += [f"Measured alongside: `{t['evidence']['notes']}`", ""]
        lines += [f"- without **{n['hypothesis']}**: `{n['counterexample']}`" for n in t["necessity"]]
        if t["findings"]:
            lines += ["", "Corrections to the seed:"] + [f"- {f}" for f in t["findings"]]
        lines.append("")
    lines += ["## Renders and the ledger", ""]
    for s in doc["scenes"]:
        lines += [f"### {s['scene']}", "", _md_table(CENSUS_HEAD, _census_rows(s)), ""]
        lines += [f"![{k}]({v})" for k, v in s["figures"].items()]
        lines.append("")
    if doc.get("effects"):
        lines += ["## Effects", "", _md_table(EFFECTS_HEAD, _effects_rows(doc["effects"])), ""]
    acc = doc["accuracy"]
    for key, title in (("predicate", "Shadow Predicate: wrong answers"), ("hit_test", "Camera hit test: wrong answers")):
        head, rows = _accuracy_rows(acc, key)
        lines += [f"## What accuracy costs — {title}", "", _md_table(head, rows), ""]
    lines += ["### Renders against the exact oracle", "", _md_table(RENDER_HEAD, _render_rows(acc)), "",
              f"![accuracy]({acc['figure']})", "", "## Performance", ""]
    perf = doc["performance"]
    if perf["benchmarks"].get("ran"):
        lines += [_md_table(PERF_HEAD, _perf_rows(perf)), "", _targets(perf["benchmarks"]), ""]
    else:
        lines += [f"Benchmarks not run: {perf['benchmarks']['reason']}", ""]
    for m, v in perf["compile_and_memory"]["by_method"].items():
        lines.append(f"- {m}: " + ", ".join(f"{k} {_fmt(x)}" for k, x in v.items()))
    pit = doc["pitfalls"]
    lines += ["", "## Pitfalls, measured", "", _md_table(["claim (seed)", "measured here"],
                                                        [[r["claim"], r["measured"]] for r in pit["seed_vs_measured"]]),
              "", "Seed Cell 2 re-measured: " + ", ".join(f"{k} {_fmt(v)}" for k, v in pit["cell2"].items()), "",
              "## Environment", "", _md_table(["", ""], [[k, v] for k, v in env.items()]), ""]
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


def to_html(doc: dict) -> str:
    env = doc["environment"]
    parts = [f"<!doctype html><html lang=en><head><meta charset=utf-8><title>Chapter 3 report</title>"
             f"<style>{CSS}</style></head><body>",
             "<h1>Chapter 3, proved by testing</h1>",
             f"<p>Generated {_e(env['date'])} in {_e(env['seconds'])} s ({'quick' if env['quick'] else 'full'}; "
             f"Hypothesis profile {_e(env['hypothesis_profile'])}). Every number was computed in this run. "
             f"<span id=image-check>images not yet checked</span></p>",
             "<h2>Theorems</h2>", _html_table(THEOREM_HEAD, _theorem_rows(doc))]
    for t in doc["theorems"]["theorems"]:
        steps = "".join(f"<li>{_e(s['establishes'])} — <i>{_e(s['method'])}</i></li>" for s in t["proof"]["steps"])
        nec = "".join(f"<li>without <b>{_e(n['hypothesis'])}</b>: <code>{_e(n['counterexample'])}</code></li>"
                      for n in t["necessity"])
        finds = "".join(f"<li>{_e(f)}</li>" for f in t["findings"])
        parts.append(f"<h3>{_e(t['id'])} {_e(t['title'])}</h3><p>{_e(t['statement'])}</p><ol>{steps}</ol>"
                     f"<p>Evidence: {t['evidence']['examples']} examples ({t['evidence']['hard_examples']} hard), "
                     f"{t['evidence']['failures']} failures; oracle: {_e(t['evidence']['oracle'])}.</p>"
                     + (f"<p>Measured alongside: <code>{_e(t['evidence']['notes'])}</code></p>"
                        if t["evidence"].get("notes") else "") + f"<ul>{nec}</ul>"
                     + (f"<p>Corrections to the seed:</p><ul>{finds}</ul>" if finds else ""))
    parts.append("<h2>Renders and the ledger</h2>")
    for s in doc["scenes"]:
        imgs = "".join(f"<img src='{_e(v)}' alt='{_e(k)}'>" for k, v in s["figures"].items())
        parts.append(f"<h3>{_e(s['scene'])}</h3>{_html_table(CENSUS_HEAD, _census_rows(s))}<div class=grid>{imgs}</div>")
    if doc.get("effects"):
        parts += ["<h2>Effects</h2>", _html_table(EFFECTS_HEAD, _effects_rows(doc["effects"]))]
    acc = doc["accuracy"]
    for key, title in (("predicate", "Shadow Predicate: wrong answers"), ("hit_test", "Camera hit test: wrong answers")):
        head, rows = _accuracy_rows(acc, key)
        parts += [f"<h2>What accuracy costs — {_e(title)}</h2>", _html_table(head, rows)]
    parts += ["<h3>Renders against the exact oracle</h3>", _html_table(RENDER_HEAD, _render_rows(acc)),
              f"<img src='{_e(acc['figure'])}' alt='accuracy against time' style='max-width:720px'>",
              "<h2>Performance</h2>"]
    perf = doc["performance"]
    if perf["benchmarks"].get("ran"):
        parts += [_html_table(PERF_HEAD, _perf_rows(perf)), f"<p>{_e(_targets(perf['benchmarks']))}</p>"]
    else:
        parts.append(f"<p>Benchmarks not run: {_e(perf['benchmarks']['reason'])}</p>")
    mem = perf["compile_and_memory"]
    parts.append(_html_table(["render", "compile times, render time and peak memory (subprocess)"],
                             [[m, ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())]
                              for m, v in mem["by_method"].items()]))
    pit = doc["pitfalls"]
    parts += ["<h2>Pitfalls, measured</h2>",
              _html_table(["claim (seed)", "measured here"], [[r["claim"], r["measured"]] for r in pit["seed_vs_measured"]]),
              "<p>Seed Cell 2 re-measured:</p>", _html_table(["", ""], [[k, v] for k, v in pit["cell2"].items()]),
              "<h2>Environment</h2>", _html_table(["", ""], [[k, v] for k, v in env.items()]), CHECK, "</body></html>"]
    return "\n".join(parts)
