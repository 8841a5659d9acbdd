"""The grasp test on the command line (problem.md section 8): ``trial --backend engine --grasp``,
``render --grasp`` and their options.

The flags map one to one onto :class:`models.GraspOptions` fields; a value out
of range is reported with the flag the user typed and its valid range.
"""

from __future__ import annotations

import json
import math

from compliant_grasp import sim
from compliant_grasp.models import GraspObject, GraspOptions, GraspResult, ParameterError, Status
from compliant_grasp.videos import render_grasp

# flag -> GraspOptions field, type
FLAGS = {
    "--grip-torque": ("grip_torque", float),
    "--directions": ("directions", int),
    "--test-force": ("test_force", float),
    "--hold-distance": ("hold_distance", float),
    "--residual-grip": ("residual_grip", float),
    "--max-force": ("max_force", float),
    "--force-rate": ("force_rate", float),
    "--close-speed": ("close_speed", float),
}


def add_grasp_arguments(p) -> None:
    """``--grasp`` and the grasp options (defaults: GraspOptions')."""
    p.add_argument("--grasp", action="store_true",
                   help="after each push that touched the object, close both fingers and test the hold "
                        "(engine only; problem.md section 8)")
    defaults = GraspOptions()
    for flag, (field, kind) in FLAGS.items():
        p.add_argument(flag, dest=f"grasp_{field}", type=kind, default=getattr(defaults, field),
                       help=f"grasp test: GraspOptions.{field} (default {getattr(defaults, field):g})")


def grasp_options(args) -> GraspOptions:
    """The GraspOptions of the parsed flags; ParameterError naming the flag where one is out of range."""
    values = {field: getattr(args, f"grasp_{field}") for field, _ in FLAGS.values()}
    try:
        return GraspOptions(**values)
    except ParameterError as err:
        text = str(err)
        for flag, (field, _) in FLAGS.items():
            text = text.replace(f"GraspOptions.{field}=", f"{flag}=")
        raise ParameterError(text) from None


def _angle(point, centre) -> float:
    """A point's angle around the centre from -y, positive towards +x [deg] (problem.md section 3.1's beta, right side)."""
    return math.degrees(math.atan2(point[0] - centre[0], -(point[1] - centre[1])))


def describe(g: GraspResult) -> list[str]:
    """A grasp test as readable lines."""
    head = f"grasp after the {g.finger.value} finger's push ({g.push_ending.value})"
    if g.status is Status.ERROR:
        return [f"{head}: error: {g.message}"]
    c, h, o = g.closed, g.hold, g.options
    lines = [f"{head}: travel {c.travel:.3f} l, centre ({c.centre[0]:.3f}, {c.centre[1]:.3f}) l"
             + ("" if c.reached_stop else " (the base drive saturated before the stop)")]
    for f in c.fingers:
        lines.append(f"  {f.finger.value}: th1 {math.degrees(f.theta1):.2f} deg, th2 {math.degrees(f.theta2):.2f} deg, "
                     f"{'gripping' if f.gripping else 'not gripping'}{', a joint at its range' if f.at_range else ''}")
    for k in c.contacts:
        who = k.finger.value if k.finger else "face"
        lines.append(f"  contact {who} {k.site}: at {_angle(k.point, c.centre):.1f} deg round the centre, "
                     f"fn {k.force:.3f} k2/l")
    n = len(h.angles)
    lines.append(f"  rigid hold: {h.verdict.value} (held with mu = 0 in {sum(h.held_form)}/{n} directions, with "
                 f"mu = {g.scenario.mu:g} in {sum(h.held_force)}/{n}; threshold {o.hold_distance:g} l at "
                 f"{o.test_force:g} grip_torque/l)")
    held = sum(math.isinf(s) for s in h.strength)
    strength = "inf" if math.isinf(h.strength_min) else f"{h.strength_min:.2f}"
    lines.append(f"  compliant hold: strength {strength} grip_torque/l (held to max_force {o.max_force:g} in "
                 f"{held}/{n} directions)")
    return lines


def cmd_trial_grasp(args, design, scenario) -> int:
    """``trial --grasp``: the push in the engine, then the grasp test after each push that touched the object."""
    if args.backend != sim.BACKEND:
        raise ParameterError(f"--grasp needs --backend {sim.BACKEND} (got --backend {args.backend})")
    options = grasp_options(args)
    trial, grasps = sim.grasp_trial(design, GraspObject(args.r, args.xc), scenario, options=options)
    trial = type(trial)(trial.backend, trial.design, trial.obj, trial.scenario, trial.right, trial.left,
                        args.closure, args.fingers)
    if args.json:
        print(json.dumps({"trial": trial.to_json(), "grasps": [g.to_json() for g in grasps]}, default=str))
    else:
        outcome = trial.outcome
        print(f"push: {outcome.value if outcome else 'error'} under {args.closure.name} "
              f"(right: {trial.right.ending.value}, left: {trial.left.ending.value})")
        if not grasps:
            print("no grasp test: no push ended touching the object")
        for g in grasps:
            print("\n".join(describe(g)))
    errors = trial.status is Status.ERROR or any(g.status is Status.ERROR for g in grasps)
    return 1 if errors else 0


def cmd_render_grasp(args, design, scenario) -> int:
    """``render --grasp``: the push to the stop, the close and the compliant hold's weakest direction."""
    out = render_grasp(design, GraspObject(args.r, args.xc), args.output, scenario, grasp=grasp_options(args),
                       fps=args.fps, width=args.width, height=args.height, gl=args.gl, seconds=args.seconds)
    h = out.result.hold
    strength = "inf" if math.isinf(h.strength_min) else f"{h.strength_min:.2f}"
    print(f"{out.path}: {out.frames} frames; grasp after the {out.result.finger.value} finger's push "
          f"({out.result.push_ending.value}): rigid {h.verdict.value}, strength {strength} grip_torque/l")
    return 0
