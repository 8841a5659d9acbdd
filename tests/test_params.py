"""Parameter validation: every invalid input is rejected with a message naming field, value and range."""

import math

import pytest

from compliant_grasp.models import EngineOptions, FingerDesign, GraspObject, ParameterError, Scenario


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(phi1_deg=50, phi2_deg=45), ["phi1_deg + phi2_deg", "95", "<= 90"]),
        (dict(phi1_deg=-1, phi2_deg=45), ["phi1_deg", "-1", ">= 0"]),
        (dict(phi1_deg=10, phi2_deg=-5), ["phi2_deg", "-5", ">= 0"]),
        (dict(phi1_deg=10, phi2_deg=20, k_ratio=0), ["k_ratio", "0", "> 0"]),
        (dict(phi1_deg=10, phi2_deg=20, k_ratio=-1), ["k_ratio", "-1", "> 0"]),
        (dict(phi1_deg=math.nan, phi2_deg=20), ["phi1_deg", "nan", "finite"]),
        (dict(phi1_deg=10, phi2_deg=math.inf), ["phi2_deg", "inf", "finite"]),
        (dict(phi1_deg=10, phi2_deg=20, k_ratio=math.inf), ["k_ratio", "inf", "finite"]),
    ],
)
def test_design_rejects(kwargs, words):
    with pytest.raises(ParameterError) as err:
        FingerDesign(**kwargs)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: GraspObject(0.0, 0.1), ["r", "0", "r > 0"]),
        (lambda: GraspObject(-0.5, 0.1), ["r", "-0.5", "r > 0"]),
        (lambda: GraspObject(math.nan, 0.1), ["r", "nan", "finite"]),
        (lambda: GraspObject(0.5, math.inf), ["xc", "inf", "finite"]),
        (lambda: Scenario(mu=-0.1), ["mu", "-0.1", "mu >= 0"]),
        (lambda: Scenario(mu=math.nan), ["mu", "nan", "finite"]),
        (lambda: Scenario(link1_policy="hold"), ["link1_policy", "hold", "push, actuate"]),
        (lambda: EngineOptions(eps=0), ["eps", "0", "0 < eps"]),
        (lambda: EngineOptions(cone="round"), ["cone", "round", "elliptic, pyramidal"]),
        (lambda: EngineOptions(timestep=math.nan), ["timestep", "nan", "finite"]),
    ],
)
def test_other_groups_reject(make, words):
    with pytest.raises(ParameterError) as err:
        make()
    for w in words:
        assert w in str(err.value)


def test_r_must_exceed_eps():
    with pytest.raises(ParameterError, match=r"r=0\.005.*eps=0\.01"):
        EngineOptions(eps=0.01).check_object(GraspObject(0.005, 0.0))


def test_valid_boundary_designs_accepted():
    assert FingerDesign(0, 90).phi2_deg == 90
    assert FingerDesign(90, 0).degenerate == "phi2=0"
    assert FingerDesign(0, 45).degenerate == "phi1=0"
    assert FingerDesign(25, 45, 0.1).k1 == pytest.approx(0.1, abs=1e-15)
