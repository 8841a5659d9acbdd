"""Paths packed where they are computed (a worker, the engine's batch loop) make the rows the main process makes."""

import sqlite3

import numpy as np
import pytest

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.analysis.runs import STOP, analytic_runner, engine_runner, run_sweep
from compliant_grasp.analysis.runs.runners import _solve_chunk
from compliant_grasp.analysis.store import ResultStore, pack_path, slim_trial, unpack_path
from compliant_grasp.analysis.store.packing import PackedPath, _decimate, packed_columns
from compliant_grasp.models import (
    ContactState, EngineOptions, FingerDesign, FingerPath, GraspObject, Link1Policy, ParameterError, Scenario,
    SweepGrid,
)
from compliant_grasp.models.codes import state_code

SPECS = [(FingerDesign(p1, p2, k), GraspObject(r, xc), Scenario(link1_policy=policy))
         for p1, p2, k, r, xc in ((25, 45, 0.1, 0.9, 0.4), (10, 25, 1.0, 0.5, 0.2), (45, 45, 1.0, 0.1, 0.3),
                                  (30, 30, 10.0, 0.5, 0.6), (45, 10, 0.1, 0.9, 1.1))
         for policy in (Link1Policy.PUSH, Link1Policy.ACTUATE)]


def _rows(path):
    """Every row's content by key (ids and timestamps left out)."""
    with sqlite3.connect(path) as db:
        cur = db.execute("SELECT * FROM trials ORDER BY key")
        names = [d[0] for d in cur.description]
        return [tuple(v for n, v in zip(names, row) if n not in ("id", "created")) for row in cur]


def _stored(tmp_path, name, trials):
    with ResultStore(tmp_path / f"{name}.sqlite") as store:
        assert store.put(trials) == len(trials)
    return _rows(tmp_path / f"{name}.sqlite")


def test_a_workers_packed_analytic_rows_equal_the_main_process_rows_bit_for_bit(tmp_path):
    full = [t for group in solver.run_trials(SPECS) for t in group]
    from_worker = _solve_chunk(SPECS)  # what the analytic runner's worker process sends back
    assert any(len(t.right.path) > 12 for t in full)  # the worker's paths were decimated
    assert all(isinstance(f.path, PackedPath) for t in from_worker for f in (t.right, t.left) if len(f.path))
    assert _stored(tmp_path, "worker", from_worker) == _stored(tmp_path, "main", full)


def test_the_engine_batch_loops_packed_rows_equal_the_main_process_rows_bit_for_bit(tmp_path):
    engine = EngineOptions()
    full = [t for group in sim.run_trials(SPECS, engine) for t in group]
    packed = [t for group in sim.run_trials(SPECS, engine, path_pack=packed_columns) for t in group]
    assert all(len(t.right.path) <= 12 and len(t.left.path) <= 12 for t in packed)
    assert _stored(tmp_path, "batch_loop", packed) == _stored(tmp_path, "main", full)
    # and the outcomes, read from the packed trials, are the full trials' own
    assert [t.outcome_under(*STOP) for t in packed] == [t.outcome_under(*STOP) for t in full]


def test_a_packed_path_reads_back_as_stored_and_refuses_another_point_count():
    path = next(f.path for group in solver.run_trials(SPECS[:1]) for t in group for f in (t.right, t.left))
    slim = slim_trial(next(t for group in solver.run_trials(SPECS[:1]) for t in group), 12).right.path
    stored = unpack_path(pack_path(path, 12))
    for name in ("y", "th1", "th2", "px", "py", "fn", "ft"):
        assert np.array_equal(getattr(slim, name), getattr(stored, name), equal_nan=True)
    assert slim.state == stored.state and pack_path(slim, 12) == pack_path(path, 12)
    with pytest.raises(ValueError, match="packed for 12 path points"):
        pack_path(slim, 30)


