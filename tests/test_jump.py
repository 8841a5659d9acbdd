"""The analytic jump (problem.md section 2, item 4, ``jam_rule``): stop reproduces the earlier push; snap jumps."""

import json
import pathlib
import sqlite3

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from compliant_grasp.analysis.solver import kernel
from compliant_grasp.analysis.solver import trials as solver
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import (
    TWO_POINT, ContactState, FingerDesign, GraspObject, Outcome, Scenario, SweepGrid, xc_scan,
)

FIXTURE = pathlib.Path(__file__).parent / "data" / "jam_stop_fixture.json"


def _fixture_trials():
    return json.loads(FIXTURE.read_text())["trials"]


# The one named change of the stop rule since the fixture was recorded (problem.md section 2.5): an object that
# reaches the face touching only link 1 lying on it (phi1 = 0) is no_contact, no longer deflection_limit.
FACE_ONLY_BEFORE = "the object touches the finger only at the robot face"
FACE_ONLY_NOW = solver.MESSAGES[kernel.MSG_FACE_AT_CONTACT]


def _expected(want: dict) -> dict:
    """The fixture's record of a finger, with the named phi1 = 0 change applied."""
    if want["message"].startswith(FACE_ONLY_BEFORE):
        return {**want, "ending": "no_contact", "message": FACE_ONLY_NOW}
    return want


def test_stop_reproduces_the_fixture_exactly():
    """Every sampled trial's fingers end as recorded before the jump existed (floats to 1e-12)."""
    for row in _fixture_trials():
        d = FingerDesign(row["phi1_deg"], row["phi2_deg"], row["k_ratio"])
        t = solver.run_trial(d, GraspObject(row["r"], row["xc"]),
                             Scenario(link1_policy=row["link1_policy"], jam_rule="stop"))
        for f in (t.right, t.left):
            want = _expected(row["fingers"][f.finger.value])
            where = f"{row} {f.finger.value}"
            assert f.ending.value == want["ending"], where
            assert f.message == want["message"], where
            assert f.snaps == (), where
            for name in ("travel", "theta1", "theta2"):
                assert getattr(f, name) == pytest.approx(want[name], rel=0.0, abs=1e-12), f"{where} {name}"


def test_snap_changes_only_the_pushes_that_stop_jams():
    """Away from a loss of equilibrium the two rules are the same push; where stop jams, snap jumps on."""
    for row in _fixture_trials():
        d = FingerDesign(row["phi1_deg"], row["phi2_deg"], row["k_ratio"])
        t = solver.run_trial(d, GraspObject(row["r"], row["xc"]), Scenario(link1_policy=row["link1_policy"]))
        for f in (t.right, t.left):
            want = _expected(row["fingers"][f.finger.value])
            where = f"{row} {f.finger.value}"
            if want["ending"] != "jammed":
                assert f.snaps == () and f.ending.value == want["ending"] and f.message == want["message"], where
                assert (f.travel, f.theta1, f.theta2) == pytest.approx(
                    (want["travel"], want["theta1"], want["theta2"]), rel=0.0, abs=1e-12), where
            else:
                # snap never ends where stop's loss of equilibrium ended it
                assert f.message.split(" (degenerate")[0] not in (
                    solver.MESSAGES[kernel.MSG_REVERSAL], solver.MESSAGES[kernel.MSG_CHATTER]), where


def _before_step(f, e):
    """The index of the path step a snap starts from (its travel and configuration before)."""
    hits = np.flatnonzero((f.path.y == e.travel) & (f.path.th1 == e.th1_before) & (f.path.th2 == e.th2_before))
    assert len(hits) >= 1, e
    return int(hits[-1])


def _frozen(d, r, xc, cy, mu=2.0):
    """The kernel's parameter array for design d, object (r, xc), with the centre frozen at height cy [l]."""
    p = kernel.params(d.phi1, d.phi2, d.k_ratio, r, xc, mu)
    p[kernel.P_CY] = cy
    return p


def _flow(d, r, xc, f, e, mu=2.0):
    """Re-run snap e of push f with a trace: (code, out, trace (n, 3): th1, th2, mode; centre height [l])."""
    i = _before_step(f, e)
    seg = 1 if f.path.state[i] is ContactState.LINK1_SLIDE else 2
    cy = f.first_contact_yc - e.travel
    trace = np.zeros((200000, 3))
    out = np.zeros(kernel.NJ)
    code = kernel.flow(_frozen(d, r, xc, cy, mu), e.th1_before, e.th2_before, seg, trace, out)
    n = int(out[kernel.J_NTRACE])
    assert n < trace.shape[0]
    return code, out, trace[:n], cy


