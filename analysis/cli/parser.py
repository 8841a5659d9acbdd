"""The ``compliant-grasp`` command line: every subcommand, its arguments and their valid ranges.

Angles are given in degrees and lengths in link lengths. A bad argument exits
with status 2 and one line on stderr naming the argument and its valid range.
"""

from __future__ import annotations

import argparse
import math

from compliant_grasp.models.bounds import BOUNDS, Bound
from compliant_grasp.models import (
    SCAN_KINDS, ClosureReading, EngineScan, FingersOption, JamRule, Link1Policy, ParameterError, package_version,
)

from .grasp_commands import add_grasp_arguments
from .argparser import Parser as _Parser
from .grasp_study_commands import add_parser as add_grasp_study_parser
from .help_texts import BACKEND_HELP, EXIT_STATUS, FINGERS_HELP, LINK1_HELP, SWEEP_EXIT_STATUS
from .atlas_commands import add_parser as add_atlas_parser
from .sample_commands import add_parser as add_samples_parser

BACKENDS = ("analytic", "engine")


def _typed(kind, check, what):
    """An argparse type: convert with kind, then require check(value) (message names the range)."""

    def convert(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number; valid: {what}") from None
        if not check(value):
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: {what}")
        return value

    return convert


finite = _typed(float, math.isfinite, "a finite number")


angle_deg = _typed(float, lambda v: math.isfinite(v) and 0.0 <= v <= 90.0, "0 <= angle <= 90 deg")


positive = _typed(float, lambda v: math.isfinite(v) and v > 0.0, "a finite number > 0")


nonnegative = _typed(float, lambda v: math.isfinite(v) and v >= 0.0, "a finite number >= 0")


pixels = _typed(int, lambda v: 16 <= v <= 4096, "an integer 16 <= px <= 4096")


frames_per_s = _typed(float, lambda v: 1.0 <= v <= 120.0, "1 <= fps <= 120")


def _between(low, high, unit="", kind=float, open_low=False):
    text = f"{low:g} {'<' if open_low else '<='} value <= {high:g}{unit}"
    return _typed(kind, lambda v: math.isfinite(v) and (v > low if open_low else v >= low) and v <= high, text)


def _bounded(name: str, kind=float):
    """An argparse type for a quantity of the one table of bounds (``models.bounds.BOUNDS``)."""
    b = BOUNDS[name]
    return _typed(kind, b.holds, b.text())


radius = _bounded("r")
centre = _bounded("xc")
k_ratio = _bounded("k_ratio")
friction = _bounded("mu")
xc_step = _bounded("xc_step")
fast_speed = _bounded("fast_speed")
seconds = _between(0.1, 60.0, " s")


def _grid_step(text, base=1.0):
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    n = 90.0 / value if math.isfinite(value) and value > 0 else math.nan
    if not (math.isfinite(n) and value >= base and abs(n - round(n)) < 1e-9 and round(n) >= 2
            and abs(value / base - round(value / base)) < 1e-9):
        raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: a step of at least {base:g} deg, a multiple "
                                         f"of {base:g} that divides 90 into 2 or more parts")
    return value


def phi_step(text):
    return _grid_step(text, 1.0)


def report_phi_step(text):
    return _grid_step(text, 5.0)


def count(low, high):
    return _typed(int, lambda v: low <= v <= high, f"an integer {low} <= n <= {high}")


def _closure(text):
    if text.strip().startswith("beta_min="):
        try:
            b = float(text.split("=", 1)[1])
        except ValueError:
            b = math.nan
        if not (math.isfinite(b) and 0.0 <= b <= 90.0):
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: two_point, equator, beta_min=B "
                                             f"(0 <= B <= 90 deg), force")
    try:
        return ClosureReading.parse(text)
    except ParameterError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _choice_of(enum_cls, field):
    def convert(text):
        try:
            return enum_cls.parse(text)
        except ParameterError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    convert.__name__ = field
    return convert


def _add_design(p, *, xc=True, required=True):
    p.add_argument("--phi1", type=angle_deg, required=required, help="rest angle of link 1 [deg]")
    p.add_argument("--phi2", type=angle_deg, required=required, help="rest angle of link 2 relative to link 1 [deg]")
    p.add_argument("--k-ratio", type=k_ratio, default=1.0, help="stiffness ratio k1/k2, 1e-3..1e3 (default 1)")
    p.add_argument("--r", type=radius, required=required, help="object radius [l], 0.001..4")
    if xc:
        p.add_argument("--xc", type=centre, required=required,
                       help="object centre distance from the centreline [l], -10..10")
    p.add_argument("--mu", type=friction, default=2.0, help="friction coefficient, 0..10 (default 2)")
    _add_jam_rule(p)


