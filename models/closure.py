"""The one form-closure test of problem.md section 3, shared by both backends by construction."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .options import ClosureReading


def closure_holds(betas_rad: Sequence[float], reading: ClosureReading) -> bool:
    """Whether a two-point contact on one finger passes the closure reading.

    betas_rad: the finger's contact angles around the object [rad] (see
        :func:`geometry.contact_beta`), at least two of them: the test is only
        asked of two-point contacts.
    reading: ``two_point`` passes every two-point contact; ``beta_min=B``
        requires ``max(beta) > B`` and ``min(beta) < 90 deg``. Mirroring the
        contacts in the line through the centre parallel to the approach gives
        the symmetric other finger, so ``equator`` (B = 90) means the four
        contacts lie in no closed half circle.
    """
    betas = [float(b) for b in betas_rad]
    if len(betas) < 2:
        raise ValueError(f"closure_holds needs a two-point contact, got {len(betas)} contact angle(s)")
    if any(not math.isfinite(b) for b in betas):
        raise ValueError(f"closure_holds got a non-finite contact angle: {betas}")
    if reading.beta_min_deg is None:
        return True
    return max(betas) > math.radians(reading.beta_min_deg) and min(betas) < math.pi / 2
