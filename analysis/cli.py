"""The ``compliant-grasp`` command: parse, call one library function, print.

Angles are given in degrees and lengths in link lengths. Bad arguments exit
with status 2 and a one-line message on stderr; library errors
(:class:`ParameterError`) are reported the same way.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from compliant_grasp.models import (
    ClosureReading, CompliantGraspError, FingerDesign, FingersOption, GraspObject, Link1Policy,
    NotBuiltError, ParameterError, Scenario, SweepGrid,
)

BACKENDS = ("analytic", "engine")


class _Parser(argparse.ArgumentParser):
    """argparse that prints a single line and exits 2 on a bad argument."""

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def _typed(kind, check, what):
    """An argparse type: convert with kind, then require check(value) (message names the range)."""

    def convert(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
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


def _closure(text):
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
    p.add_argument("--k-ratio", type=positive, default=1.0, help="stiffness ratio k1/k2 (default 1)")
    p.add_argument("--r", type=positive, required=required, help="object radius [l]")
    if xc:
        p.add_argument("--xc", type=finite, required=required, help="object centre distance from the centreline [l]")
    p.add_argument("--mu", type=nonnegative, default=2.0, help="friction coefficient (default 2)")


def _add_readings(p):
    p.add_argument("--backend", choices=BACKENDS, default="analytic")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None),
                   help="two_point (default) | equator | beta_min=B (B in deg)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH,
                   help="push (default) | actuate")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT,
                   help="independent (default) | common_stop")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _number_list(text):
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} is out of range; valid: one or more numbers > 0")
    return values


def _add_sweep_grid(p):
    p.add_argument("--phi-step", type=positive, default=5.0, help="phi1, phi2 grid step [deg] dividing 90 (default 5)")
    p.add_argument("--k-ratio", type=_number_list, default=(0.1, 1.0, 10.0), help="k1/k2 values (default 0.1,1,10)")
    p.add_argument("--r", type=_number_list, default=(0.1, 0.5, 0.9), help="object radii [l] (default 0.1,0.5,0.9)")
    p.add_argument("--mu", type=nonnegative, default=2.0, help="friction coefficient (default 2)")
    p.add_argument("--xc-step", type=positive, default=0.01, help="xc scan step [l] (default 0.01)")
    p.add_argument("--link1-policy", choices=("push", "actuate", "both"), default="push",
                   help="push (default) | actuate | both (actuate runs only the trials with a link-1 first contact)")


def _add_executor(p):
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local (default): solve in this process | ray: solve as Ray tasks (needs the [cluster] extra)")
    p.add_argument("--ray-address", default=None,
                   help="an existing Ray cluster's address (e.g. auto); default: start a local Ray instance")
    p.add_argument("--ray-cpus", type=_typed(int, lambda v: v >= 1, "an integer >= 1"), default=None,
                   help="CPUs of the local Ray instance (default: all)")
    p.add_argument("--ray-task-trials", type=_typed(int, lambda v: v >= 1, "an integer >= 1"), default=512,
                   help="trials per Ray task (default 512)")
    p.add_argument("--ray-task-cpus", type=positive, default=1.0,
                   help="CPUs each Ray task reserves (default 1; the engine batch uses all of its node's threads)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="compliant-grasp", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("model", help="write the MJCF model of one trial")
    _add_design(p)
    p.add_argument("-o", "--output", required=True, help="output .xml path (a scene.xml is written beside it)")

    p = sub.add_parser("trial", help="run one trial (both fingers) with one backend")
    _add_design(p)
    _add_readings(p)

    p = sub.add_parser("xcmax", help="scan xc from outside in for the workspace (xc)max of one design")
    _add_design(p, xc=False)
    _add_readings(p)

    for name, text in (("sweep", "run the paper's design grid and store every trial"),
                       ("validate", "the main job: sweep both backends, then the report and videos"),
                       ("report", "write the HTML report from the store")):
        p = sub.add_parser(name, help=text)
        if name == "sweep":
            p.add_argument("--backend", choices=BACKENDS + ("both",), default="both")
            _add_sweep_grid(p)
            _add_executor(p)
        p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
        if name != "sweep":
            p.add_argument("-o", "--output", default="report", help="output directory")
            p.add_argument("--quick", action="store_true", help="a coarser grid, labelled as such")
        if name == "report":
            p.add_argument("--phi-step", type=positive, default=None,
                           help="report on this phi sub-grid [deg] of the paper's grid (labelled as a sub-grid)")
            p.add_argument("--videos", action="store_true", help="also render the sample videos into the report")

    p = sub.add_parser("export", help="export the result store (paths left out)")
    p.add_argument("--format", choices=("csv",), default="csv")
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
    p.add_argument("--seconds", type=positive, default=4.0, help="length of the push in the video [s] (default 4)")
    p.add_argument("--gl", choices=("egl", "osmesa"), default=None,
                   help="headless OpenGL backend (default: MUJOCO_GL if egl or osmesa, else egl)")
    p.add_argument("--no-ghost", action="store_true", help="do not draw the analytic finger (skips the solver)")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH)
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT)

    p = sub.add_parser("optimum", help="the continuous design optimum per panel (analytic, confirmed in the engine)")
    p.add_argument("--k-ratio", type=_number_list, default=(0.1, 1.0, 10.0), help="k1/k2 values (default 0.1,1,10)")
    p.add_argument("--r", type=_number_list, default=(0.1, 0.5, 0.9), help="object radii [l] (default 0.1,0.5,0.9)")
    p.add_argument("--mu", type=nonnegative, default=2.0, help="friction coefficient (default 2)")
    p.add_argument("--closure", type=_closure, action="append", default=None,
                   help="closure reading, repeatable (default: two_point and equator)")
    p.add_argument("--link1-policy", type=_choice_of(Link1Policy, "link1_policy"), default=Link1Policy.PUSH)
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT)
    p.add_argument("--grid-step", type=positive, default=5.0, help="first grid step [deg] dividing 90 (default 5)")
    p.add_argument("--margin-deg", type=nonnegative, default=0.0,
                   help="keep phi1, phi2 >= this [deg], away from the degenerate edges (default 0)")
    p.add_argument("--no-engine", action="store_true",
                   help="skip the engine confirmation (otherwise run for the first closure reading)")
    p.add_argument("-o", "--output", default="results/optimum.json", help="JSON output (the report reads it)")

    p = sub.add_parser("sensitivity", help="engine-setting sensitivity on a validation subset, against the analytic solver")
    p.add_argument("--subset", choices=("small", "issue"), default="small",
                   help="small (default: 6 designs x k1/k2 0.1,1 x r/l 0.5,0.9, windowed scans) | issue "
                        "(40 designs x 2 k x 3 r, full scans: a cluster's job)")
    p.add_argument("--design", choices=("oat", "factorial"), default="oat",
                   help="oat (default: one factor at a time, 13 settings) | factorial (1728 settings)")
    p.add_argument("--setting", action="append", default=None, help="run only this setting (repeatable), e.g. baseline")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT)
    p.add_argument("--threads", type=_typed(int, lambda v: v >= 0, "an integer >= 0"), default=0,
                   help="engine batch threads (default 0: all CPUs)")
    p.add_argument("--store", default="results/sensitivity.sqlite",
                   help="SQLite result store (default: its own, so that no setting reloads the main sweep's rows)")
    p.add_argument("-o", "--output", default="results/sensitivity.json", help="JSON output (the report reads it)")

    p = sub.add_parser("study", help="the friction study or the width-normalised workspace (analytic, via the store)")
    p.add_argument("which", choices=("friction", "width"))
    p.add_argument("--phi-step", type=positive, default=10.0, help="phi1, phi2 grid step [deg] dividing 90 (default 10)")
    p.add_argument("--mu", type=_number_list, default=(0.2, 0.5, 1.0, 2.0),
                   help="friction: the mu values (default 0.2,0.5,1,2; the reference 2 is always added)")
    p.add_argument("--closure", type=_closure, default=ClosureReading(None), help="closure reading (default two_point)")
    p.add_argument("--fingers", type=_choice_of(FingersOption, "fingers"), default=FingersOption.INDEPENDENT)
    p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
    p.add_argument("-o", "--output", default=None, help="JSON output (default results/<which>.json)")

    p = sub.add_parser("bench", help="print performance figures")
    p.add_argument("--what", choices=("analytic", "engine"), required=True)
    p.add_argument("--json", action="store_true")
    p.add_argument("--workers", type=int, default=None, help="analytic: processes (default: the CPU count)")
    p.add_argument("--certify", action="store_true",
                   help="analytic: also rerun the grid at half the step and report what changes")
    p.add_argument("--repeats", type=int, default=3,
                   help="engine: times (a) raw and (b) sweep are measured, alternately; medians are printed (default 3)")

    p = sub.add_parser("convergence", help="engine quasi-staticity: halve push speed and time step on fixed trials")
    p.add_argument("--levels", type=int, default=5,
                   help="levels of the speed sequence from 0.8 l/s (default 5; the time step gets one fewer, from 0.005 s)")
    p.add_argument("-o", "--output", default=None, help="also plot th1, th2 per level to this .png")
    p.add_argument("--grid-step", type=float, default=None,
                   help="instead: certify push speed and time step on a sub-grid of this phi step [deg] (whole xc scans)")
    p.add_argument("--speeds", type=_number_list, default=(0.2, 0.1, 0.05),
                   help="with --grid-step: push speeds [l/s], fastest first (default 0.2,0.1,0.05)")
    p.add_argument("--timesteps", type=_number_list, default=None,
                   help="with --grid-step: time steps [s], coarsest first; the speeds are halved at the first, "
                        "these at the chosen speed (default: the engine's time step only)")
    p.add_argument("--store-dir", default="results/speed_certificate",
                   help="with --grid-step: folder of the per-setting stores (reruns resume)")
    p.add_argument("--json", action="store_true")
    return parser


def _params(args):
    design = FingerDesign(args.phi1, args.phi2, args.k_ratio)
    scenario = Scenario(mu=args.mu, link1_policy=getattr(args, "link1_policy", Link1Policy.PUSH))
    return design, scenario


def _print(obj, as_json):
    if as_json:
        print(json.dumps(obj, indent=None, default=str))
    else:
        for key, value in obj.items():
            print(f"{key}: {value}")


def cmd_model(args):
    from compliant_grasp.models.mjcf import write_model

    design, scenario = _params(args)
    paths = write_model(design, GraspObject(args.r, args.xc), scenario, path=args.output)
    for path in paths:
        print(path)


def _backend(name):
    """The backend module: both expose run_trial(...) and xc_max(...) with the same signature."""
    import importlib

    module = "compliant_grasp.analysis.solver" if name == "analytic" else "compliant_grasp.sim"
    try:
        backend = importlib.import_module(module)
    except ModuleNotFoundError as e:
        raise NotBuiltError(f"the {name} backend is not built yet ({e})") from None
    for fn in ("run_trial", "xc_max"):
        if not hasattr(backend, fn):
            raise NotBuiltError(f"the {name} backend has no {fn} yet")
    return backend


def cmd_trial(args):
    design, scenario = _params(args)
    result = _backend(args.backend).run_trial(
        design, GraspObject(args.r, args.xc), scenario, reading=args.closure, fingers=args.fingers)
    _print(result.to_json(), args.json)
    return 0 if result.status.value == "ok" else 1


def cmd_xcmax(args):
    design, scenario = _params(args)
    scan = _backend(args.backend).xc_max(design, args.r, scenario, reading=args.closure, fingers=args.fingers)
    out = {
        "backend": args.backend,
        "xc_max": scan.xc_max,
        "outcome_beyond": scan.outcome_beyond.value if scan.outcome_beyond is not None else None,
        "closure": args.closure.name, "link1_policy": scenario.link1_policy.value, "fingers": args.fingers.value,
        "trials": len(scan.xcs),
    }
    _print(out, args.json)


def cmd_render(args):
    """Render one trial, or the gallery; the GL backend is chosen inside, before MuJoCo's renderer binds it."""
    from compliant_grasp.videos import render_gallery, render_trial

    kw = dict(fps=args.fps, width=args.width, height=args.height, seconds=args.seconds, gl=args.gl,
              ghost=not args.no_ghost)
    if args.gallery:
        scenario = Scenario(mu=args.mu, link1_policy=args.link1_policy)
        gallery = render_gallery(args.output, scenario, reading=args.closure, fingers=args.fingers, **kw)
        for entry in gallery.entries:
            print(entry.line())
        print(f"contact sheet: {gallery.sheet}")
        if gallery.missing:
            print(f"no example found for: {', '.join(c.value for c in gallery.missing)}")
        return 0
    missing = [f"--{n.replace('_', '-')}" for n in ("phi1", "phi2", "r", "xc") if getattr(args, n) is None]
    if missing:
        raise ParameterError(f"{', '.join(missing)} required unless --gallery is given")
    design, scenario = _params(args)
    out = render_trial(design, GraspObject(args.r, args.xc), args.output, scenario, reading=args.closure,
                       fingers=args.fingers, **kw)
    print(f"{out.path}: {out.frames} frames {out.width}x{out.height} at {out.fps:g} fps in {out.seconds:.1f} s; "
          f"engine {out.engine_outcome.value if out.engine_outcome else 'error'}, "
          f"analytic {out.analytic_outcome.value if out.analytic_outcome else '-'}")
    return 0


