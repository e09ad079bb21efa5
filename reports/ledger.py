"""The ledger as plain data: interior max, flips by boundary, arbitration, raw-assembly NaNs."""

from __future__ import annotations

from collections.abc import Sequence

from renderers import Scene, census, render


def census_ledger(scene: Scene, sizes: Sequence[int], pair: tuple[str, str], *, arbiter: str | None = "exact",
                  label: str = "scene", threads: int | None = None) -> dict:
    """Render ``scene`` with both methods at each size and return the ledger as plain data (``threads``: the fused
    kernel's, for a symbolic method)."""
    def frame(method: str, n: int):
        return render(scene, n, method=method, **({"threads": threads} if threads is not None and
                                                  method == "symbolic" else {}))

    rows = []
    for n in sizes:
        a = frame(pair[0], n)
        b = frame(pair[1], n)
        c = census(a, b, arbiter=arbiter)
        row = c.as_dict()
        if "symbolic" in pair:  # the pitfall, counted for real (seed Cell 7 hides it with nan_to_num)
            raw = render(scene, n, method="symbolic", assembly="raw", cull=False)  # the seed: every chamber everywhere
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


def markdown(ledgers: Sequence[dict], command: str, when: str) -> str:
    """``docs/census.md``: the ledgers as one table and the findings they support, every number from this run."""
    lines = ["# The census on the chapter scene and the hard scenes", "",
             f"Generated on {when} by the command below; do not edit by hand, run it again:", "",
             "```sh", command, "```", "",
             "Each row renders the scene with both methods (the first named is *a*), compares the chambers pixel by "
             "pixel and arbitrates every flip with the exact oracle. `symrender report` recomputes the same ledger in "
             "every run.", "",
             "| scene | size | interior max \\|ΔI\\| | in ε | flips | a/b/neither/tie | raw NaN pixels (on a sphere) |",
             "|---|---|---|---|---|---|---|"]
    rows = [(ledger["scene"], r) for ledger in ledgers for r in ledger["rows"]]
    for scene, r in rows:
        arb = r["arbitration"]
        arb_s = "-" if arb is None else f"{arb['a_right']}/{arb['b_right']}/{arb['neither']}/{arb['tie']}"
        raw = r.get("raw_assembly")
        raw_s = f"{raw['nan_pixels']} ({raw['nan_on_surface']})" if raw else "-"
        lines.append(f"| {scene} | {r['size'][0]} | {r['interior_max']:.3e} | {r['interior_max_eps']:.0f} | "
                     f"{r['flips']} | {arb_s} | {raw_s} |")
    lines += ["", "## What it shows", ""]
    flips = sum(r["flips"] for _, r in rows)
    if flips == 0:
        lines.append("* **No flips** on any of these scenes at any size: a flip needs a pixel centre within a few "
                     "ulps of a boundary curve, and both renderers share the pixel centres "
                     "(`renderers/scene/camera.py`). The seed's \"a few dozen flips\" is not reproduced here; flips do "
                     "occur, and are arbitrated, on the property tests' scenes built so that a boundary passes "
                     "through a pixel centre (`theorems.inputs.scenes.silhouette_pixel_scenes`, "
                     "`shadow_pixel_scenes`).")
    else:
        arb = [r["arbitration"] for _, r in rows if r["arbitration"]]
        lines.append(f"* **{flips} flips** in all; the exact oracle found a right {sum(a['a_right'] for a in arb)} "
                     f"times, b right {sum(a['b_right'] for a in arb)} times, neither "
                     f"{sum(a['neither'] for a in arb)} and an exact tie {sum(a['tie'] for a in arb)} times.")
    lo = min(r["interior_max"] for _, r in rows)
    hi = max(r["interior_max"] for _, r in rows)
    multi = [ledger["rows"] for ledger in ledgers if len(ledger["rows"]) > 1]
    grows = sum(rs[-1]["interior_max"] > rs[0]["interior_max"] for rs in multi)
    trend = (f" From the smallest size to the largest it grows on {grows} of {len(multi)} scenes: finer grids put "
             "pixel centres closer to a silhouette, where Δ is small and √Δ amplifies its rounding."
             if multi else "")
    lines.append(f"* **The interior max is {lo:.1e} to {hi:.1e}**, not the seed's ~1e-15.{trend} The tests hold "
                 "each pixel to its rounding radius (`renderers/effects/rounding.py`), not to a flat constant.")
    raws = [(scene, r) for scene, r in rows if r.get("raw_assembly")]
    if raws:
        scene, r = max(raws, key=lambda sr: sr[1]["raw_assembly"]["nan_on_surface"])
        raw = r["raw_assembly"]
        lines.append(f"* **Raw assembly poisons across chambers**, counted before any clipping with every chamber "
                     f"evaluated at every pixel as the seed does (`cull=False`): on {scene} at {r['size'][0]}² "
                     f"{raw['nan_pixels']:,} NaN pixels, {raw['nan_on_surface']:,} of them on a sphere. The seed's "
                     "Cell 7 counts after `nan_to_num` and reports 0. With culling on, a tile evaluates only the "
                     "surfaces that can reach it, so fewer pixels meet another chamber's NaN.")
    return "\n".join(lines) + "\n"
