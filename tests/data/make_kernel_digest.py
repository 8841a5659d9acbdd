"""Write ``kernel_digest.json``: bit-exact digests of the analytic solver's finger records on a sub-grid.

Each cell of the sub-grid (phi1, phi2 on a 30-deg grid, k1/k2 0.1 and 10, every r/l of
problem.md section 5, xc on a 0.1 grid within reach) is pushed under both jam
rules and both link-1 policies, each finger's whole record digested (ending,
contacts, jumps, message and every path column, floats by their bits), and
the digests of a cell's pushes digested together. The
fixture pins what the kernel computes: tests/test_kernel_digest.py checks the
solver reproduces it bit for bit, so a change of any arithmetic shows (a
refactor that only moves code keeps it).

Run: ``python tests/data/make_kernel_digest.py`` (rewrites the JSON next to it) only where a change of
the results is intended, and say why in the commit.
"""

from __future__ import annotations

import hashlib
import json
import pathlib

import numpy as np

from compliant_grasp.analysis import solver
from compliant_grasp.models import Finger, FingerResult, JamRule, Link1Policy, Scenario, SweepGrid, xc_scan

GRID = SweepGrid(phi_step_deg=30.0, k_ratios=(0.1, 10.0), xc_step=0.1)
OUT = pathlib.Path(__file__).with_name("kernel_digest.json")


def _bits(values) -> str:
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64)).tobytes().hex()


def digest(f: FingerResult) -> str:
    """A sha256 over every field of a finger's record, floats by their bits."""
    p = f.path
    parts = [f.finger.value, f.ending.value, f.first_contact.value, f.status.value, f.message,
             _bits([f.first_contact_yc, f.travel, f.theta1, f.theta2]),
             "|".join(c.site.value + _bits([c.x, c.y, c.beta_rad]) for c in f.contacts),
             "|".join(e.landed.value + _bits([e.travel, e.th1_before, e.th2_before, e.th1_after, e.th2_after])
                      for e in f.snaps),
             ",".join(s.value for s in p.state),
             *(hashlib.sha256(bytes.fromhex(_bits(a))).hexdigest() for a in (p.y, p.th1, p.th2, p.px, p.py, p.fn, p.ft))]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def cells():
    """(design, r, scenario, xcs) of every cell of the sub-grid under each link-1 policy and jam rule."""
    for d in GRID.designs():
        for r in GRID.radii:
            for policy in Link1Policy:
                for rule in JamRule:
                    yield d, r, Scenario(mu=GRID.mu, link1_policy=policy, jam_rule=rule), xc_scan(d, r, GRID.xc_step)


def records():
    """[cell, number of xc values, digest over both fingers' records at every xc] for every cell."""
    out = []
    for d, r, s, xcs in cells():
        h = hashlib.sha256()
        for xc in xcs:
            h.update(digest(solver.push_right(d, r, float(xc), s, finger=Finger.RIGHT)).encode())
            h.update(digest(solver.push_right(d, r, -float(xc), s, finger=Finger.LEFT)).encode())
        cell = [d.phi1_deg, d.phi2_deg, d.k_ratio, r, s.link1_policy.value, s.jam_rule.value]
        out.append([cell, len(xcs), h.hexdigest()])
    return out


if __name__ == "__main__":
    rows = records()
    with OUT.open("w") as fh:
        fh.write('{"grid": "phi step 30 deg, k1/k2 0.1 and 10, r/l 0.1 0.5 0.9, xc step 0.1", "cells": [\n')
        fh.write(",\n".join(json.dumps(row, separators=(",", ":")) for row in rows))
        fh.write("\n]}\n")
    print(f"{len(rows)} cells, {2 * sum(n for _, n, _ in rows)} finger records -> {OUT}")