def _not_built(args):
    raise NotBuiltError(f"'{args.command}' is part of the command-line contract but is not built yet")


def cmd_sweep(args):
    from compliant_grasp.analysis.executors import make_executor
    from compliant_grasp.analysis.validate import run_sweeps
    from compliant_grasp.models import SweepGrid

    grid = SweepGrid(args.phi_step, args.k_ratio, args.r, args.mu, args.xc_step)
    backends = BACKENDS if args.backend == "both" else (args.backend,)
    policies = ("push", "actuate") if args.link1_policy == "both" else (args.link1_policy,)
    with make_executor(args.executor, args.ray_address, args.ray_cpus, args.ray_task_trials,
                       args.ray_task_cpus) as executor:
        summaries = run_sweeps(grid, backends, policies, args.store, executor=executor)
        sys.stderr.write(executor.line() + "\n")
    return 1 if any(s.errors for s in summaries) else 0


def cmd_report(args):
    from compliant_grasp.analysis.validate import PAPER_GRID, QUICK_GRID, report_videos, write_report
    from compliant_grasp.models import SweepGrid

    base = QUICK_GRID if args.quick else PAPER_GRID
    grid = base if args.phi_step is None else SweepGrid(args.phi_step, base.k_ratios, base.radii, base.mu, base.xc_step)
    videos = report_videos(args.store, args.output, grid, sys.stderr) if args.videos else None
    print(write_report(args.store, args.output, summaries=(), videos=videos, grid=grid))


