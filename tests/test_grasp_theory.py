"""The closure LP and the Ferrari-Canny metric on textbook contact sets with hand-derived answers."""

import math

import numpy as np
import pytest

from compliant_grasp.models.grasp_theory import (
    LP_TOL, MU_CEILING, Verdict, critical_mu, directions_resisted, disc_contacts, ferrari_canny, force_ball,
    force_closed, forces_resisted, form_closed, grasp_theory, normal_gap, rigid_verdict,
)

D = math.radians
C, R = (0.3, 1.7), 0.9  # an off-origin disc, so nothing relies on c = 0 or r = 1


def contacts(*betas_deg):
    return disc_contacts([D(b) for b in betas_deg], C, R)


def test_theory_and_engine_verdicts_share_their_values():
    from compliant_grasp.models.grasp import HoldVerdict

    assert [v.value for v in Verdict] == [v.value for v in HoldVerdict]


def test_disc_contacts_follow_the_beta_convention():
    p, n = contacts(0.0, 90.0)
    np.testing.assert_allclose(p, [[0.3, 1.7 - 0.9], [0.3 + 0.9, 1.7]], atol=1e-15)
    np.testing.assert_allclose(n, [[0.0, 1.0], [-1.0, 0.0]], atol=1e-15)  # pushing up; pushing towards -x


def test_three_normals_120_deg_apart_are_form_closed():
    p, n = contacts(0.0, 120.0, 240.0)
    f = form_closed(p, n, C, R)
    assert f.closed and f.rank == 2
    assert f.margin == pytest.approx(1.0, abs=1e-9)  # equal weights already sum to zero
    assert rigid_verdict(p, n, C, R, 0.0) is Verdict.FORM
    assert normal_gap(n) == pytest.approx(D(120.0), abs=1e-12)


@pytest.mark.parametrize("betas", [(-60.0, 0.0, 60.0), (-90.0, 0.0, 90.0), (10.0, 50.0, 100.0, 170.0)])
def test_normals_in_one_half_plane_are_not_form_closed(betas):
    p, n = contacts(*betas)
    assert not form_closed(p, n, C, R)


def test_two_opposite_normals_span_only_a_line():
    p, n = contacts(0.0, 180.0)
    f = form_closed(p, n, C, R)
    assert not f.closed and f.rank == 1 and "span only 1" in f.message


def test_antipodal_pinch_at_mu_2_is_force_but_not_form_closed():
    p, n = contacts(0.0, 180.0)
    assert force_closed(p, n, C, R, 2.0)
    assert not force_closed(p, n, C, R, 0.0)  # no torque without friction
    assert rigid_verdict(p, n, C, R, 2.0) is Verdict.FORCE


@pytest.mark.parametrize("alpha_deg", [20.0, 30.0, 45.0, 60.0, 80.0])
def test_critical_mu_of_a_wedge_is_cot_alpha(alpha_deg):
    """Contacts at beta = +-alpha from the bottom: the chord between them is horizontal and makes
    90 deg - alpha with each inward normal, so (Nguyen's two-contact test: the chord lies inside
    both open cones) force closure holds exactly when atan(mu) > 90 deg - alpha, mu* = cot(alpha)."""
    p, n = contacts(-alpha_deg, alpha_deg)
    star, exact = critical_mu(p, n, C, R), 1.0 / math.tan(D(alpha_deg))
    assert exact <= star <= exact + 3.0 * LP_TOL * (1.0 + exact**2)  # the LP's margin threshold, in half-angle
    assert force_closed(p, n, C, R, 1.01 * star) and not force_closed(p, n, C, R, 0.99 * star)


def test_critical_mu_of_coincident_contacts_is_inf_and_of_form_closure_finite():
    p, n = contacts(10.0, 10.0)
    assert critical_mu(p, n, C, R) == math.inf
    p, n = contacts(0.0, 120.0, 240.0)
    assert 0.0 < critical_mu(p, n, C, R) < 1e-6  # any friction adds the missing torque
    # a wedge of alpha = 0.1 deg needs mu* = cot(0.1 deg) = 573 (found); alpha = 0.01 deg needs 5730 > MU_CEILING
    exact = 1.0 / math.tan(D(0.1))
    assert exact <= critical_mu(*contacts(-0.1, 0.1), C, R) <= exact + 3.0 * LP_TOL * (1.0 + exact**2)
    assert 1.0 / math.tan(D(0.01)) > MU_CEILING and critical_mu(*contacts(-0.01, 0.01), C, R) == math.inf


