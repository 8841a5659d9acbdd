"""Parameter validation: every invalid input is rejected with a message naming field, value and range."""

import math

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.analysis.solver import xc_max as solver_xc_max
from compliant_grasp.models import EngineOptions, FingerDesign, GraspObject, ParameterError, Scenario, SweepGrid, xc_scan
from compliant_grasp.sim import xc_max as engine_xc_max


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(phi1_deg=50, phi2_deg=45), ["phi1_deg + phi2_deg", "95", "<= 90"]),
        (dict(phi1_deg=-1, phi2_deg=45), ["phi1_deg", "-1", ">= 0"]),
        (dict(phi1_deg=10, phi2_deg=-5), ["phi2_deg", "-5", ">= 0"]),
        (dict(phi1_deg=10, phi2_deg=20, k_ratio=0), ["k_ratio", "0", "0.001 <= FingerDesign.k_ratio <= 1000"]),
        (dict(phi1_deg=10, phi2_deg=20, k_ratio=-1), ["k_ratio", "-1", "0.001 <= FingerDesign.k_ratio"]),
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
        (lambda: GraspObject(0.0, 0.1), ["r", "0", "0.001 <= GraspObject.r <= 4 l"]),
        (lambda: GraspObject(-0.5, 0.1), ["r", "-0.5", "0.001 <= GraspObject.r"]),
        (lambda: GraspObject(math.nan, 0.1), ["r", "nan", "finite"]),
        (lambda: GraspObject(0.5, math.inf), ["xc", "inf", "finite"]),
        (lambda: Scenario(mu=-0.1), ["mu", "-0.1", "0 <= Scenario.mu <= 10"]),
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


# The time step must resolve every time constant of the engine model (EngineOptions.check_time_step).

@pytest.mark.parametrize("kwargs, words", [
    # the push "jams" at travel -0.030 under both: the contact's and the explicit drive's time constants
    (dict(timestep=0.05, integrator="euler"),
     ["timestep=0.05", "integrator=euler", "solref[0]=0.01", "timestep <= 0.5 x solref[0] = 0.005 s",
      "drive_response=0.001", "timestep < 2 x drive_response = 0.002 s"]),
    # deflection_limit after 0.008 l: MuJoCo would run solref[0] = 2 x timestep instead
    (dict(solref=(1e-4, 0.01)), ["timestep=0.0025", "solref[0]=0.0001", "refsafe", "5e-05 s"]),
])
def test_the_issues_unresolved_settings_are_refused_naming_the_fields(kwargs, words):
    with pytest.raises(ParameterError) as err:
        EngineOptions(**kwargs)
    text = str(err.value)
    assert "\n" not in text
    for w in words:
        assert w in text, text


def test_the_defaults_and_the_studies_time_steps_are_accepted():
    e = EngineOptions()
    assert (e.timestep, e.integrator, e.solref, e.drive_response, e.joint_inertia, e.joint_damping) == (
        0.0025, "implicitfast", (0.01, 1.0), 0.001, 0.0025, 0.1)
    for dt in (0.005, 0.0025, 0.00125, 0.000625):  # the convergence study's time-step sequence
        EngineOptions(timestep=dt)
    # the sensitivity factors the rule accepts, one at a time and together
    EngineOptions(timestep=0.005, solref=(0.01, 1.0), cone="pyramidal", impratio=100.0, noslip_iterations=0,
                  tolerance=1e-6, eps=0.005)
    EngineOptions(timestep=0.01, solref=(0.02, 1.0))
    EngineOptions(integrator="rk4")


# (options that put the time step just inside a bound, the same just outside, the bound's name in the message)
BOUNDS = [
    (dict(timestep=0.005), dict(timestep=0.00500001), "solref[0]"),
    (dict(timestep=0.0199, joint_inertia=1e-4, solref=(0.05, 1.0)),
     dict(timestep=0.02, joint_inertia=1e-4, solref=(0.05, 1.0)), "sqrt(joint_inertia)"),
    (dict(timestep=0.0282, integrator="rk4", joint_inertia=1e-4, joint_damping=0.0, solref=(0.06, 1.0), drive_response=0.011),
     dict(timestep=0.0283, integrator="rk4", joint_inertia=1e-4, joint_damping=0.0, solref=(0.06, 1.0), drive_response=0.011),
     "sqrt(joint_inertia)"),
    (dict(integrator="euler", drive_response=0.0012501), dict(integrator="euler", drive_response=0.00125),
     "drive_response"),
    (dict(integrator="rk4", drive_response=0.0025 / 2.78), dict(integrator="rk4", drive_response=0.0025 / 2.79),
     "drive_response"),
    (dict(integrator="rk4", joint_damping=2.78), dict(integrator="rk4", joint_damping=2.79),
     "joint_inertia / joint_damping"),
]


