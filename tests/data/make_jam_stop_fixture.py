"""Write ``jam_stop_fixture.json``: a seeded sample of trials solved under ``jam_rule=stop``.

The sample spans the full design grid (phi1, phi2 on the 5-deg grid, every
k1/k2 and r/l of problem.md section 5, xc on the 0.01 grid within reach, both link-1
policies): 240 trials drawn uniformly, then 60 drawn the same way among those
with a jammed finger, the pushes a jam rule can change. The fixture pins what
``jam_rule=stop`` gives: tests/test_jump.py checks the solver reproduces it.

Run: ``python tests/data/make_jam_stop_fixture.py`` (rewrites the JSON next to it).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np

from compliant_grasp.analysis import solver
from compliant_grasp.models import GraspObject, Scenario, SweepGrid, xc_scan

SEED = 20261215
N_UNIFORM = 240
N_JAMMED = 60
OUT = pathlib.Path(__file__).with_name("jam_stop_fixture.json")


def draw(rng, grid, designs):
    d = designs[rng.integers(len(designs))]
    r = grid.radii[rng.integers(len(grid.radii))]
    xcs = xc_scan(d, r, grid.xc_step)
    xc = float(xcs[rng.integers(len(xcs))])
    policy = ("push", "actuate")[rng.integers(2)]
    return d, r, xc, policy


def record(d, r, xc, policy, t):
    fingers = {}
    for f in (t.right, t.left):
        fingers[f.finger.value] = {"ending": f.ending.value, "message": f.message, "travel": f.travel,
                                   "theta1": f.theta1, "theta2": f.theta2}
    return {"phi1_deg": d.phi1_deg, "phi2_deg": d.phi2_deg, "k_ratio": d.k_ratio, "r": r, "xc": xc,
            "link1_policy": policy, "fingers": fingers}


def main():
    grid = SweepGrid()
    designs = grid.designs()
    rng = np.random.default_rng(SEED)
    rows = []
    jammed = 0
    while len(rows) < N_UNIFORM + N_JAMMED:
        d, r, xc, policy = draw(rng, grid, designs)
        t = solver.run_trial(d, GraspObject(r, xc), Scenario(link1_policy=policy, jam_rule="stop"))
        is_jam = any(f.ending.value == "jammed" for f in (t.right, t.left))
        if len(rows) >= N_UNIFORM and not is_jam:
            continue
        jammed += is_jam
        rows.append(record(d, r, xc, policy, t))
    lines = ",\n".join(json.dumps(row, separators=(",", ":")) for row in rows)
    OUT.write_text(f'{{"seed":{SEED},"jam_rule":"stop","trials":[\n{lines}\n]}}\n')
    print(f"{len(rows)} trials, {jammed} with a jammed finger -> {OUT}")


if __name__ == "__main__":
    main()