def test_decimation_keeps_the_ends_and_every_state_change_with_its_predecessor():
    rng = np.random.default_rng(3)
    for n, max_points in ((40, 12), (300, 12), (300, 80), (7, 12)):
        codes = np.repeat(rng.integers(0, 4, size=n // 5 + 1), 5)[:n]
        kept = set(_decimate(codes, max_points).tolist())
        changes = {j for j in range(1, n) if codes[j] != codes[j - 1]}
        assert {0, n - 1} <= kept and changes | {j - 1 for j in changes} <= kept
        assert len(kept) <= max(max_points, len(changes | {j - 1 for j in changes} | {0, n - 1}))
        if n <= max_points:
            assert kept == set(range(n))


def test_a_decimated_path_answers_state_at_as_the_full_path():
    states = [ContactState.FREE] * 30 + [ContactState.LINK2_ROLL] * 50 + [ContactState.TWO_POINT] * 20
    n = len(states)
    y = np.linspace(0.0, 1.0, n)
    codes = np.array([state_code(s) for s in states])
    full = FingerPath(y, y, y, tuple(states), y, y, y, y)
    slim = packed_columns(y, y, y, codes, y, y, y, y, 12)
    for travel in np.linspace(-0.1, 1.1, 97):
        assert slim.state_at(travel) == full.state_at(travel)


def test_a_sweep_refuses_a_store_of_another_path_point_count(tmp_path):
    grid = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.25)
    with ResultStore(tmp_path / "s.sqlite", path_points=30) as store:
        for runner in (analytic_runner(1), engine_runner()):
            with pytest.raises(ParameterError, match="packs paths for 12 path points"):
                run_sweep(grid, runner, store)
        assert store.count() == 0


def test_a_trial_key_is_the_sha256_of_the_canonical_json_of_all_it_depends_on():
    import hashlib
    import json

    from compliant_grasp.analysis.store import trial_key
    from compliant_grasp.models import JamRule

    def reference(backend, design, obj, scenario, options, version):
        text = json.dumps({"backend": backend, "design": design.as_dict(), "object": obj.as_dict(),
                           "scenario": scenario.as_dict(), "options": json.dumps(options, sort_keys=True,
                                                                                  separators=(",", ":")) if options else "",
                           "version": version, "schema": 4}, sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    rng = np.random.default_rng(5)
    for _ in range(200):
        p1 = float(rng.choice([5.0, 25.0, 45.0]))
        design = FingerDesign(p1, float(rng.choice([5.0, 45.0 - p1 + 5.0])), float(rng.choice([0.1, 1.0, 10.0])))
        obj = GraspObject(float(rng.uniform(0.05, 2.0)), float(rng.uniform(0.0, 2.0)))
        scenario = Scenario(mu=float(rng.choice([0.2, 2.0])), push_speed=float(rng.choice([0.1, 0.4])),
                            link1_policy=list(Link1Policy)[rng.integers(2)], jam_rule=list(JamRule)[rng.integers(2)])
        options = None if rng.random() < 0.3 else {"timestep": float(rng.choice([0.0025, 0.005])), "name": "é\"x"}
        backend, version = str(rng.choice(["analytic", "engine"])), f"0.1.0+{rng.integers(1 << 40):x}"
        assert trial_key(backend, design, obj, scenario, options, version) == reference(
            backend, design, obj, scenario, options, version)


def test_a_packed_path_travels_as_its_blob_and_unpacks_only_when_read(tmp_path):
    import pickle

    sent = _solve_chunk(SPECS[:4])
    path = next(f.path for t in sent for f in (t.right, t.left) if len(f.path) > 2)
    assert len(pickle.dumps(path)) < len(path.blob) + 200 and "y" not in vars(path)
    received = pickle.loads(pickle.dumps(sent))
    assert _stored(tmp_path, "received", received) == _stored(tmp_path, "sent", sent)
    back = pickle.loads(pickle.dumps(path))
    assert len(back) == len(path) and "y" not in vars(back)
    assert np.array_equal(back.y, unpack_path(path.blob).y) and back.state == unpack_path(path.blob).state