@pytest.mark.parametrize("inside, outside, name", BOUNDS, ids=[f"{b[2]}-{b[0].get('integrator', 'implicitfast')}"
                                                               for b in BOUNDS])
def test_each_time_step_bound_accepts_inside_and_refuses_outside(inside, outside, name):
    EngineOptions(**inside)
    with pytest.raises(ParameterError) as err:
        EngineOptions(**outside)
    assert f" {name}=" in str(err.value) and str(err.value).count("valid:") == 1, str(err.value)


def test_implicit_terms_set_no_time_step_bound():
    # implicitfast and implicit integrate the drive's gain and joint damping implicitly, euler the damping
    for integrator in ("implicitfast", "implicit"):
        EngineOptions(integrator=integrator, drive_response=1e-6, joint_damping=1e3)
    EngineOptions(integrator="euler", drive_response=0.002, joint_damping=1e3)


def test_the_speed_certificate_refuses_an_unresolved_time_step_in_one_line(capsys, tmp_path):
    rc = main(["convergence", "--grid-step", "45", "--timesteps", "0.005,0.01", "--store-dir", str(tmp_path / "s")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "Traceback" not in err
    assert "--timesteps" in err and "timestep=0.01" in err and "solref[0]" in err
    assert not (tmp_path / "s").exists()


# The Python API names the field for a value of the wrong type, and the xc step's range.

@pytest.mark.parametrize("make, words", [
    (lambda: SweepGrid(k_ratios="0.1"), ["SweepGrid.k_ratios='0.1'", "a non-empty tuple of numbers"]),
    (lambda: SweepGrid(radii=0.9), ["SweepGrid.radii=0.9", "a non-empty tuple of numbers"]),
    (lambda: SweepGrid(phi_step_deg="5"), ["SweepGrid.phi_step_deg='5'", "real number"]),
    (lambda: SweepGrid(k_ratios=()), ["SweepGrid.k_ratios=()", "each k_ratio <= 1000"]),
    (lambda: SweepGrid(mu="2"), ["SweepGrid.mu='2'", "real number"]),
    (lambda: SweepGrid(xc_step=0), ["SweepGrid.xc_step=0", "0.001 <= SweepGrid.xc_step <= 0.5 l"]),
    (lambda: EngineOptions(solref=0.01), ["EngineOptions.solref=0.01", "(timeconst > 0, dampratio > 0)"]),
    (lambda: EngineOptions(solref=(0.01, 1.0, 2.0)), ["EngineOptions.solref=(0.01, 1.0, 2.0)", "dampratio"]),
    (lambda: EngineOptions(solimp=0.9), ["EngineOptions.solimp=0.9", "dmin"]),
])
def test_wrong_types_raise_parameter_error_naming_the_field(make, words):
    with pytest.raises(ParameterError) as err:
        make()
    for w in words:
        assert w in str(err.value), str(err.value)


@pytest.mark.parametrize("step", [0, math.nan, -0.01, math.inf, 1e-300, 0.6, "0.01", None])
@pytest.mark.parametrize("scan", ["models.xc_scan", "solver.xc_max", "sim.xc_max"])
def test_xc_scan_steps_out_of_range_are_refused_with_the_range(scan, step):
    design = FingerDesign(25, 45, 0.1)
    call = {"models.xc_scan": lambda: xc_scan(design, 0.9, step),
            "solver.xc_max": lambda: solver_xc_max(design, 0.9, Scenario(), step=step),
            "sim.xc_max": lambda: engine_xc_max(design, 0.9, Scenario(), step=step)}[scan]
    with pytest.raises(ParameterError) as err:
        call()
    assert f"step={step!r}" in str(err.value) and "1e-06 <= step <= 0.5 l" in str(err.value)


def test_xc_scan_accepts_the_ends_of_its_step_range():
    design = FingerDesign(25, 45, 0.1)
    assert xc_scan(design, 0.9, 0.5)[-1] == 0.0
    assert len(xc_scan(design, 0.1, 1e-6)) > 1e6