def cmd_validate(args):
    from compliant_grasp.analysis.validate import validate

    print(validate(args.store, args.output, quick=args.quick))


def cmd_export(args):
    from compliant_grasp.analysis.store import ResultStore

    with ResultStore(args.store) as store:
        if args.output == "-":
            n = store.export_csv(sys.stdout, args.backend)
        else:
            with open(args.output, "w", newline="") as f:
                n = store.export_csv(f, args.backend)
    sys.stderr.write(f"{n} rows exported\n")


def _bench_engine(args):
    from compliant_grasp.sim.bench import bench

    _print(bench(repeats=args.repeats), args.json)


def _bench_analytic(args):
    from compliant_grasp.analysis.bench import bench

    _print(bench(workers=args.workers, certify=args.certify), args.json)


def cmd_bench(args):
    """Dispatch on --what; each backend's bench prints its own figures."""
    handlers = {"engine": _bench_engine, "analytic": _bench_analytic}
    if args.what not in handlers:
        raise NotBuiltError(f"bench --what {args.what} is not built yet")
    return handlers[args.what](args)


def cmd_convergence(args):
    if args.grid_step is not None:
        return _speed_certificate(args)
    from compliant_grasp.sim.convergence import plot, study

    result = study(levels=args.levels)
    if args.output:
        plot(result, args.output)
    if args.json:
        print(json.dumps(result))
        return
    for key, seq in result["levels"].items():
        print(f"halving {key}:")
        for lv in seq:
            cells = "  ".join(f"{o}({a:+.2f},{b:+.2f})" for o, a, b in lv["rows"])
            print(f"  {lv['name']:>10}: {cells}")
        for v in result["verdict"][key]:
            print(f"  {v['from']} -> {v['to']}: outcomes equal {v['outcomes_equal']}, "
                  f"max angle change {v['max_angle_change_deg']:.3f} deg, converged {v['converged']}")
    chosen, defaults = result["chosen"], result["defaults"]
    print(f"chosen: push_speed {chosen['push_speed']:g} l/s, timestep {chosen['timestep']:g} s "
          f"(halved at {chosen['timestep_at_push_speed']:g} l/s) "
          f"(the defaults: {defaults['push_speed']:g} l/s, {defaults['timestep']:g} s)")


