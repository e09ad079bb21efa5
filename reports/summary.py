"""The report's first screen: the user's three questions answered with this run's numbers, and the verdicts.

* **A1** what accuracy costs in time: the shadow tests' wrong answers on the
  hard families beside their cost, and the renderers like for like;
* **A2** whether hard cases stay numerically stable: the certified test on the
  hard families and scenes, the ledger's flips and the theorems' hard examples;
* **A3** whether only the effects a scene calls for are simulated: what the
  analysis culled, the work that removed and whether the frame stayed the same.

Each answer is a few sentences built from the sections of the same document,
and names the section (``section``, an anchor of report.md and index.html)
that holds its evidence.  A sentence states a conclusion only when the numbers
behind it support one: a timing comparison is the benchmark's own phrase,
which says "within noise" when its interval straddles 1.
"""

from __future__ import annotations

from typing import Any

#: the anchors of the report's sections, shared by report.md and index.html
ANCHORS = {"theorems": "theorems", "scenes": "renders", "effects": "effects", "accuracy": "accuracy",
           "renders": "renders-like-for-like", "performance": "performance"}

CERTIFIED = "float64 certified"


def _hard(acc: dict) -> dict[str, dict[str, int]]:
    """Per float64 shadow test: wrong answers and cases over every hard family (all but the generic one)."""
    out: dict[str, dict[str, int]] = {}
    for row in acc["predicate"]:
        if row["family"] == "generic" or not row["method"].startswith("float64"):
            continue
        m = out.setdefault(row["method"].removeprefix("float64 "), {"wrong": 0, "n": 0})
        m["wrong"] += row["wrong"]
        m["n"] += row["n"]
    return out


def _generic_seconds(acc: dict, method: str) -> float | None:
    return next((r["seconds_per_million"] for r in acc["predicate"]
                 if r["family"] == "generic" and r["method"] == method), None)


def _renders(acc: dict, backend: str, test: str) -> list[dict]:
    return [r for r in acc["renders"] if r["backend"] == backend and r["shadow"] == test]


def _s_per_mpx(rows: list[dict]) -> str:
    return ", ".join(f"{r['seconds_per_megapixel']:.3g} s/Mpx on {r['scene']}" for r in rows)


def a1(doc: dict) -> dict[str, Any]:
    acc, perf = doc["accuracy"], doc["performance"] or {}
    hard = _hard(acc)
    cert = hard.get("certified", {"wrong": 0, "n": 0})
    others = ", ".join(f"{name} {v['wrong']}" for name, v in hard.items() if name != "certified")
    t_cert, t_naive = _generic_seconds(acc, CERTIFIED), _generic_seconds(acc, "float64 naive")
    t_exact = _generic_seconds(acc, "exact rationals")
    lines = [f"The certified shadow test was wrong on {cert['wrong']} of {cert['n']:,} hard cases; "
             f"the other float64 tests on the same cases: {others}."]
    if t_cert and t_naive and t_exact:
        lines.append(f"Per million tests (generic family): certified {t_cert:.3g} s, naive {t_naive:.3g} s, "
                     f"exact rationals {t_exact:.3g} s ({t_exact / t_cert:,.0f}x certified).")
    claim = (perf.get("claims") or {}).get("certified_over_naive") or {}
    if claim.get("ratio") is not None:
        lines.append(f"Benchmarked on 10^6 cases, certified against naive: {claim['sentence']}.")
    else:
        lines.append("The benchmark of certified against naive did not run: "
                     + ((perf.get("benchmarks") or {}).get("reason") or "see the performance section") + ".")
    fused = _renders(acc, "symbolic, fused kernel", "certified")
    numeric = _renders(acc, "numeric", "roots")
    if fused and numeric:
        lines.append(f"Whole frames, certified on the fused kernel: {_s_per_mpx(fused)}; the chapter's numeric "
                     f"baseline (roots): {_s_per_mpx(numeric)}.")
    return {"question": "What does accuracy cost in time?", "answer": lines, "section": ANCHORS["accuracy"],
            "numbers": {"certified_wrong": cert["wrong"], "hard_cases": cert["n"],
                        "wrong_by_test": {k: v["wrong"] for k, v in hard.items()},
                        "seconds_per_million": {"certified": t_cert, "naive": t_naive, "exact": t_exact},
                        "certified_over_naive": {k: claim.get(k) for k in ("ratio", "low", "high")}}}


