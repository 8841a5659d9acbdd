"""Write ``engine_closes.json``: a few engine grasp tests of the named designs, for the analytic close's test.

Each entry is one engine grasp test as the grasp study stored it (the test's record, with the engine's closed
state and contacts), the trial's parameters, and both fingers' deflections where the engine's close started
(:func:`compliant_grasp.analysis.studies.close_compare.engine_start`). tests/test_close.py runs the analytic
close from those starts and compares it with the engine's closed state.

Run: ``python tests/data/make_engine_closes.py STORE`` (STORE: a copy of a grasp study's store.sqlite).
"""

from __future__ import annotations

import json
import pathlib
import sys

from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.grasp_table import GraspTable
from compliant_grasp.analysis.studies.close_compare import engine_start

OUT = pathlib.Path(__file__).with_name("engine_closes.json")
# (phi1, phi2, xc, finger under test): a capture with three contacts (force), wraps at the deflection limit
# (form; one with the other finger pushed beyond its own end), a tip at the deflection limit (none) and the
# fingers closing to their range ends with nothing touched (none)
PICK = [(25, 45, 0.4, "right"), (10, 25, 0.3, "right"), (25, 40, 0.1, "left"), (25, 45, 1.2, "right"),
        (25, 45, 2.0, "right")]


def main(store_path: str) -> None:
    store = ResultStore(store_path, readonly=True)
    out = []
    for row in GraspTable(store).rows("push_end"):
        d = row.design
        for test, data in zip(row.tests(), row.record["tests"]):
            key = (d.phi1_deg, d.phi2_deg, row.obj.xc, test.finger.value)
            if not any(abs(key[0] - a) + abs(key[1] - b) + abs(key[2] - x) < 1e-9 and key[3] == f
                       for a, b, x, f in PICK):
                continue
            starts, beyond = engine_start(row, test, store.get(row.trial_key))
            out.append({"design": d.as_dict(), "object": row.obj.as_dict(), "scenario": row.scenario.as_dict(),
                        "test": data, "starts": {f.value: list(th) for f, th in starts.items()},
                        "start_beyond": beyond})
    OUT.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    print(f"{len(out)} grasp tests -> {OUT}")


if __name__ == "__main__":
    main(sys.argv[1])