def _add_jam_rule(p):
    p.add_argument("--jam-rule", type=_choice_of(JamRule, "jam_rule"), default=JamRule.SNAP,
                   help="where equilibrium is lost: snap (default: the finger jumps and the push goes on) | stop "
                        "(the push ends jammed)")


def _add_engine_impl(p):
    p.add_argument("--engine-impl", choices=("c", "mjwarp"), default="c",
                   help="the engine's implementation: c (default: MuJoCo's C engine) | mjwarp (MuJoCo Warp, float32, "
                        "on a GPU where there is one; needs the [warp] extra); stored and reported as its own backend")


def _add_readings(p):
    p.add_argument("--backend", choices=BACKENDS, default="analytic", help=BACKEND_HELP)
    _add_engine_impl(p)
    p.add_argument("--closure", type=_closure, default=ClosureReading(None),
                   help="two_point (default) | equator | beta_min=B (B in deg) | force (friction-cone closure of the "
                        "contacts and their mirror at the scenario's mu)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH,
                   help="push (default) | actuate")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help="independent (default) | common_stop")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _number_list(text, b):
    """One or more comma-separated numbers, each within bound b; an empty item is refused, never dropped."""
    valid = f"one or more numbers {b.text()}, comma-separated"
    items = text.split(",")
    if any(not v.strip() for v in items):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty item; valid: {valid}")
    try:
        values = tuple(float(v) for v in items)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers; valid: {valid}") from None
    if not all(b.holds(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: {valid}")
    return values


def _list_of(quantity, name="list"):
    def convert(text):
        return _number_list(text, quantity if isinstance(quantity, Bound) else BOUNDS[quantity])

    convert.__name__ = name
    return convert


k_ratios = _list_of("k_ratio", name="k_ratios")
radii = _list_of("r", name="radii")
frictions = _list_of(Bound(0.0, BOUNDS["mu"].high, open_low=True), name="frictions")  # a study's mu: > 0
speeds = _list_of("push_speed", name="speeds")
timesteps = _list_of("timestep", name="timesteps")


def _add_sweep_grid(p):
    _add_grid(p)
    p.add_argument("--link1-policy", choices=("push", "actuate", "both"), default="push",
                   help="push (default) | actuate | both (actuate runs only the trials with a link-1 first contact)")
    _add_jam_rule(p)


def _add_grid(p):
    p.add_argument("--phi-step", type=phi_step, default=5.0,
                   help="phi1, phi2 grid step [deg], 1..45, dividing 90 (default 5)")
    p.add_argument("--k-ratio", type=k_ratios, default=(0.1, 1.0, 10.0),
                   help="k1/k2 values, each 1e-3..1e3 (default 0.1,1,10)")
    p.add_argument("--r", type=radii, default=(0.1, 0.5, 0.9), help="object radii [l], each 0.001..4 (default 0.1,0.5,0.9)")
    p.add_argument("--mu", type=friction, default=2.0, help="friction coefficient, 0..10 (default 2)")
    p.add_argument("--xc-step", type=xc_step, default=0.01, help="xc scan step [l], 0.001..0.5 (default 0.01)")


def _add_engine_scan(p):
    p.add_argument("--engine-scan", choices=SCAN_KINDS, default=EngineScan().kind,
                   help="the engine's xc scans: 'multi' runs each at --fast-speed, then again at the certified push "
                        "speed (0.1 l/s) where it decides (problem.md section 7.8); 'single' runs every trial at "
                        "0.1 l/s (default single: the reference)")
    _add_fast_speed(p)


def _add_fast_speed(p):
    p.add_argument("--fast-speed", type=fast_speed, default=EngineScan().fast_speed,
                   help=f"the multi-fidelity scan's fast push speed [l/s], 0.01..2 (default {EngineScan().fast_speed:g})")


def _add_executor(p):
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local (default): solve in this process | ray: solve as Ray tasks (needs the [cluster] extra)")
    p.add_argument("--ray-address", default=None,
                   help="an existing Ray cluster's address (e.g. auto); default: start a local Ray instance")
    p.add_argument("--ray-cpus", type=_typed(int, lambda v: v >= 1, "an integer >= 1"), default=None,
                   help="CPUs of the local Ray instance (default: all)")
    p.add_argument("--ray-task-trials", type=_typed(int, lambda v: v >= 1, "an integer >= 1"), default=512,
                   help="trials per Ray task (default 512)")
    p.add_argument("--ray-task-cpus", type=_between(0.0, 1024.0, open_low=True), default=1.0,
                   help="CPUs each Ray task reserves (default 1; the engine batch uses all of its node's threads)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="compliant-grasp", description="compliant-grasp: the compliant grasper's analytic solver against MuJoCo",
                     epilog=EXIT_STATUS)
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("model", help="write the MJCF model of one trial")
    _add_design(p)
    p.add_argument("-o", "--output", required=True, help="output .xml path (a scene.xml is written beside it)")

    p = sub.add_parser("trial", help="run one trial (both fingers) with one backend")
    _add_design(p)
    _add_readings(p)
    add_grasp_arguments(p)

    p = sub.add_parser("xcmax", help="scan xc from outside in for the workspace (xc)max of one design")
    _add_design(p, xc=False)
    _add_readings(p)

    for name, text in (("sweep", "run the paper's design grid and store every trial"),
                       ("validate", "the main job: sweep both backends, then the report and videos"),
                       ("report", "write the HTML report from the store")):
        p = sub.add_parser(name, help=text)
        if name == "sweep":
            p.add_argument("--backend", choices=BACKENDS + ("both",), default="both", help=BACKEND_HELP + " | both")
            _add_engine_impl(p)
            _add_sweep_grid(p)
        if name != "sweep":
            _add_engine_impl(p)
        if name != "report":
            _add_executor(p)
        p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
        _add_engine_scan(p)
        if name != "sweep":
            p.add_argument("-o", "--output", default="report", help="output folder of index.html and its figures")
            p.add_argument("--quick", action="store_true", help="a coarser grid, labelled as such")
            if name == "validate":
                p.add_argument("--grasp", action="store_true", help="also run the grasp study on the 15-deg grid "
                               "(hours on 2 cores; --quick always runs its one-scan grasp study)")
        if name == "report":
            p.add_argument("--phi-step", type=report_phi_step, default=None,
                           help="report on this phi sub-grid [deg] of the paper's grid, 5..45, a multiple of 5 dividing 90 "
                                "(labelled as a sub-grid)")
            p.add_argument("--videos", action="store_true", help="also render the sample videos into the report")

    sub.choices["sweep"].epilog = SWEEP_EXIT_STATUS
    p = sub.add_parser("export", help="export the result store (paths left out)")
    p.add_argument("--format", choices=("csv",), default="csv", help="output format")
    p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
    p.add_argument("--backend", choices=BACKENDS, default=None, help="only this backend's rows")
    p.add_argument("-o", "--output", default="-", help="output file (default: stdout)")

    p = sub.add_parser("render", help="render a grasp video of an engine trial, the analytic finger as a ghost")
    _add_design(p, required=False)  # required unless --gallery: checked in cmd_render
    p.add_argument("-o", "--output", required=True, help="output .mp4 or .gif; with --gallery, a directory")
    p.add_argument("--gallery", action="store_true",
                   help="one video per outcome class of the paper's grid, the optimum, and a contact sheet")
    p.add_argument("--fps", type=frames_per_s, default=30.0, help="frames per second (default 30)")
    p.add_argument("--width", type=pixels, default=640, help="frame width [px] (default 640)")
    p.add_argument("--height", type=pixels, default=480, help="frame height [px] (default 480)")
    p.add_argument("--seconds", type=seconds, default=4.0, help="length of the push in the video [s], 0.1..60 (default 4)")
    p.add_argument("--gl", choices=("egl", "osmesa"), default=None,
                   help="headless OpenGL backend (default: MUJOCO_GL if egl or osmesa, else egl)")
    p.add_argument("--no-ghost", action="store_true", help="do not draw the analytic finger (skips the solver)")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH,
                   help=LINK1_HELP)
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help=FINGERS_HELP)
    add_grasp_arguments(p)

    p = sub.add_parser("optimum", help="the continuous design optimum per panel (analytic, confirmed in the engine)")
    p.add_argument("--k-ratio", type=k_ratios, default=(0.1, 1.0, 10.0),
                   help="k1/k2 values, each 1e-3..1e3 (default 0.1,1,10)")
    p.add_argument("--r", type=radii, default=(0.1, 0.5, 0.9), help="object radii [l], each 0.001..4 (default 0.1,0.5,0.9)")
    p.add_argument("--mu", type=friction, default=2.0, help="friction coefficient, 0..10 (default 2)")
    p.add_argument("--closure", type=_closure, action="append", default=None,
                   help="closure reading, repeatable (default: two_point and equator)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH,
                   help=LINK1_HELP)
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help=FINGERS_HELP)
    p.add_argument("--grid-step", type=phi_step, default=5.0, help="first grid step [deg], 1..45, dividing 90 (default 5)")
    p.add_argument("--margin-deg", type=_between(0.0, 30.0, " deg"), default=0.0,
                   help="keep phi1, phi2 >= this [deg], away from the degenerate edges (default 0)")
    p.add_argument("--no-engine", action="store_true",
                   help="skip the engine confirmation (otherwise run for the first closure reading)")
    p.add_argument("-o", "--output", default="results/optimum.json", help="JSON output (the report reads it)")

    p = sub.add_parser("sensitivity", help="engine-setting sensitivity on a validation subset, against the analytic solver")
    p.add_argument("--subset", choices=("small", "wide"), default="small",
                   help="small (default: 6 designs x k1/k2 0.1,1 x r/l 0.5,0.9, windowed scans) | wide "
                        "(40 designs x 2 k x 3 r, full scans: a cluster's job)")
    p.add_argument("--design", choices=("oat", "factorial"), default="oat",
                   help="oat (default: one factor at a time, 13 settings) | factorial (1728 settings)")
    p.add_argument("--setting", action="append", default=None, help="run only this setting (repeatable), e.g. baseline")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help=FINGERS_HELP)
    p.add_argument("--threads", type=count(0, 1024), default=0,
                   help="engine batch threads (default 0: all CPUs)")
    p.add_argument("--store", default="results/sensitivity.sqlite",
                   help="SQLite result store (default: its own, so that no setting reloads the main sweep's rows)")
    p.add_argument("-o", "--output", default="results/sensitivity.json", help="JSON output (the report reads it)")

    p = sub.add_parser("study", help="the friction study or the width-normalised workspace (analytic, via the store); "
                                     "engines: MJWarp against the C engine and the analytic solver (stored sweeps); "
                                     "close: the analytic close against the engine's (stored grasp tests)")
    p.add_argument("which", choices=("friction", "width", "engines", "close"),
                   help="friction: (xc)max against mu | width: (xc)max per unit rest width of the grasper | engines: "
                        "MJWarp against C and the analytic solver | close: the analytic close from each stored engine "
                        "grasp test's start, against the engine's closed state (--store: the grasp study's)")
    p.add_argument("--xc-step", type=xc_step, default=0.01, help="engines: the sweeps' xc step [l] (default 0.01)")
    p.add_argument("--k-ratio", type=k_ratios, default=(0.1, 1.0, 10.0), help="engines: k1/k2 values (default 0.1,1,10)")
    p.add_argument("--r", type=radii, default=(0.1, 0.5, 0.9), help="engines: object radii [l] (default 0.1,0.5,0.9)")
    p.add_argument("--phi-step", type=phi_step, default=10.0,
                   help="phi1, phi2 grid step [deg], 1..45, dividing 90 (default 10)")
    p.add_argument("--mu", type=frictions, default=(0.2, 0.5, 1.0, 2.0),
                   help="friction: the mu values, each 0 < mu <= 10 (default 0.2,0.5,1,2; the reference 2 is always added)")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help=FINGERS_HELP)
    p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
    p.add_argument("-o", "--output", default=None, help="JSON output (default results/<which>.json)")

    p = sub.add_parser("bench", help="print performance figures")
    p.add_argument("--what", choices=("analytic", "engine", "scan"), required=True,
                   help="analytic: the analytic sweep's trials per second against the kernel's own on the grid "
                        "flags' trials; engine: simulation steps per second; scan: the engine's single-speed and "
                        "multi-fidelity scans over the grid given by the grid flags")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_engine_impl(p)
    p.add_argument("--batch", type=count(1, 65536), default=None,
                   help="engine on mjwarp: worlds stepped together (default: 512 on the CPU, 2048 on a GPU)")
    _add_grid(p)
    _add_fast_speed(p)
    p.add_argument("--workers", type=count(1, 256), default=None, help="analytic: processes, 1..256 (default: the CPU count)")
    p.add_argument("--certify", action="store_true",
                   help="analytic: also rerun the grid at half the step and report what changes")
    p.add_argument("--repeats", type=count(1, 100), default=3,
                   help="engine: times (a) raw and (b) sweep are measured, alternately; medians are printed (default 3)")

    p = sub.add_parser("convergence", help="engine quasi-staticity: halve push speed and time step on fixed trials")
    p.add_argument("--levels", type=count(2, 8), default=5,
                   help="levels of the speed sequence from 0.8 l/s (default 5; the time step gets one fewer, from 0.005 s)")
    p.add_argument("-o", "--output", default=None, help="also plot th1, th2 per level to this .png")
    p.add_argument("--grid-step", type=phi_step, default=None,
                   help="instead: certify push speed and time step on a sub-grid of this phi step [deg] (whole xc scans)")
    p.add_argument("--speeds", type=speeds, default=(0.2, 0.1, 0.05),
                   help="with --grid-step: push speeds [l/s], fastest first (default 0.2,0.1,0.05)")
    p.add_argument("--timesteps", type=timesteps, default=None,
                   help="with --grid-step: time steps [s], coarsest first; the speeds are halved at the first, "
                        "these at the chosen speed (default: the engine's time step only)")
    p.add_argument("--store-dir", default="results/speed_certificate",
                   help="with --grid-step: folder of the per-setting stores (reruns resume)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_samples_parser(sub)
    add_grasp_study_parser(sub, _add_grid, count)
    add_atlas_parser(sub, count)
    return parser

