"""The two first-contact computations agree: models.approach (the engine's start) and the analytic kernel's."""

import math

import numpy as np
import pytest

from compliant_grasp.analysis.solver import kernel
from compliant_grasp.models import ContactSite, FingerDesign
from compliant_grasp.models.approach import first_contact
from compliant_grasp.models.codes import site_of


def _kernel(design: FingerDesign, r: float, xc: float):
    site, yc, _ = kernel.first_contact(kernel.params(design.phi1, design.phi2, design.k_ratio, r, xc, 2.0))
    if yc <= r + 1e-12:  # the object reaches the face first: no contact (problem.md section 4)
        return math.nan, ContactSite.NONE
    return yc, site_of(site)


def _cases(rng, n):
    for i in range(n):
        p1 = float(rng.uniform(0.0, 90.0))
        p2 = 0.0 if i % 5 == 0 else float(rng.uniform(0.0, 90.0 - p1))
        if i % 7 == 0:  # the paper's grid, where exact ties are likeliest
            p1 = 5.0 * round(p1 / 5.0)
            p2 = 5.0 * round(min(p2, 90.0 - p1) / 5.0)
        yield FingerDesign(p1, p2), float(rng.choice([0.1, 0.5, 0.9])), float(rng.uniform(-1.2, 2.2))


def _knee_cases():
    """xc where link 1's tangent foot is exactly the knee (s = 1), and just either side of it."""
    for p1, p2 in ((25.0, 45.0), (10.0, 25.0), (45.0, 0.0), (60.0, 30.0)):
        d = FingerDesign(p1, p2)
        for r in (0.1, 0.5, 0.9):
            at_knee = math.cos(d.phi1) - r * math.sin(d.phi1)
            for dx in (-1e-9, 0.0, 1e-9):
                yield d, r, at_knee + dx


@pytest.mark.parametrize("source", ["random", "knee"])
def test_both_first_contacts_agree_on_site_and_height(source):
    cases = _cases(np.random.default_rng(7), 5000) if source == "random" else _knee_cases()
    n = 0
    for design, r, xc in cases:
        yc_a, site_a = first_contact(design, r, xc)
        yc_k, site_k = _kernel(design, r, xc)
        where = (design.phi1_deg, design.phi2_deg, r, xc)
        assert site_a is site_k, where
        assert (math.isnan(yc_a) and math.isnan(yc_k)) or yc_a == pytest.approx(yc_k, abs=1e-12), where
        n += 1
    assert n > 30
