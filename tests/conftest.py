"""Shared fixtures."""

import pytest

from compliant_grasp.models import FingerDesign, GraspObject, Scenario


@pytest.fixture
def optimum_design():
    """The paper's near-optimum design (phi1 25, phi2 45, k1/k2 0.1)."""
    return FingerDesign(25.0, 45.0, 0.1)


@pytest.fixture
def large_object():
    return GraspObject(0.9, 0.4)


@pytest.fixture
def paper_scenario():
    return Scenario(mu=2.0)