def _energy(d, th1, th2):
    """Spring energy per unit k2."""
    return 0.5 * (d.k_ratio * th1 ** 2 + th2 ** 2)


# pushes that snap (phi1, phi2 [deg], k1/k2, r, xc [l]): the three examples, two with a free
# flight inside the jump, one that snaps three times
SNAPPING = [(50, 20, 0.1, 0.9, 0.55), (30, 60, 0.1, 0.5, 0.6), (25, 40, 0.1, 0.9, 1.06),
            (30, 60, 0.1, 0.1, 0.82), (45, 45, 0.1, 0.1, 0.65), (45, 15, 10.0, 0.1, 0.96)]


def test_the_50_20_push_snaps_where_stop_jams_and_goes_on():
    d, r, xc = FingerDesign(50, 20, 0.1), 0.9, 0.55
    stop = solver.push_right(d, r, xc, Scenario(jam_rule="stop"))
    assert stop.ending.value == "jammed" and stop.message == solver.MESSAGES[kernel.MSG_REVERSAL]
    assert stop.travel == pytest.approx(0.3326, abs=1e-4)
    f = solver.push_right(d, r, xc, Scenario())
    assert len(f.snaps) >= 1
    e = f.snaps[0]
    # the same path up to the loss of equilibrium, then the jump at that one travel
    assert e.travel == pytest.approx(stop.travel, abs=1e-12)
    assert (e.th1_before, e.th2_before) == pytest.approx((stop.theta1, stop.theta2), abs=1e-12)
    i = _before_step(f, e)
    assert f.path.y[i + 1] == e.travel and (f.path.th1[i + 1], f.path.th2[i + 1]) == (e.th1_after, e.th2_after)
    # the rest is solved in the tip's sticking state, on the cone's boundary; the push drives the force out
    # of the cone, so the very next row, at the same travel, slides: that is the state the push goes on in
    assert f.path.state[i + 1] is ContactState.TIP_STICK
    assert abs(f.path.ft[i + 1]) / (2.0 * f.path.fn[i + 1]) == pytest.approx(1.0, abs=1e-6)
    assert f.path.y[i + 2] == e.travel and f.path.state[i + 2] is ContactState.TIP_SLIDE
    assert e.landed is ContactState.TIP_SLIDE
    assert f.path.y[i + 3] > e.travel and f.path.state[i + 3] is ContactState.TIP_SLIDE
    # the jump releases spring energy, and the push then advances well past it to a real ending
    assert _energy(d, e.th1_after, e.th2_after) < _energy(d, e.th1_before, e.th2_before)
    assert f.ending.value != "jammed" and f.travel > e.travel + 0.1, (f.ending, f.message, f.travel)
    assert f.outcome(TWO_POINT) in set(Outcome)


@pytest.mark.parametrize("case", SNAPPING)
def test_a_jump_never_enters_the_object_and_lands_where_the_path_goes_on(case):
    d, r, xc = FingerDesign(*case[:3]), case[3], case[4]
    f = solver.push_right(d, r, xc, Scenario())
    assert f.snaps, case
    for e in f.snaps:
        code, out, trace, cy = _flow(d, r, xc, f, e)
        assert code != kernel.JUMP_BLOCKED and len(trace) > 1
        # every configuration of the flow stays out of the object (a just-lifted segment may graze
        # it by the flow's LIFT_GAP, 1e-9 l); the base and every link point are checked via both segments
        for th1, th2, _ in trace:
            for seg in (1, 2):
                g, _ = kernel.gap(seg, th1, th2, _frozen(d, r, xc, cy))
                assert g >= -1e-9, (case, e, seg, g)
        # the spring energy never rises along the flow (it dissipates in the joint damping and friction)
        energy = _energy(d, trace[:, 0], trace[:, 1])
        assert np.all(np.diff(energy) <= 1e-12), case
        # where the flow came to rest is where the recorded path goes on
        if e.landed is not ContactState.FREE:
            assert (out[kernel.J_TH1], out[kernel.J_TH2]) == pytest.approx((e.th1_after, e.th2_after), abs=1e-6)


