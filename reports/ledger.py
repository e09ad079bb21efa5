"""The ledger as plain data: interior max, flips by boundary, arbitration, raw-assembly NaNs."""

from __future__ import annotations

from collections.abc import Sequence

from renderers import Scene, census, render


def census_ledger(scene: Scene, sizes: Sequence[int], pair: tuple[str, str], *, arbiter: str | None = "exact",
                  label: str = "scene") -> dict:
    """Render ``scene`` with both methods at each size and return the ledger as plain data."""
    rows = []
    for n in sizes:
        a = render(scene, n, method=pair[0])
        b = render(scene, n, method=pair[1])
        c = census(a, b, arbiter=arbiter)
        row = c.as_dict()
        if "symbolic" in pair:  # the pitfall, counted for real (seed Cell 7 hides it with nan_to_num)
            raw = render(scene, n, method="symbolic", assembly="raw")
            row["raw_assembly"] = dict(raw.stats)
        rows.append(row)
    return {"scene": label, "methods": list(pair), "rows": rows}


def format_ledger(ledger: dict) -> str:
    a, b = ledger["methods"]
    lines = [f"{ledger['scene']}: {a} (a) vs {b} (b)",
             f"  {'size':>6} {'interior max |dI|':>18} {'(eps)':>8} {'flips':>6}  arbitration a/b/neither/tie"
             "   flips by boundary"]
    for r in ledger["rows"]:
        arb = r["arbitration"]
        arb_s = "-" if arb is None else f"{arb['a_right']}/{arb['b_right']}/{arb['neither']}/{arb['tie']}"
        by = ", ".join(f"{k}: {v}" for k, v in r["flips_by_boundary"].items()) or "none"
        lines.append(f"  {r['size'][0]:>6} {r['interior_max']:>18.3e} {r['interior_max_eps']:>8.1f} "
                     f"{r['flips']:>6}  {arb_s:<28} {by}")
        if "raw_assembly" in r:
            raw = r["raw_assembly"]
            lines.append(f"  {'':>6} raw assembly: {raw['nan_pixels']} NaN pixels, {raw['nan_on_surface']} of them on a sphere")
        if r["interior_nan"]:
            lines.append(f"  {'':>6} NaN on {r['interior_nan']} interior pixels")
    return "\n".join(lines)