def test_ferrari_canny_of_the_antipodal_pinch():
    """Unit total normal force: the resisted set holds (+-mu, 0, 0), (0, +-1, 0), (0, 0, +-mu) and is
    the octahedron |fx|/mu + |fy| + |tz/r|/mu <= 1, whose inradius is mu / sqrt(2 + mu^2)."""
    p, n = contacts(0.0, 180.0)
    for mu in (0.5, 1.0, 2.0):
        assert ferrari_canny(p, n, C, R, mu) == pytest.approx(mu / math.sqrt(2.0 + mu * mu), rel=1e-9)
    assert ferrari_canny(p, n, C, R, 2.0) == pytest.approx(0.816496580927726, rel=1e-12)
    assert ferrari_canny(p, n, C, R, 0.0) == 0.0


def test_force_ball_of_the_pinch_and_of_three_frictionless_contacts():
    """Zero-torque slice of the pinch: |fx|/mu + |fy| <= 1, inradius mu / sqrt(1 + mu^2). Three
    frictionless contacts 120 deg apart: the equilateral triangle in the unit circle, inradius 1/2."""
    p, n = contacts(0.0, 180.0)
    assert force_ball(p, n, C, R, 2.0) == pytest.approx(2.0 / math.sqrt(5.0), rel=1e-9)
    p, n = contacts(30.0, 150.0, 270.0)
    assert force_ball(p, n, C, R, 0.0) == pytest.approx(0.5, rel=1e-9)
    assert ferrari_canny(p, n, C, R, 0.0) == 0.0  # no torque is resisted frictionless


def test_forces_resisted_without_full_force_closure():
    """Two contacts below the equator, and one frictionless on top: every force through the centre
    is held, but at mu = 0 no torque: resisted, not force-closed."""
    p, n = contacts(-60.0, 60.0, 180.0)
    assert forces_resisted(p, n, C, R, 0.0) and not force_closed(p, n, C, R, 0.0)
    p, n = contacts(-10.0, 10.0)
    assert not forces_resisted(p, n, C, R, 2.0)  # nothing pulls the disc down


def _rotated(p, n, c, angle):
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return p @ rot.T, n @ rot.T, np.asarray(c) @ rot.T


def _summary(p, n, c, r, mu):
    g = grasp_theory(p, n, c, r, mu)
    return g.verdict, g.forces_resisted, (g.critical_mu, g.form_gap_rad, g.ferrari_canny, g.force_ball)


@pytest.mark.parametrize("betas, mu", [((-20.0, 35.0, 150.0), 0.3), ((-70.0, 70.0), 0.5), ((5.0, 100.0), 2.0),
                                       ((0.0, 120.0, 240.0), 0.2)])
def test_invariant_under_rotation_translation_scale_and_mirror(betas, mu):
    p, n = contacts(*betas)
    ref = _summary(p, n, C, R, mu)
    mirror = np.array([-1.0, 1.0])
    shift = np.array([5.0, -3.0])
    moved = [_rotated(p, n, C, angle) for angle in (0.7, -1.9)]
    moved += [(3.0 * (p - C) + shift, n, shift), (p * mirror, n * mirror, np.asarray(C) * mirror)]
    for q, m, c in moved:
        verdict, resisted, values = _summary(q, m, c, R if c is not shift else 3.0 * R, mu)
        assert (verdict, resisted) == ref[:2]
        np.testing.assert_allclose(values, ref[2], rtol=1e-7, atol=1e-9)


