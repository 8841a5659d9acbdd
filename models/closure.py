"""The one form-closure test of problem.md section 3, shared by both backends by construction."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .grasp_theory import disc_contacts, force_closed
from .options import ClosureReading


def mirrored_contacts(betas_rad: Sequence[float]):
    """A finger's contacts and their mirror image on a unit disc at the origin: (points, normals), (2n, 2).

    The mirror is taken in the line through the centre parallel to the
    approach (problem.md section 3.2): the other finger's contacts at -beta.
    """
    betas = [float(b) for b in betas_rad]
    return disc_contacts(betas + [-b for b in betas], (0.0, 0.0), 1.0)


def closure_holds(betas_rad: Sequence[float], reading: ClosureReading, mu: float | None = None) -> bool:
    """Whether a two-point contact on one finger passes the closure reading.

    betas_rad: the finger's contact angles around the object [rad] (see
        :func:`geometry.contact_beta`), at least two of them: the test is only
        asked of two-point contacts.
    reading: ``two_point`` passes every two-point contact; ``beta_min=B``
        requires ``max(beta) > B`` and ``min(beta) < 90 deg``. Mirroring the
        contacts in the line through the centre parallel to the approach gives
        the symmetric other finger, so ``equator`` (B = 90) means the four
        contacts lie in no closed half circle. ``force`` asks whether those
        four contacts are force-closed at friction mu (the friction-cone LP of
        :func:`grasp_theory.force_closed`).
    mu: the scenario's friction coefficient [-]; only ``force`` reads it, and needs it.
    """
    betas = [float(b) for b in betas_rad]
    if len(betas) < 2:
        raise ValueError(f"closure_holds needs a two-point contact, got {len(betas)} contact angle(s)")
    if any(not math.isfinite(b) for b in betas):
        raise ValueError(f"closure_holds got a non-finite contact angle: {betas}")
    if reading.friction:
        if mu is None:
            raise ValueError("the force closure reading needs the scenario's friction coefficient mu")
        points, normals = mirrored_contacts(betas)
        return force_closed(points, normals, (0.0, 0.0), 1.0, mu).closed
    if reading.beta_min_deg is None:
        return True
    return max(betas) > math.radians(reading.beta_min_deg) and min(betas) < math.pi / 2
