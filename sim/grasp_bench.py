"""The grasp test on a fixed sample: engine seconds per phase and per grasp, each grasp's verdict and
strength, and how many verdicts the test force, the threshold and the preload change
(problem.md section 8.6). Run: ``python -m compliant_grasp.sim.grasp_bench``.

Timings are wall seconds on this machine, all grasps of a phase in one batch; the ratio to the trial
pushes is measured in the same run.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from compliant_grasp.models import (
    TWO_POINT, EngineOptions, FingerDesign, GraspObject, GraspOptions, Scenario, verdict_of,
)

from . import grasp_phases as phases
from .api import run_trials
from .grasp import _grasps_of

# (phi1, phi2, k1/k2, r, xc): the paper's optimum across its workspace, the flattened finger of issue 31,
# and the paper's two named failure designs (problem.md section 6 item 5)
SAMPLE = ([(25, 45, 0.1, 0.9, x) for x in (0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.6, 0.7)]
          + [(30, 5, 0.1, 0.9, 0.96), (10, 25, 0.1, 0.9, 0.3), (10, 25, 0.1, 0.9, 0.4), (25, 40, 0.1, 0.9, 0.3),
             (25, 40, 0.1, 0.9, 0.4)])


def run(engine: EngineOptions | None = None, options: GraspOptions | None = None, out=sys.stdout) -> None:
    engine, options = engine or EngineOptions(), options or GraspOptions()
    specs = [(FingerDesign(a, b, k), GraspObject(r, x), Scenario()) for a, b, k, r, x in SAMPLE]
    t = time.perf_counter()
    trials = [tr for group in run_trials(specs, engine) for tr in group]
    t_push = time.perf_counter() - t
    order = {(s[0], s[1].xc): i for i, s in enumerate(specs)}
    trials.sort(key=lambda tr: order[(tr.design, tr.obj.xc)])
    items = [(tr, f, g) for tr in trials for f, g in _grasps_of(tr, engine)]
    grasps = [g for *_, g in items]
    cost = {}
    t = time.perf_counter()
    theta, cy, e_push = phases.push_to_stop(grasps, engine)
    cost["push to the stop"] = time.perf_counter() - t
    t = time.perf_counter()
    closed, sensed, adr, e_close = phases.close(grasps, theta, cy, engine, options)
    cost["close"] = time.perf_counter() - t
    dists = np.stack([np.where(sensed[:, adr[s]] > 0, sensed[:, adr[s] + 4], 0.0) for s in phases.SENSORS], axis=1)
    centres = np.stack([[g.xc for g in grasps], cy], axis=1)

    def rigid(o):
        a, _ = phases.rigid_hold(grasps, closed, dists, centres, engine, o, True)
        b, _ = phases.rigid_hold(grasps, closed, dists, centres, engine, o, False)
        return [verdict_of(x < o.hold_distance, y < o.hold_distance).value for x, y in zip(a, b)], a, b

    t = time.perf_counter()
    base, d_form, d_force = rigid(options)
    cost["rigid holds (mu = 0 and mu)"] = time.perf_counter() - t
    t = time.perf_counter()
    strength, _ = phases.compliant_hold(grasps, closed, centres, engine, options)
    cost["compliant hold"] = time.perf_counter() - t
    errors = [a or b for a, b in zip(e_push, e_close)]
    ok = [i for i, e in enumerate(errors) if not e]
    n, nd = len(grasps), options.directions
    total = sum(cost.values())
    print(f"{len(trials)} trials, {n} grasps ({n - len(ok)} engine errors); the trials' pushes: {t_push:.1f} s", file=out)
    for name, seconds in cost.items():
        print(f"  {name}: {seconds:.1f} s ({seconds / n:.2f} s per grasp)", file=out)
    print(f"  grasp test: {total:.1f} s, {total / n:.2f} s per grasp, {total / t_push:.1f} x the trials' pushes",
          file=out)
    for i, (tr, f, g) in enumerate(items):
        pushed = getattr(tr, f.value)
        label = f"  {g.design.phi1_deg:g}/{g.design.phi2_deg:g} k {g.design.k_ratio:g} xc {g.xc:<4g} {f.value:<5}"
        if errors[i]:
            print(f"{label} {pushed.ending.value}: error: {errors[i]}", file=out)
            continue
        found = int(sum(sensed[i, adr[s]] > 0 for s in phases.SENSORS))
        s = strength[i]
        print(f"{label} {pushed.outcome(TWO_POINT).value:<17} contacts {found}  rigid {base[i]:<5} "
              f"held mu=0 {int((d_form[i] < options.hold_distance).sum())}/{nd} "
              f"mu {int((d_force[i] < options.hold_distance).sum())}/{nd}  strength {float(np.min(s)):.2f} "
              f"({int(np.isinf(s).sum())}/{nd} held to max_force)", file=out)
    o = options
    for name, changed in (("test_force x 0.5", o.replace(test_force=o.test_force / 2)),
                          ("test_force x 2", o.replace(test_force=o.test_force * 2)),
                          ("hold_distance x 0.5", o.replace(hold_distance=o.hold_distance / 2)),
                          ("hold_distance x 2", o.replace(hold_distance=o.hold_distance * 2)),
                          ("residual_grip 0.05", o.replace(residual_grip=0.05)),
                          ("residual_grip 1", o.replace(residual_grip=1.0)),
                          ("force_preload 1", o.replace(force_preload=1.0)),
                          ("force_preload 0", o.replace(force_preload=0.0))):
        v, *_ = rigid(changed)
        flips = [i for i in ok if v[i] != base[i]]
        detail = ", ".join(f"{grasps[i].design.phi1_deg:g}/{grasps[i].design.phi2_deg:g} xc {grasps[i].xc:g} "
                           f"{base[i]}->{v[i]}" for i in flips)
        print(f"  {name}: {len(flips)}/{len(ok)} verdicts change" + (f" ({detail})" if flips else ""), file=out)


if __name__ == "__main__":
    run()