def _speed_certificate(args):
    from compliant_grasp.analysis.speed_certificate import certify_settings

    if len(args.speeds) < 2:
        raise ParameterError(f"--speeds={args.speeds!r} is out of range; valid: two or more speeds > 0 [l/s]")
    timesteps = list(args.timesteps) if args.timesteps else None
    if timesteps and any(not 0.0 < dt <= 0.1 for dt in timesteps):
        raise ParameterError(f"--timesteps={args.timesteps!r} is out of range; valid: time steps 0 < dt <= 0.1 s")
    result = certify_settings(SweepGrid(phi_step_deg=args.grid_step), list(args.speeds), args.store_dir, timesteps)
    (Path(args.store_dir) / "certificate.json").write_text(json.dumps(result, indent=1))  # the report shows it
    if args.json:
        print(json.dumps(result))
        return
    for p in result["pairs"]:
        (v0, dt0), (v1, dt1) = p["from"], p["to"]
        print(f"{p['halved']} ({v0:g} l/s, {dt0:g} s) -> ({v1:g} l/s, {dt1:g} s) on {p['cells']} cells: "
              f"(xc)max changed in {p['changed']}, "
              f"by more than one xc step in {p['changed_beyond_one_step']} (largest {p['max_change']:.2f} l): "
              f"{'certified' if p['certified'] else 'not certified'}; off the degenerate edges "
              f"{p['changed_beyond_one_step_off_degenerate_edge']} of {p['cells_off_degenerate_edge']} cells beyond one "
              f"step: {'certified' if p['certified_off_degenerate_edge'] else 'not certified'}")
    print(f"chosen push speed: {result['chosen_speed']:g} l/s; off the degenerate edges: "
          f"{result['chosen_speed_off_degenerate_edge']:g} l/s")


