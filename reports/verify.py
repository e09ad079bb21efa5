"""The theorem checks outside pytest: proofs, property checks and necessity searches as one document."""

from __future__ import annotations

import sys
import time

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

import theorems
from renderers import InvalidArgument
from renderers.machine.cache import cache_root
from theorems import profiles, proof


def verify_theorems(theorem_id: str | None, profile: str, *, progress: bool = True, slow: bool = False) -> dict:
    """Prove, check and search necessity for each theorem; the ``verify`` JSON document.

    ``slow`` also runs each theorem's slow measurements into its evidence notes (the full report does).
    """
    use_profile(profile)
    chosen = theorems.registry()
    if theorem_id is not None:
        try:
            chosen = (theorems.get(theorem_id),)
        except KeyError as exc:
            raise InvalidArgument(str(exc.args[0])) from None
    out = []
    for t in chosen:
        if progress:
            print(f"  verifying {t.id} {t.title} ...", file=sys.stderr, flush=True)
        out.append(verify_one(t, profile, slow=slow))
    return {"profile": profile, "theorems": out}


def verify_one(t: theorems.Theorem, profile: str, *, slow: bool = False) -> dict:
    """One theorem's entry of the ``verify`` document, with the seconds each part took (``seconds``)."""
    seconds: dict[str, float] = {}

    def timed(part: str, fn):
        t0 = time.perf_counter()
        value = fn()
        seconds[part] = round(time.perf_counter() - t0, 3)
        return value

    proof = timed("proof", t.prove)
    evidence = timed("property", lambda: t.check(profiles.EXAMPLES[profile]).as_dict())
    if slow and t.slow_measurements is not None:
        notes = timed("slow_measurements", t.slow_measurements)
        evidence["notes"] = {**(evidence.get("notes") or {}), **notes}
    necessity = timed("necessity", t.necessity)
    controls = timed("controls", lambda: [_control(c) for c in t.controls()])
    return {
        "id": t.id, "title": t.title, "statement": t.statement,
        "hypotheses": [{"name": h.name, "statement": h.statement} for h in t.hypotheses],
        "reference": t.reference,
        "proof": proof.as_dict(),
        "evidence": evidence,
        "controls": controls,
        "necessity": [n.as_dict() for n in necessity],
        "findings": list(t.findings),
        "seconds": seconds,
    }


def use_profile(profile: str) -> None:
    """Load ``profile`` (without an example database) in this process, as :func:`verify_theorems` does."""
    if profile not in profiles.EXAMPLES:
        raise InvalidArgument(f"unknown profile {profile!r}; choose one of {', '.join(profiles.EXAMPLES)}")
    profiles.register()
    # Hypothesis keeps a cache of source constants in its home folder, ./.hypothesis by default: move it into the
    # suite's own cache, so verify and the report write nothing where they run
    set_hypothesis_home_dir(cache_root() / "hypothesis")
    # ci derandomizes: the same commit gives the same numbers; no example database, so that verify and the
    # report write nothing (no .hypothesis folder) where they run
    settings.register_profile(f"{profile}-no-database", settings.get_profile(profile), database=None)
    settings.load_profile(f"{profile}-no-database")


#: a negative control's rejection message, as the report shows it
CONTROL_MESSAGE = 160


def _control(control: proof.Control) -> dict:
    """A negative control run: the step, the false statement, and whether (and why) the step rejected it."""
    try:
        message, rejected = proof.run_control(control), True
    except AssertionError as exc:
        message, rejected = str(exc), False
    if len(message) > CONTROL_MESSAGE:
        message = message[:CONTROL_MESSAGE - 3] + "..."
    return {"step": control.step.__name__, "statement": control.statement, "rejected": rejected, "message": message}


def verify_failed(doc: dict) -> list[str]:
    bad = []
    for t in doc["theorems"]:
        if t["proof"]["status"] != "proved":
            bad.append(f"{t['id']}: proof {t['proof']['status']} ({t['proof']['error']})")
        if t["evidence"]["failures"]:
            bad.append(f"{t['id']}: {t['evidence']['failures']} failing examples, first {t['evidence']['failure_example']}")
        for n in t["necessity"]:
            if n["counterexample"] is None:
                bad.append(f"{t['id']}: no counterexample without hypothesis {n['hypothesis']}")
        for c in t.get("controls", []):
            if not c["rejected"]:
                bad.append(f"{t['id']}: the proof step {c['step']} accepted a false statement: {c['statement']}")
    return bad


def format_verify(doc: dict) -> str:
    lines = [f"{'theorem':<8} {'proof':<7} {'controls':>8} {'examples':>9} {'hard':>6} {'failures':>9}  necessity   "
             "title", "-" * 105]
    for t in doc["theorems"]:
        nec = t["necessity"]
        found = sum(n["counterexample"] is not None for n in nec)
        ctl = t.get("controls", [])
        rejected = f"{sum(c['rejected'] for c in ctl)}/{len(ctl)}"
        ev = t["evidence"]
        lines.append(f"{t['id']:<8} {t['proof']['status']:<7} {rejected:>8} {ev['examples']:>9} "
                     f"{ev['hard_examples']:>6} {ev['failures']:>9}  {found}/{len(nec)} found   {t['title']}")
    n_find = sum(len(t["findings"]) for t in doc["theorems"])
    lines.append(f"profile {doc['profile']}; {n_find} corrections to the seed's statements (see --json 'findings')")
    return "\n".join(lines)
