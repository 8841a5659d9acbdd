"""Every capture of a design's xc scan grasped where it captured and pushed on (problem.md section 8.1): each
capture's verdict and strength under both rules, how many become form-closed when pushed on, and the engine
seconds per test of each rule, all tests of a rule in one batch. Run:
``python -m compliant_grasp.sim.grasp_pushon_bench [--designs 25/45,10/25,25/40] [--r 0.9] [--k-ratio 0.1]
[--xc-step 0.05]``.

Timings are wall seconds on this machine; only the ratios of one run compare.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from dataclasses import replace

from compliant_grasp.models import (
    TWO_POINT, EngineOptions, Finger, FingerDesign, FingersOption, GraspObject, GraspOptions, Scenario, xc_scan,
)

from .api import run_trials
from .grasp import grasp_trials
from .grasp_pushon import captured, push_on, push_on_grasp_trials


def _strength(g) -> str:
    return "-" if g.hold is None else ("inf" if math.isinf(g.hold.strength_min) else f"{g.hold.strength_min:.2f}")


def _verdict(g) -> str:
    return g.hold.verdict.value if g.hold is not None else f"error ({g.message[:60]})"


def run(designs, r: float, k_ratio: float, xc_step: float, engine: EngineOptions | None = None,
        options: GraspOptions | None = None, out=sys.stdout) -> dict:
    engine, options = engine or EngineOptions(), options or GraspOptions()
    specs = [(FingerDesign(a, b, k_ratio), GraspObject(r, float(x)), Scenario())
             for a, b in designs for x in xc_scan(FingerDesign(a, b, k_ratio), r, xc_step)]
    trials = [replace(t, reading=TWO_POINT, fingers=FingersOption.INDEPENDENT)
              for g in run_trials(specs, engine) for t in g]
    caught = sorted((t for t in trials if captured(t.right) or captured(t.left)),
                    key=lambda t: (t.design.phi1_deg, t.design.phi2_deg, -t.obj.xc))
    fingers = [(t, f.finger) for t in caught for f in (t.right, t.left) if captured(f)]
    t0 = time.perf_counter()
    at_capture = {(g.design, g.obj.xc, g.finger): g for g in grasp_trials(caught, engine, options)}
    t_end = time.perf_counter() - t0
    t0 = time.perf_counter()
    pushed = list(push_on_grasp_trials(caught, engine, options, captured_only=True))
    t_on = time.perf_counter() - t0
    t0 = time.perf_counter()
    push_on(fingers, engine)
    t_push_on = time.perf_counter() - t0
    changes = Counter()
    out.write(f"{len(trials)} pushes, {len(fingers)} captures (r/l {r:g}, k1/k2 {k_ratio:g}, xc step {xc_step:g})\n")
    out.write(f"{'design':>7} {'xc':>5} {'capture':>8} {'pushed on to':>17} {'travel':>7}  {'at capture':>16}"
              f"  {'pushed on':>16}\n")
    for t, pt in zip(caught, pushed):
        for g in pt.tests:
            c = at_capture[(t.design, t.obj.xc, g.finger)]
            p = pt.pushed[g.finger]
            changes[(_verdict(c), _verdict(g))] += 1
            out.write(f"{t.design.phi1_deg:>3g}/{t.design.phi2_deg:<3g} {t.obj.xc:>5.2f} {p.capture_travel:>8.3f} "
                      f"{p.result.ending.value:>17} {p.result.travel:>7.3f}  {_verdict(c):>6} {_strength(c):>9}"
                      f"  {_verdict(g):>6} {_strength(g):>9}\n")
        for f, p in pt.pushed.items():
            if f not in {g.finger for g in pt.tests}:
                changes[(_verdict(at_capture[(t.design, t.obj.xc, f)]), f"untested ({p.result.ending.value})")] += 1
    out.write("verdict at capture -> pushed on: " + ", ".join(f"{a} -> {b}: {n}" for (a, b), n in
                                                              sorted(changes.items())) + "\n")
    n, n_end = max(len(fingers), 1), max(len(at_capture), 1)
    out.write(f"engine wall s per test: grasped at the capture {t_end / n_end:.2f} ({len(at_capture)} tests), pushed on "
              f"{t_on / n:.2f} (one batch; of it the push on itself {t_push_on / n:.2f})\n")
    return {"captures": len(fingers), "changes": dict(changes), "s_at_capture": t_end / n_end, "s_pushed_on": t_on / n,
            "s_push_on_phase": t_push_on / n}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m compliant_grasp.sim.grasp_pushon_bench", description=__doc__)
    p.add_argument("--designs", default="25/45,10/25,25/40", help="phi1/phi2 [deg], comma-separated")
    p.add_argument("--r", type=float, default=0.9)
    p.add_argument("--k-ratio", type=float, default=0.1)
    p.add_argument("--xc-step", type=float, default=0.05)
    a = p.parse_args(argv)
    try:
        designs = [tuple(float(v) for v in d.split("/")) for d in a.designs.split(",")]
        assert all(len(d) == 2 for d in designs)
    except (ValueError, AssertionError):
        p.error(f"--designs {a.designs!r} is not valid; valid: phi1/phi2 pairs in deg, comma-separated")
    run(designs, a.r, a.k_ratio, a.xc_step)
    return 0


if __name__ == "__main__":
    sys.exit(main())
