"""The engine's multi-fidelity scans read from a store (problem.md section 7.8).

A multi-fidelity sweep stores each scan's fast trials (push speed
``EngineScan.fast_speed``) and its certified ones (the scenario's push speed)
as separate rows. :func:`merge_scan` replays the scan's plan
(:func:`models.replay`, the function the sweep ran) on them, so a scan holds
exactly the trials its plan is made of: from the outside in, down to and
including the first merged success, each value's certified trial where the
plan has one and its fast trial otherwise. Whatever else the store holds at
either speed (trials still in flight when a scan ended, a single-speed scan of
the same cell) is left out.
"""

from __future__ import annotations

from compliant_grasp.models import (
    ClosureReading, EngineScan, FingerDesign, FingersOption, replay, xc_scan,
)
from compliant_grasp.models.scan_plan import CERTIFIED, MISSING

from compliant_grasp.analysis.store import StoredTrial


def merge_scan(design: FingerDesign, r: float, xc_step: float, fast: dict[float, StoredTrial],
               certified: dict[float, StoredTrial], plan: EngineScan,
               stop: tuple[ClosureReading, FingersOption]) -> dict[float, StoredTrial]:
    """One cell's scan (xc [l], rounded to 1e-9 -> trial) as its plan makes it up, from both speeds' trials.

    A scan whose plan is not finished (a sweep still running or killed) holds the values its finished rounds
    decide, so that it reads as incomplete until its first success is certified.
    """
    xcs = [round(float(x), 9) for x in xc_scan(design, r, xc_step)]

    def lookup(trials: dict[float, StoredTrial]):
        def label(i: int):
            t = trials.get(xcs[i])
            return MISSING if t is None else t.trial().outcome_under(*stop)[0]
        return label

    state = replay(len(xcs), lookup(fast), lookup(certified), plan, design)
    return {xcs[i]: (certified if source == CERTIFIED else fast)[xcs[i]] for i, source in state.merged}