@pytest.mark.parametrize("case", SNAPPING)
def test_a_jump_lands_in_the_state_of_the_first_step_beyond_it(case):
    """landed is the state the push goes on in: the state of the last path row at the jump's travel, the one
    the first step beyond it is taken in; a rest in contact lies inside the friction cone (it sticks) or on its
    boundary, within the kernel's 2e-6 of friction use."""
    d, r, xc = FingerDesign(*case[:3]), case[3], case[4]
    f = solver.push_right(d, r, xc, Scenario())
    p = f.path
    for k, e in enumerate(f.snaps):
        if e.landed in (ContactState.FREE, ContactState.TWO_POINT):
            continue
        if k + 1 < len(f.snaps) and f.snaps[k + 1].travel == e.travel:
            continue  # it jumps again at once
        at = np.flatnonzero(p.y == e.travel)
        last = int(at[-1])
        assert p.state[last] is e.landed, (case, e)
        assert last + 1 == len(p) or p.state[last + 1] is e.landed, (case, e)
        landing = [i for i in at if (p.th1[i], p.th2[i]) == (e.th1_after, e.th2_after)]
        use = abs(p.ft[landing[0]]) / (2.0 * p.fn[landing[0]])
        assert use <= 1.0 + 2e-6, (case, e)
        if use < 1.0 - 1e-6:  # at rest inside the cone: the contact sticks
            assert e.landed in (ContactState.TIP_STICK, ContactState.LINK2_ROLL, ContactState.LINK1_SLIDE), (case, e)


def _free_runs(trace):
    """Index ranges [i, j) of the flow's free flights (mode MODE_FREE), each with the point it left from."""
    free = trace[:, 2] == kernel.MODE_FREE
    runs, i = [], 0
    while i < len(trace):
        if free[i]:
            j = i
            while j < len(trace) and free[j]:
                j += 1
            runs.append((max(i - 1, 0), j))
            i = j
        else:
            i += 1
    return runs


@pytest.mark.parametrize("case", [(30, 60, 0.1, 0.1, 0.82), (45, 45, 0.1, 0.1, 0.65)])
def test_a_free_flight_is_the_damped_springs_straight_line_to_the_first_touch(case):
    """C thdot = -K th with C = tau K: th(t) = th0 exp(-t / tau), so th2 / th1 stays constant.

    The flight is integrated here on its own (RK45, an arbitrary tau), and its first touch of the
    object, found by an event on the gap, must be where the flow's flight ends.
    """
    d, r, xc = FingerDesign(*case[:3]), case[3], case[4]
    f = solver.push_right(d, r, xc, Scenario())
    flights = 0
    for e in f.snaps:
        _, _, trace, cy = _flow(d, r, xc, f, e)
        for i, j in _free_runs(trace):
            th0 = trace[i, :2]
            pts = trace[i:j, :2]
            cross = pts[:, 0] * th0[1] - pts[:, 1] * th0[0]
            np.testing.assert_allclose(cross, 0.0, atol=1e-12 * float(th0 @ th0))
            if j >= len(trace):
                continue
            touch = trace[j, :2]
            seg = int(trace[j, 2])
            tau, k = 0.37, np.array([d.k_ratio, 1.0])

            def rhs(_, th):
                return -(k * th) / (tau * k)

            def gap(_, th):
                return kernel.gap(seg, th[0], th[1], _frozen(d, r, xc, cy))[0]

            gap.terminal, gap.direction = True, -1
            # start a little along the flight, once the segment that lifted off has cleared the object
            start = pts[min(3, len(pts) - 1)]
            sol = solve_ivp(rhs, (0.0, 50.0), start, events=gap, rtol=1e-11, atol=1e-13)
            assert sol.t_events[0].size == 1, case
            np.testing.assert_allclose(sol.y_events[0][0], touch, atol=1e-7)
            flights += 1
    assert flights >= 1, case


def test_a_push_can_snap_several_times():
    d, r, xc = FingerDesign(45, 15, 10.0), 0.1, 0.96
    f = solver.push_right(d, r, xc, Scenario())
    assert len(f.snaps) >= 2 and f.ending.value != "jammed", (f.snaps, f.message)
    travels = [e.travel for e in f.snaps]
    assert travels == sorted(travels)
    for e in f.snaps:
        i = _before_step(f, e)
        assert f.path.y[i + 1] == e.travel and f.path.th1[i + 1] == e.th1_after and f.path.th2[i + 1] == e.th2_after
        assert _energy(d, e.th1_after, e.th2_after) < _energy(d, e.th1_before, e.th2_before)
    # the path is recorded in travel order throughout
    assert np.all(np.diff(f.path.y) >= 0.0)