def cmd_optimum(args):
    from compliant_grasp.analysis.optimum import DEFAULT_READINGS, OptimumSettings, optimum_study, write_studies

    scenario = Scenario(mu=args.mu, link1_policy=args.link1_policy)
    settings = OptimumSettings(grid_step_deg=args.grid_step, margin_deg=args.margin_deg)
    # the engine confirms the first reading's optima only: a few hundred engine trials per reading
    studies = [optimum_study(args.k_ratio, args.r, scenario, reading, args.fingers, settings,
                             not args.no_engine and i == 0)
               for i, reading in enumerate(args.closure or DEFAULT_READINGS)]
    write_studies(studies, args.output)
    for st in studies:
        for p in st.panels:
            eng = (p.engine or {}).get("continuous", {}).get("xc_max")
            print(f"{st.reading} k1/k2={p.k_ratio:g} r/l={p.r:g}: optimum ({p.continuous[0]:.1f}, "
                  f"{p.continuous[1]:.1f}) deg, (xc)max {p.continuous[2]:.3f} (engine {eng}); "
                  f"paper (25, 45): {p.paper[0]:.2f}; sweet spot {p.sweet.designs} designs")
    print(args.output)


def cmd_sensitivity(args):
    from compliant_grasp.analysis.sensitivity import SUBSETS, sensitivity
    from compliant_grasp.analysis.store import ResultStore
    from compliant_grasp.analysis.studies import write_json

    with ResultStore(args.store) as store:
        study = sensitivity(store, SUBSETS[args.subset], args.design, args.closure, args.fingers, args.setting,
                            args.threads)
    write_json(study, args.output)
    for r in study.ranked():
        print(f"{r.name}: agreement {r.agreement}, (xc)max error median {r.xc_error_median} worst {r.xc_error_worst}, "
              f"creep {r.creep_median}, overshoot {r.overshoot_deg_worst} deg, {r.steps_per_trial} substeps/trial")
    print(f"recommended: {study.recommended} ({study.why}); {study.wall_s:.0f} s")
    print(args.output)


def cmd_study(args):
    from compliant_grasp.analysis.store import ResultStore
    from compliant_grasp.analysis.studies import friction_study, width_study, write_json
    from compliant_grasp.models import SweepGrid

    grid = SweepGrid(phi_step_deg=args.phi_step)
    with ResultStore(args.store) as store:
        if args.which == "friction":
            study = friction_study(store, grid, args.mu, args.closure, args.fingers)
        else:
            study = width_study(store, grid, args.closure, args.fingers)
    out = args.output or f"results/{args.which}.json"
    write_json(study, out)
    print(out)


COMMANDS = {
    "sensitivity": cmd_sensitivity,
    "study": cmd_study,
    "optimum": cmd_optimum,
    "bench": cmd_bench,
    "convergence": cmd_convergence,
    "sweep": cmd_sweep,
    "report": cmd_report,
    "validate": cmd_validate,
    "export": cmd_export,
    "model": cmd_model,
    "trial": cmd_trial,
    "xcmax": cmd_xcmax,
    "render": cmd_render,
}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if None not in (getattr(args, "phi1", None), getattr(args, "phi2", None)):
            _params(args)  # validate the design before any work, for every command
        rc = COMMANDS.get(args.command, _not_built)(args)
    except NotBuiltError as e:
        sys.stderr.write(f"compliant-grasp {args.command}: not built yet: {e}\n")
        return 3
    except ParameterError as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {e}\n")
        return 2
    except CompliantGraspError as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {e}\n")
        return 1
    return rc or 0


if __name__ == "__main__":
    raise SystemExit(main())