def a2(doc: dict) -> dict[str, Any]:
    acc = doc["accuracy"]
    families = sorted({r["family"] for r in acc["predicate"] if r["family"] != "generic"})
    cert_rows = [r for r in acc["predicate"] if r["method"] == CERTIFIED and r["family"] != "generic"]
    wrong = sum(r["wrong"] for r in cert_rows)
    fallbacks = sum(r.get("exact_fallbacks") or 0 for r in cert_rows)
    renders = [r for r in acc["renders"] if r["shadow"] == "certified"]
    render_wrong = sum(r["wrong_chambers"] for r in renders)
    fooled = sorted({f"{r['backend']} [{r['shadow']}]" for r in acc["renders"]
                     if r["shadow"] != "certified" and r["wrong_chambers"]})
    ledger = [(s["scene"], s["census"][-1]) for s in doc["scenes"]]
    flips = sum(c["flips"] for _, c in ledger)
    symbolic_right = sum((c["arbitration"] or {}).get("b_right", 0) for _, c in ledger)
    worst = max(ledger, key=lambda sc: sc[1]["interior_max_eps"])
    th = doc["theorems"]["theorems"]
    hard_examples = sum(t["evidence"]["hard_examples"] for t in th)
    failures = len(doc["theorems"]["failures"])
    stable = wrong == 0 and render_wrong == 0 and failures == 0
    lines = [("Yes, in this run: " if stable else "No: ")
             + f"the certified test was wrong on {wrong} cases of the {len(families)} hard families "
             f"({', '.join(families)}), deciding {fallbacks} of them in exact arithmetic; "
             f"certified renders of {len({r['scene'] for r in renders})} scenes on every backend had "
             f"{render_wrong} wrong chambers against the exact oracle"
             + (f" (fooled here: {', '.join(fooled)})." if fooled else ".")]
    arbitrated = (f"{symbolic_right} of them decided for symbolic by the exact oracle" if flips
                  else "none to arbitrate")
    lines.append(f"The ledger (numeric against symbolic, largest size): {flips} flips over {len(ledger)} scenes, "
                 f"{arbitrated}; the largest interior difference is {worst[1]['interior_max_eps']:.0f} eps "
                 f"({worst[0]}).")
    lines.append(f"The theorems' property checks ran {hard_examples:,} hard examples with {failures} failures.")
    return {"question": "Do hard cases stay numerically stable?", "answer": lines, "section": ANCHORS["accuracy"],
            "numbers": {"certified_wrong": wrong, "exact_fallbacks": fallbacks, "render_wrong_chambers": render_wrong,
                        "flips": flips, "hard_examples": hard_examples, "failures": failures, "stable": stable}}


def a3(doc: dict) -> dict[str, Any]:
    lines, rows = [], []
    for s in doc["effects"] or []:
        w = s["work"]
        kinds = sorted({r["kind"] for r in s["culled"]})
        saved = {k: 1 - w[k]["culled"] / w[k]["full"] if w[k]["full"] else 0.0
                 for k in ("surface_tests", "shadow_tests")}
        rows.append({"scene": s["scene"], "simulated": len(s["simulated"]), "culled": len(s["culled"]),
                     "shadow_tests_saved": saved["shadow_tests"], "hit_tests_saved": saved["surface_tests"],
                     "identical": w["identical"]})
        lines.append(f"{s['scene']}: {len(s['simulated'])} effects simulated, {len(s['culled'])} culled"
                     + (f" ({', '.join(kinds)})" if kinds else "")
                     + f"; at {w['size']}^2 the cull removed {saved['shadow_tests']:.0%} of the shadow tests and "
                     f"{saved['surface_tests']:.0%} of the hit tests, and the frame is "
                     + ("the same bit for bit." if w["identical"] else "NOT the same as the full form's."))
    claims = (doc["performance"] or {}).get("claims") or {}
    for backend in ("fused", "numpy"):
        c = claims.get(f"culling_{backend}") or {}
        if c.get("culling"):
            lines.append(f"Timed on the chapter scene, {c['culling']}; {c['one_light']}.")
    return {"question": "Are only the effects a scene calls for simulated?", "answer": lines,
            "section": ANCHORS["effects"], "numbers": {"scenes": rows}}


def verdicts(doc: dict) -> list[dict]:
    return [{"id": t["id"], "title": t["title"], "proof": t["proof"]["status"],
             "examples": t["evidence"]["examples"], "hard_examples": t["evidence"]["hard_examples"],
             "failures": t["evidence"]["failures"],
             "verdict": "proved and held" if t["proof"]["status"] == "proved" and not t["evidence"]["failures"]
             else "FAILED"} for t in doc["theorems"]["theorems"]]


def summary(doc: dict) -> dict:
    th = verdicts(doc)
    held = sum(v["verdict"] == "proved and held" for v in th)
    return {"A1": a1(doc), "A2": a2(doc), "A3": a3(doc), "theorems": th,
            "verdict": f"{held} of {len(th)} theorems proved and held on {sum(v['examples'] for v in th):,} examples",
            "section": ANCHORS["theorems"]}


def markdown(s: dict) -> list[str]:
    lines = ["## Summary", ""]
    for key in ("A1", "A2", "A3"):
        a = s[key]
        lines += [f"**{key}. {a['question']}** ([evidence](#{a['section']}))", ""]
        lines += [f"- {x}" for x in a["answer"]] + [""]
    lines += [f"**Theorems:** {s['verdict']} ([all](#{s['section']})): "
              + "; ".join(f"[{v['id']}](#theorem-{v['id'].replace('.', '-')}) {v['verdict']}" for v in s["theorems"])
              + ".", ""]
    return lines


def html(s: dict, escape) -> str:
    parts = ["<h2 id=summary>Summary</h2>"]
    for key in ("A1", "A2", "A3"):
        a = s[key]
        items = "".join(f"<li>{escape(x)}</li>" for x in a["answer"])
        parts.append(f"<p><b>{key}. {escape(a['question'])}</b> (<a href='#{a['section']}'>evidence</a>)</p>"
                     f"<ul>{items}</ul>")
    links = "; ".join(f"<a href='#theorem-{v['id'].replace('.', '-')}'>{escape(v['id'])}</a> {escape(v['verdict'])}"
                      for v in s["theorems"])
    parts.append(f"<p><b>Theorems:</b> {escape(s['verdict'])} (<a href='#{s['section']}'>all</a>): {links}.</p>")
    return "".join(parts)
