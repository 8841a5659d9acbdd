"""The engine options of a run as a table: each option's value, unit and one-line meaning (problem.md section 7)."""

from __future__ import annotations

from .sections import esc, table

# option: (unit, what it sets); the fields of compliant_grasp.models.EngineOptions and the push speed
OPTION_MEANINGS = {
    "push_speed": ("l/s", "speed of the base's push"),
    "timestep": ("s", "simulation time step"),
    "integrator": ("", "MuJoCo's numerical integrator"),
    "cone": ("", "friction cone: elliptic or pyramidal"),
    "impratio": ("-", "frictional-to-normal impedance ratio"),
    "noslip_iterations": ("-", "iterations of the noslip post-solver, which removes a sticking contact's creep"),
    "solver": ("", "MuJoCo's constraint solver"),
    "iterations": ("-", "constraint solver iterations"),
    "tolerance": ("-", "constraint solver tolerance"),
    "solref": ("s, -", "contact time constant and damping ratio"),
    "solimp": ("-", "contact impedance: dmin, dmax, width, midpoint, power"),
    "eps": ("l", "capsule radius of the links (the object's cylinder is r - eps)"),
    "joint_damping": ("s", "joint damping per unit stiffness: the joints' relaxation time"),
    "start_gap": ("l", "gap between object and rest finger when the push starts"),
    "joint_inertia": ("s^2", "joint rotor inertia per unit stiffness"),
    "link_mass": ("k2 s^2/l^2", "mass of each link, negligible against the joint inertia"),
    "drive_response": ("s", "time constant of the base's speed tracking"),
    "jam_slowdown": ("-", "share of the push speed lost when the drive reaches jam_force"),
    "jam_force": ("k2/l", "force bound of the base drive: needing it means jammed"),
    "penetration_tol": ("l", "deepest finger-object penetration accepted before a trial is an engine error"),
    "limit_tol": ("rad", "joint 1 counts as at its limit within this angle"),
    "max_joint_speed": ("rad/s", "a joint turning faster is an engine error (an instability)"),
    "check_every": ("-", "substeps between two classifications of the contacts"),
    "touch_margin": ("l", "a contact counts as touching within this distance (no force in the band)"),
}


def _value(v) -> str:
    if isinstance(v, (list, tuple)):
        return ", ".join(_value(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def engine_options_html(options: dict | None) -> str:
    """The options as a table (known options first, in their order); a note where there are none."""
    if not options:
        return "<p>No engine trials in the store.</p>"
    names = [n for n in OPTION_MEANINGS if n in options] + sorted(n for n in options if n not in OPTION_MEANINGS)
    rows = [[f"<code>{esc(n)}</code>", esc(_value(options[n])), esc(OPTION_MEANINGS.get(n, ("", ""))[0]),
             esc(OPTION_MEANINGS.get(n, ("", ""))[1])] for n in names]
    return ("<p>The settings every engine trial of this store ran with (problem.md section 7; why each has its "
            "value: <code>models/mjcf.py</code> and docs/engine.md).</p>"
            + table(["option", "value", "unit", "meaning"], rows))
