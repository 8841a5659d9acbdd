"""Rigid-body closure theory of a disc on point contacts: the grasp test (problem.md section 8) judged by theory.

The object is a disc of radius r [l] with centre c; each contact i is a point
p_i (shape (n, 2) [l]) and an inward unit normal n_i (shape (n, 2)): the
direction of the finger's normal force ON the object. Every question is a
linear programme (``scipy.optimize.linprog``, HiGHS) or a convex hull
(``scipy.spatial.ConvexHull``); nothing is sampled.

Planar wrenches are ``(fx, fy, tz / r)``: the torque about c is divided by the
disc's radius, so all three components are forces and a unit force at the rim
tangent to it has unit torque component. Every metric below depends on that
length scale and states it.

- Form closure (frictionless). A frictionless contact on a disc pushes along
  the radius, through c, so its torque is zero: no set of frictionless
  contacts resists a torque, and the disc is always free to spin in place.
  Form closure of a disc is therefore about translations: the normals
  positively span R^2 (equivalently, the largest angular gap between
  consecutive normal directions is below 180 deg).
- Force closure (Coulomb friction mu). In the plane a friction cone is exactly
  the convex cone of its two edges ``n cos(g) +- t sin(g)``, ``g = atan(mu)``,
  ``t`` the normal turned +90 deg, so the linear programme over the 2n edge
  wrenches is exact (no linearisation). Force closure: the edge wrenches
  positively span R^3.
- The engine's hold pushes through the centre and applies no torque; its
  question is :func:`forces_resisted` (the wrench cone holds the plane
  tz = 0). On a disc whose normals are radial it is force closure for every
  mu > 0: a convex cone that holds that plane but not R^3 is a half-space
  bounded by it, whose plane must be positively spanned by cone edges of zero
  torque, and a rim contact's edges ``n +- mu t`` have torque ``-+ mu r``.
  At mu = 0 it is form closure. (Tested on random sets.) Force closure
  presumes that the grasp can press its contacts (an internal squeeze); a
  hold without preload loads friction only where it is pushed in
  (docs/grasp_theory.md).
- A set of vectors positively spans R^d exactly when it has rank d and a
  strictly positive combination of it vanishes; the LP maximises the least
  weight ``w`` of a zero-sum combination of the unit vectors with weights
  summing to 1, and the set is closed when the rank is d and ``n w`` exceeds
  :data:`LP_TOL` (``n w`` is the result's ``margin``, 1 for a perfectly
  balanced set).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np


class Verdict(str, enum.Enum):
    """The rigid verdict of a contact set: form-closed, else force-closed at the given mu, else none.

    The values are those of the engine hold's ``models.grasp.HoldVerdict``
    (a separate enum: ``closure`` imports this module, and ``grasp`` imports
    ``results``, which imports ``closure``); compare the two by ``.value``.
    """

    FORM = "form"
    FORCE = "force"
    NONE = "none"


LP_TOL = 1e-9  # least margin n * w [-] counted as strictly positive
RANK_TOL = 1e-9  # singular value [-] below which the unit vectors' span loses a dimension
MU_CEILING = 1e3  # critical_mu reports inf where even this mu gives no force closure
HULL_TOL = 1e-12  # least distance [-] of the origin inside the unit vectors' hull counted as interior


@dataclass(frozen=True)
class Closure:
    """The answer to one closure question.

    closed: whether the vectors positively span the space.
    margin: n * (least weight) of the most balanced zero-sum combination of the
        n unit vectors with weights summing to 1 [-]; in (0, 1] when closed,
        0 when no strictly positive combination vanishes.
    rank: the dimension the vectors span.
    message: why the set is or is not closed, in words.
    """

    closed: bool
    margin: float
    rank: int
    message: str

    def __bool__(self) -> bool:
        return self.closed


def disc_contacts(betas_rad, centre, r: float):
    """Points [l] and inward unit normals of contacts at contact angles beta [rad] on a disc.

    beta is measured around c from -y, positive towards +x (problem.md
    section 3.1): ``p = c + r (sin b, -cos b)``, inward normal ``(-sin b, cos b)``.
    Returns (points, normals), each of shape (n, 2).
    """
    b = np.asarray(betas_rad, dtype=float).reshape(-1)
    outward = np.stack([np.sin(b), -np.cos(b)], axis=-1)
    return np.asarray(centre, dtype=float).reshape(1, 2) + r * outward, -outward


def _contacts(points, normals, centre, r):
    p = np.asarray(points, dtype=float)
    n = np.asarray(normals, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or n.shape != p.shape:
        raise ValueError(f"points and normals must both have shape (n, 2); got {p.shape} and {n.shape}")
    c = np.asarray(centre, dtype=float).reshape(-1)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise ValueError(f"centre must be a finite (x, y); got {centre!r}")
    if not (math.isfinite(r) and r > 0.0):
        raise ValueError(f"r={r!r} must be a finite radius > 0")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n))):
        raise ValueError("points and normals must be finite")
    length = np.linalg.norm(n, axis=1)
    if np.any(length < 1e-12):
        raise ValueError("every inward normal must be non-zero")
    return p, n / length[:, None], c


def _check_mu(mu: float) -> float:
    mu = float(mu)
    if not (math.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu={mu!r} must be finite and >= 0")
    return mu


def positive_span(vectors) -> Closure:
    """Whether the rows of ``vectors`` (shape (n, d)) positively span R^d (module docstring)."""
    v = np.asarray(vectors, dtype=float)
    m, d = v.shape
    if m == 0:
        return Closure(False, 0.0, 0, "no contacts")
    v = v / np.linalg.norm(v, axis=1)[:, None]
    rank = int(np.sum(np.linalg.svd(v, compute_uv=False) > RANK_TOL))
    # variables (w_1..w_m, s): maximise s with sum w = 1, sum w v = 0, w_i >= s
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    a_eq = np.zeros((d + 1, m + 1))
    a_eq[:d, :m] = v.T
    a_eq[d, :m] = 1.0
    b_eq = np.zeros(d + 1)
    b_eq[d] = 1.0
    a_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    from scipy.optimize import linprog  # here, not at the top: the CLI starts without scipy.optimize

    res = linprog(cost, A_ub=a_ub, b_ub=np.zeros(m), A_eq=a_eq, b_eq=b_eq,
                  bounds=[(0.0, None)] * m + [(None, 1.0)], method="highs")
    margin = max(0.0, -float(res.fun) * m) if res.status == 0 else 0.0
    if rank < d:
        return Closure(False, margin, rank, f"the {m} vectors span only {rank} of {d} dimensions")
    if margin <= LP_TOL:
        return Closure(False, margin, rank, "the vectors lie in a closed half-space: no strictly positive "
                                            "combination of them vanishes")
    return Closure(True, margin, rank, f"the {m} vectors positively span R^{d}")


def spans_by_hull(vectors) -> bool:
    """Whether the unit rows of ``vectors`` (shape (n, d)) positively span R^d, by their convex hull.

    A set positively spans R^d exactly when the origin is an interior point of
    its convex hull (Steinitz); here when the origin lies more than
    :data:`HULL_TOL` inside every facet: near the exact boundary, well inside
    the LP's margin threshold (the hull's distance grows with the cone's
    half-angle past closure up to a hundred times slower than the LP's margin,
    at nearly parallel contacts). A flat set (rank below d) has no hull
    and spans nothing. The answer of :func:`positive_span` without its margin,
    for the bisection of :func:`critical_mu`.
    """
    from scipy.spatial import ConvexHull, QhullError

    v = np.asarray(vectors, dtype=float)
    if len(v) <= v.shape[1]:
        return False
    try:
        hull = ConvexHull(v)
    except QhullError:
        return False
    return bool(np.max(hull.equations[:, -1]) < -HULL_TOL)


def form_closed(points, normals, centre, r: float) -> Closure:
    """Frictionless closure of a disc: do the inward normals positively span the translations R^2?

    Rotation is not asked: every frictionless contact on a disc acts through
    its centre (module docstring). ``points``, ``centre`` and ``r`` are
    validated but do not enter.
    """
    _, n, _ = _contacts(points, normals, centre, r)
    return positive_span(n)


def edge_wrenches(points, normals, centre, r: float, mu: float):
    """The 2n friction-cone edge wrenches (fx, fy, tz / r), shape (2n, 3), unit normal component.

    Edge ``n + s mu t`` (s = +1 then -1 per contact, t = n turned +90 deg),
    its torque about the centre divided by r.
    """
    p, n, c = _contacts(points, normals, centre, r)
    mu = _check_mu(mu)
    t = np.stack([-n[:, 1], n[:, 0]], axis=-1)
    forces = np.concatenate([n + mu * t, n - mu * t])
    arms = np.concatenate([p - c, p - c])
    torque = arms[:, 0] * forces[:, 1] - arms[:, 1] * forces[:, 0]
    return np.column_stack([forces, torque / r])


def force_closed(points, normals, centre, r: float, mu: float) -> Closure:
    """Coulomb force closure: do the friction cones' edge wrenches positively span R^3 (fx, fy, tz / r)?

    Exact: a planar cone is the convex cone of its two edges. At mu = 0 a disc
    is never force-closed (no contact resists a torque).
    """
    return positive_span(edge_wrenches(points, normals, centre, r, mu))


def _in_cone(w, target) -> bool:
    """Whether the wrench ``target`` (3,) is a non-negative combination of the rows of w: one LP."""
    if len(w) == 0:
        return False
    from scipy.optimize import linprog

    res = linprog(np.zeros(len(w)), A_eq=w.T, b_eq=target, bounds=[(0.0, None)] * len(w), method="highs")
    return res.status == 0


def _forces_without_torque(w) -> bool:
    """Whether the cone of wrenches w (rows) contains every pure force (fx, fy, 0).

    A convex cone holds the plane exactly when it holds +-x and +-y: four
    independent combinations, solved as one block-diagonal LP.
    """
    if len(w) == 0:
        return False
    from scipy.optimize import linprog

    targets = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0))
    a_eq = np.kron(np.eye(len(targets)), w.T)
    res = linprog(np.zeros(a_eq.shape[1]), A_eq=a_eq, b_eq=np.concatenate(targets),
                  bounds=[(0.0, None)] * a_eq.shape[1], method="highs")
    return res.status == 0


def directions_resisted(points, normals, centre, r: float, mu: float, angles_rad) -> np.ndarray:
    """Per disturbance direction, whether the contacts resist the force (cos t, sin t) at the centre.

    The contacts must supply the wrench (-cos t, -sin t, 0) from their friction
    cones at mu (zero torque: the disturbance acts through the centre).
    angles_rad: shape (k,), from +x counter-clockwise. Returns bool, shape (k,).
    """
    w = edge_wrenches(points, normals, centre, r, mu)
    w = w / np.linalg.norm(w, axis=1)[:, None]
    return np.array([_in_cone(w, (-math.cos(t), -math.sin(t), 0.0)) for t in np.asarray(angles_rad, float)],
                    dtype=bool)


def forces_resisted(points, normals, centre, r: float, mu: float) -> bool:
    """Whether every force through the centre is resisted with zero net torque at friction mu.

    The question the engine's rigid hold asks (a force ramped in through the
    centre, no torque applied): the contact wrench cone contains the plane
    tz = 0. Force closure implies it; a set may pass it while failing force
    closure (it resists no torque of one sign). At mu = 0 it is form closure.
    """
    w = edge_wrenches(points, normals, centre, r, mu)
    return _forces_without_torque(w / np.linalg.norm(w, axis=1)[:, None])


def ferrari_canny(points, normals, centre, r: float, mu: float) -> float:
    """The Ferrari-Canny epsilon [unit normal force]: radius of the largest wrench ball resisted.

    The contact forces' normal components sum to at most 1; the resisted
    wrenches are then the convex hull of the 2n edge wrenches ``(n +- mu t,
    torque / r)`` (torque scaled by the disc's radius r), and epsilon is the
    distance from the origin to the hull's nearest facet. 0 when the set is
    not force-closed (a disc at mu = 0 included).
    """
    w = edge_wrenches(points, normals, centre, r, mu)
    if not spans_by_hull(w / np.linalg.norm(w, axis=1)[:, None]):
        return 0.0
    return max(0.0, float(np.min(-_hull(w).equations[:, -1])))


def force_ball(points, normals, centre, r: float, mu: float) -> float:
    """The largest force [unit normal force] resisted in every direction through the centre with zero torque.

    The zero-torque slice of the Ferrari-Canny hull: the radius of the
    largest disc about the origin in the plane tz = 0 inside the hull of the
    edge wrenches. The analogue of the compliant hold's strength (forces
    through the centre, no torque). At mu = 0 it is the inradius of the
    normals' convex hull (the form-closure strength). 0 when some force is not
    resisted.
    """
    w = edge_wrenches(points, normals, centre, r, mu)
    if not _forces_without_torque(w / np.linalg.norm(w, axis=1)[:, None]):
        return 0.0
    if np.linalg.matrix_rank(w, tol=RANK_TOL) < 3:  # all in tz = 0: the 2-D hull of the forces
        eq = _hull(w[:, :2]).equations
        return max(0.0, float(np.min(-eq[:, -1])))
    eq = _hull(w).equations
    planar = np.linalg.norm(eq[:, :2], axis=1)
    cut = planar > 1e-12
    return max(0.0, float(np.min(-eq[cut, -1] / planar[cut])))


def _hull(points):
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(points)
    except QhullError as e:  # a flat set: no interior, no ball
        raise ValueError(f"the wrench set has no interior: {e}") from None


def rigid_verdict(points, normals, centre, r: float, mu: float, torque: bool = True) -> Verdict:
    """``form`` if form-closed, else ``force`` if force-closed at mu, else ``none``.

    torque=False asks :func:`forces_resisted` in place of force closure: the
    question of a hold that pushes through the centre and applies no torque.
    """
    if form_closed(points, normals, centre, r):
        return Verdict.FORM
    if (force_closed if torque else forces_resisted)(points, normals, centre, r, mu):
        return Verdict.FORCE
    return Verdict.NONE


@dataclass(frozen=True)
class GraspTheory:
    """Everything theory says about one contact set at one mu (see :func:`grasp_theory`).

    verdict: the rigid verdict at mu.
    form, force: the two closures (force at mu).
    forces_resisted: every force through the centre resisted with zero torque at mu.
    mu: the friction coefficient asked [-].
    critical_mu: mu* [-] of force closure (inf when none up to MU_CEILING).
    form_gap_rad: the largest angular gap between consecutive normal directions [rad]
        (form closure exactly when below pi; 2 pi for one contact).
    ferrari_canny: epsilon at mu [unit normal force, torque / r].
    force_ball: the zero-torque force radius at mu [unit normal force].
    message: the verdict in words.
    """

    verdict: Verdict
    form: Closure
    force: Closure
    forces_resisted: bool
    mu: float
    critical_mu: float
    form_gap_rad: float
    ferrari_canny: float
    force_ball: float
    message: str


def normal_gap(normals) -> float:
    """The largest angular gap between consecutive directions of the normals (shape (n, 2)) [rad]."""
    n = np.asarray(normals, dtype=float)
    if len(n) == 0:
        return 2.0 * math.pi
    a = np.sort(np.arctan2(n[:, 1], n[:, 0]))
    gaps = np.diff(np.concatenate([a, a[:1] + 2.0 * math.pi]))
    return float(np.max(gaps))


def grasp_theory(points, normals, centre, r: float, mu: float) -> GraspTheory:
    """The full theory reading of one contact set (all the functions above, once each)."""
    mu = _check_mu(mu)
    form = form_closed(points, normals, centre, r)
    force = force_closed(points, normals, centre, r, mu)
    verdict = Verdict.FORM if form else Verdict.FORCE if force else Verdict.NONE
    mu_star = critical_mu(points, normals, centre, r)
    message = {Verdict.FORM: form.message, Verdict.FORCE: f"force-closed at mu = {mu:g} (mu* = {mu_star:.4g})",
               Verdict.NONE: f"neither closure at mu = {mu:g}: {force.message}"}[verdict]
    return GraspTheory(verdict, form, force, forces_resisted(points, normals, centre, r, mu), mu, mu_star,
                       normal_gap(_contacts(points, normals, centre, r)[1]),
                       ferrari_canny(points, normals, centre, r, mu), force_ball(points, normals, centre, r, mu),
                       message)


# critical_mu lives in its own module (it builds on the closures above); re-exported here
from .critical_friction import critical_mu  # noqa: E402