def test_lp_form_closure_matches_the_angular_gap_test():
    """Independent path: normals positively span R^2 exactly when no gap between them reaches 180 deg."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(300):
        betas = rng.uniform(-180.0, 180.0, size=rng.integers(2, 6))
        p, n = contacts(*betas)
        gap = normal_gap(n)
        if abs(gap - math.pi) < 1e-6:
            continue
        assert form_closed(p, n, C, R).closed is (gap < math.pi), betas
        checked += 1
    assert checked > 290


def test_lp_force_closure_matches_nguyen_on_two_contacts_and_the_hull():
    """Two contacts: the chord inside both open cones (Nguyen), and the Ferrari-Canny ball is non-empty
    exactly when the LP finds closure."""
    rng = np.random.default_rng(11)
    for _ in range(150):
        b1, b2 = rng.uniform(-180.0, 180.0, size=2)
        mu = rng.uniform(0.05, 3.0)
        p, n = contacts(b1, b2)
        chord = p[1] - p[0]
        chord = chord / np.linalg.norm(chord)
        half = math.acos(min(1.0, float(n[0] @ chord)))  # same angle at both ends (isosceles)
        if abs(half - math.atan(mu)) < 1e-6:
            continue
        closed = force_closed(p, n, C, R, mu).closed
        assert closed is (half < math.atan(mu)), (b1, b2, mu)
        assert (ferrari_canny(p, n, C, R, mu) > 0.0) is closed


def test_no_contact_and_one_contact_close_nothing():
    for p, n in (disc_contacts([], C, R), contacts(30.0)):
        g = grasp_theory(p, n, C, R, 2.0)
        assert g.verdict is Verdict.NONE and not g.forces_resisted and g.critical_mu == math.inf
        assert g.ferrari_canny == 0.0 and g.force_ball == 0.0 and g.form_gap_rad == pytest.approx(2.0 * math.pi)
    assert not directions_resisted(*disc_contacts([], C, R), C, R, 2.0, [0.0, 1.0]).any()


def test_bad_inputs_name_the_problem():
    p, n = contacts(0.0, 120.0)
    with pytest.raises(ValueError, match="shape"):
        form_closed(p, n[:1], C, R)
    with pytest.raises(ValueError, match="mu"):
        force_closed(p, n, C, R, -1.0)
    with pytest.raises(ValueError, match="r="):
        force_closed(p, n, C, 0.0, 1.0)
    with pytest.raises(ValueError, match="non-zero"):
        form_closed(p, np.zeros_like(n), C, R)


def test_forces_through_the_centre_are_force_closure_on_a_disc():
    """Radial normals, mu > 0: resisting every force through the centre is force closure (module docstring);
    at mu = 0 it is form closure while force closure never holds."""
    rng = np.random.default_rng(13)
    for _ in range(60):
        p, n = contacts(*rng.uniform(-180.0, 180.0, size=rng.integers(2, 5)))
        mu = float(rng.uniform(0.05, 2.0))
        assert forces_resisted(p, n, C, R, mu) is force_closed(p, n, C, R, mu).closed
        assert forces_resisted(p, n, C, R, 0.0) is form_closed(p, n, C, R).closed


def test_directions_resisted_by_a_wedge():
    """Contacts at beta = +-30 deg below the centre push the disc up: a force down (270 deg) is resisted
    frictionless, a force up never, a sideways force only once friction reaches the wedge's mu* = cot(30)."""
    p, n = contacts(-30.0, 30.0)
    angles = np.radians([0.0, 90.0, 180.0, 270.0])
    assert directions_resisted(p, n, C, R, 0.0, angles).tolist() == [False, False, False, True]
    # every edge keeps an upward component until 30 deg + atan(mu) passes 90 deg, i.e. mu > cot(30 deg)
    assert directions_resisted(p, n, C, R, 1.7, angles).tolist() == [False, False, False, True]
    assert directions_resisted(p, n, C, R, 1.8, angles).tolist() == [True, True, True, True]
    assert critical_mu(p, n, C, R, torque=False) == pytest.approx(critical_mu(p, n, C, R), rel=1e-6)


def test_directions_are_mirror_symmetric():
    p, n = contacts(-12.0, 40.0)
    angles = np.radians(np.arange(16) * 22.5)
    held = directions_resisted(p, n, C, R, 0.4, angles)
    mirror = np.array([-1.0, 1.0])
    mirrored = directions_resisted(p * mirror, n * mirror, np.asarray(C) * mirror, R, 0.4, math.pi - angles)
    assert held.tolist() == mirrored.tolist() and 0 < held.sum() < 16


def test_hull_and_lp_agree_on_positive_span_and_critical_mu_is_the_lp_boundary():
    """The hull test (critical_mu's bisection) answers force closure as the LP does on random contact sets away
    from the boundary, and critical_mu sits on the LP's own boundary: closed just above it, open just below."""
    from compliant_grasp.models.grasp_theory import edge_wrenches, spans_by_hull

    rng = np.random.default_rng(17)
    for _ in range(40):
        p, n = contacts(*rng.uniform(-180.0, 180.0, size=int(rng.integers(2, 5))))
        for mu in (0.1, 0.5, 2.0):
            w = edge_wrenches(p, n, C, R, mu)
            lp = force_closed(p, n, C, R, mu)
            if lp.margin > 1e-6 or not lp:
                assert spans_by_hull(w / np.linalg.norm(w, axis=1)[:, None]) == bool(lp)
        star = critical_mu(p, n, C, R)
        if 1e-3 < star < 100.0:
            g = math.atan(star)
            assert force_closed(p, n, C, R, star)
            assert not force_closed(p, n, C, R, math.tan(g - 1e-8))