def test_every_snap_on_a_coarse_grid_dissipates():
    """Over a coarse grid (phi 15 deg, xc 0.05, k1/k2 0.1 and 10, r 0.5 and 0.9) every jump lowers the energy."""
    grid = SweepGrid(phi_step_deg=15, k_ratios=(0.1, 10.0), radii=(0.5, 0.9), xc_step=0.05)
    snaps = 0
    for d in grid.designs():
        for r in grid.radii:
            for xc in xc_scan(d, r, grid.xc_step):
                f = solver.push_right(d, r, float(xc), Scenario())
                for e in f.snaps:
                    snaps += 1
                    assert _energy(d, e.th1_after, e.th2_after) <= _energy(d, e.th1_before, e.th2_before) + 1e-12, \
                        (d, r, xc, e)
    assert snaps >= 50


def test_left_finger_snaps_are_the_right_finger_at_minus_xc():
    d = FingerDesign(50, 20, 0.1)
    t = solver.run_trial(d, GraspObject(0.9, -0.55), Scenario())
    right = solver.push_right(d, 0.9, 0.55, Scenario())
    assert t.left.snaps == right.snaps and len(right.snaps) >= 1


def test_snaps_round_trip_through_the_store(tmp_path):
    d = FingerDesign(45, 15, 10.0)
    t = solver.run_trial(d, GraspObject(0.1, 0.96), Scenario())
    assert len(t.right.snaps) >= 2
    with ResultStore(tmp_path / "s.sqlite") as st:
        st.put([t], solver.SOLVER_OPTIONS)
        back = st.find("analytic", d, t.obj, t.scenario, solver.SOLVER_OPTIONS)
    assert back.right.snaps == t.right.snaps and back.left.snaps == t.left.snaps == ()


def test_an_older_store_gains_the_snaps_columns(tmp_path):
    """A store written before the snaps columns existed opens, keeps its rows (no snaps) and stores snaps."""
    path = tmp_path / "old.sqlite"
    d = FingerDesign(45, 15, 10.0)
    t = solver.run_trial(d, GraspObject(0.1, 0.96), Scenario())
    with ResultStore(path) as st:
        st.put([solver.run_trial(d, GraspObject(0.1, 0.5), Scenario())], solver.SOLVER_OPTIONS)
    db = sqlite3.connect(path)
    db.execute("DROP VIEW trials_readable")
    db.execute("ALTER TABLE trials DROP COLUMN right_snaps")
    db.execute("ALTER TABLE trials DROP COLUMN left_snaps")
    db.commit()
    db.close()
    with ResultStore(path) as st:
        assert st.count() == 1 and st.trials()[0].right.snaps == ()
        st.put([t], solver.SOLVER_OPTIONS)
        assert st.find("analytic", d, t.obj, t.scenario, solver.SOLVER_OPTIONS).right.snaps == t.right.snaps


def test_next_touch_is_where_the_descending_object_first_meets_the_rest_finger():
    """After a jump back to the rest pose clear of the object, the push resumes at next_touch.

    For seeded random designs and objects clear of the rest finger, the object's
    centre descending along x = xc stays clear down to the returned height and
    touches the rest finger there; where no touch is returned it never touches.
    """
    rng = np.random.default_rng(7)
    touched = 0
    for _ in range(300):
        phi1 = rng.uniform(0.0, 90.0)
        d = FingerDesign(phi1, rng.uniform(0.0, 90.0 - phi1), 1.0)
        r = rng.uniform(0.05, 1.0)
        xc = rng.uniform(-0.5, 2.2)
        start = rng.uniform(0.0, 3.0)

        def clearance(yc):
            return min(kernel.gap(seg, 0.0, 0.0, _frozen(d, r, xc, yc))[0] for seg in (1, 2))

        if clearance(start) <= 1e-9:
            continue
        site, yc, _ = kernel.next_touch(_frozen(d, r, xc, start), start)
        heights = np.linspace(start, yc if site != kernel.SITE_NONE else -2.0, 400)
        assert all(clearance(h) > 0.0 for h in heights[:-1]), (d, r, xc, start)
        if site != kernel.SITE_NONE:
            touched += 1
            assert clearance(yc) == pytest.approx(0.0, abs=1e-9), (d, r, xc, start)
    assert touched >= 50
