"""A streamed sweep stores what its scans read, whatever order its trials finish in and wherever it was killed.

A stand-in engine finishes the trials it holds in a seeded random order (as
batch slots free up in any order); the stored rows must be the same for every
order, equal to each scan's values from the outside in to its first success,
and a sweep killed after a random number of trials and resumed (in another
order) must store exactly those rows too. The exit status of a sweep follows
the trial errors its store holds, run now or earlier.
"""

from __future__ import annotations

import os
import random
from dataclasses import replace

import pytest

from compliant_grasp.analysis.runs import STOP, Runner, run_sweep
from compliant_grasp.analysis.runs.sweep import cells
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import EngineScan, GraspObject, Outcome, Scenario, Status, SweepGrid, xc_scan

from fake_backend import fake_trial

GRID = SweepGrid(30.0, (0.1, 1.0), (0.5,), 2.0, 0.05)
SHIFT = 0.06  # the stand-in's edge moves with push speed, so a multi-fidelity scan's two speeds differ
QUIET = open(os.devnull, "w")


class Killed(Exception):
    """The stand-in's kill -9: nothing in flight or uncommitted survives it."""


def _trial(d, o, s):
    t = fake_trial(d, o, s, "engine", speed_shift=SHIFT)
    if d.phi2_deg == 0 and o.xc > 0.6:  # a deterministic trial error, as the engine's penetration check gives
        t = replace(t, right=replace(t.right, status=Status.ERROR, message="penetration beyond tolerance"))
    return t


def shuffled(seed: int, slots: int = 12, kill_after: int | None = None) -> Runner:
    """A streaming stand-in engine holding up to slots trials and finishing them in a seeded random order."""
    rng = random.Random(seed)

    def run(queue):
        held, n = [], 0
        while True:
            while len(held) < slots and (spec := queue.take()) is not None:
                held.append(spec)
            if not held:
                return
            spec = held.pop(rng.randrange(len(held)))
            n += 1
            if kill_after is not None and n > kill_after:
                raise Killed
            yield [_trial(*spec)]

    return Runner("engine", {"stand_in": True}, run, 4, STOP)


def _sweep(path, runner, plan=EngineScan()):
    with ResultStore(path) as store:
        return run_sweep(GRID, runner, store, stream=QUIET, commit_s=0.05, plan=plan)


def _keys(path) -> set[str]:
    with ResultStore(path, readonly=True) as store:
        return {t.key for t in store.trials()}


def _read_by_scans(path) -> set[str]:
    """The keys of each scan's values from the outside in to its first success under STOP."""
    out = set()
    with ResultStore(path, readonly=True) as store:
        for design, r in cells(GRID):
            for xc in xc_scan(design, r, GRID.xc_step):
                t = _trial(design, GraspObject(r, float(xc)), Scenario())
                out.add(store.key("engine", t.design, t.obj, t.scenario, {"stand_in": True}))
                if t.outcome_under(*STOP)[0] is Outcome.SUCCESS:
                    break
    return out


@pytest.mark.parametrize("plan", [EngineScan(), EngineScan("multi", fast_speed=0.4)], ids=["single", "multi"])
def test_the_stored_rows_do_not_depend_on_the_finishing_order(tmp_path, plan):
    stores = []
    for seed in range(4):
        _sweep(tmp_path / f"s{seed}.sqlite", shuffled(seed), plan)
        stores.append(_keys(tmp_path / f"s{seed}.sqlite"))
    assert all(keys == stores[0] for keys in stores[1:])
    if not plan.multi:
        assert stores[0] == _read_by_scans(tmp_path / "s0.sqlite")


@pytest.mark.parametrize("plan", [EngineScan(), EngineScan("multi", fast_speed=0.4)], ids=["single", "multi"])
def test_a_sweep_killed_five_times_resumes_to_the_clean_rows(tmp_path, plan):
    _sweep(tmp_path / "clean.sqlite", shuffled(99), plan)
    clean = _keys(tmp_path / "clean.sqlite")
    rng, counts = random.Random(27), []
    for kill in range(5):
        with pytest.raises(Killed):
            _sweep(tmp_path / "killed.sqlite", shuffled(kill, kill_after=rng.randint(5, 40)), plan)
        counts.append(len(_keys(tmp_path / "killed.sqlite")))
    assert counts[0] < len(clean), counts
    summary = _sweep(tmp_path / "killed.sqlite", shuffled(7), plan)
    assert _keys(tmp_path / "killed.sqlite") == clean
    assert summary.failed  # the stored trial errors, from earlier runs or this one


def test_the_exit_status_follows_the_stored_errors(tmp_path):
    first = _sweep(tmp_path / "s.sqlite", shuffled(1))
    again = _sweep(tmp_path / "s.sqlite", shuffled(2))
    assert first.errors > 0 and first.stored_errors == 0
    assert again.trials_run == 0 and again.errors == 0 and again.stored_errors == first.errors
    assert first.failed and again.failed
    assert "trial errors stored earlier" in again.line()
