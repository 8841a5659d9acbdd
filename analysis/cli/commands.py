"""The solving and reporting subcommands: each parses nothing, calls one library function and prints."""

from __future__ import annotations

import json
import sys
import time

from compliant_grasp import sim
from pathlib import Path

from compliant_grasp.analysis.jobs import report_videos, run_sweeps, validate
from compliant_grasp.analysis.report import build_report
from compliant_grasp.analysis.runs import backend_module, make_executor
from compliant_grasp.analysis.store import ResultStore, StoreError, atomic_output
from compliant_grasp.models import (
    PAPER_GRID, QUICK_GRID, EngineScan, FingerDesign, GraspObject, JamRule, Link1Policy, ParameterError, Scenario,
    Status, SweepGrid,
)
from compliant_grasp.models.mjcf import write_model
from compliant_grasp.videos import render_gallery, render_trial

from .grasp_commands import cmd_render_grasp, cmd_trial_grasp
from .parser import BACKENDS
from .tables import trial_text, xcmax_text

def _params(args):
    design = FingerDesign(args.phi1, args.phi2, args.k_ratio)
    scenario = Scenario(mu=args.mu, link1_policy=getattr(args, "link1_policy", Link1Policy.PUSH),
                        jam_rule=getattr(args, "jam_rule", JamRule.SNAP))
    return design, scenario


def _engine_scan(args) -> EngineScan:
    return EngineScan(args.engine_scan, args.fast_speed)


def _print(obj, as_json):
    if as_json:
        print(json.dumps(obj, indent=None, default=str))
    else:
        for key, value in obj.items():
            print(f"{key}: {value}")


def cmd_model(args):

    design, scenario = _params(args)
    paths = write_model(design, GraspObject(args.r, args.xc), scenario, path=args.output)
    for path in paths:
        print(path)


_backend = backend_module  # the module of a --backend name (and the engine's --engine-impl): all take the same arguments


def cmd_trial(args):
    design, scenario = _params(args)
    if getattr(args, "grasp", False):
        return cmd_trial_grasp(args, design, scenario)
    result = _backend(args.backend, args.engine_impl).run_trial(
        design, GraspObject(args.r, args.xc), scenario, reading=args.closure, fingers=args.fingers)
    print(json.dumps(result.to_json(), default=str) if args.json else trial_text(result))
    return 0 if result.status is Status.OK else 1


def cmd_xcmax(args):
    design, scenario = _params(args)
    backend = _backend(args.backend, args.engine_impl)
    extra = {"progress": _scan_progress(sys.stderr)} if args.backend == sim.BACKEND else {}
    scan = backend.xc_max(design, args.r, scenario, reading=args.closure, fingers=args.fingers, **extra)
    out = {
        "backend": backend.BACKEND,
        "xc_max": scan.xc_max,
        "outcome_beyond": scan.outcome_beyond.value if scan.outcome_beyond is not None else None,
        "closure": args.closure.name, "link1_policy": scenario.link1_policy.value, "fingers": args.fingers.value,
        "trials": len(scan.xcs),
    }
    print(json.dumps(out) if args.json else xcmax_text(out))


def _scan_progress(stream):
    """The engine scan's progress on stream: a line per batch of xc values (the scan stops at its first success)."""
    start = time.monotonic()

    def report(done: int, total: int) -> None:
        stream.write(f"xcmax (engine): {done} of at most {total} xc values, {time.monotonic() - start:.0f} s\n")
        stream.flush()

    return report


def cmd_render(args):
    """Render one trial, or the gallery; the GL backend is chosen inside, before MuJoCo's renderer binds it."""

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
    if args.grasp:
        return cmd_render_grasp(args, design, scenario)
    out = render_trial(design, GraspObject(args.r, args.xc), args.output, scenario, reading=args.closure,
                       fingers=args.fingers, **kw)
    print(f"{out.path}: {out.frames} frames {out.width}x{out.height} at {out.fps:g} fps in {out.seconds:.1f} s; "
          f"engine {out.engine_outcome.value if out.engine_outcome else 'error'}, "
          f"analytic {out.analytic_outcome.value if out.analytic_outcome else '-'}")
    return 0


def writable_store(path) -> None:
    """Refuse (StoreError, one line) a store path a writing command cannot use, before any work."""
    ResultStore(path).close()


def output_folder(path, what: str = "-o") -> Path:
    """A folder to write outputs into: it may not be an existing file; created if missing."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise StoreError(f"{what} {path}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _executor(args):
    """The executor the --executor and --ray-* options name (entered by the caller)."""
    return make_executor(args.executor, args.ray_address, args.ray_cpus, args.ray_task_trials, args.ray_task_cpus)


def cmd_sweep(args):

    writable_store(args.store)
    grid = SweepGrid(args.phi_step, args.k_ratio, args.r, args.mu, args.xc_step)
    backends = BACKENDS if args.backend == "both" else (args.backend,)
    policies = ("push", "actuate") if args.link1_policy == "both" else (args.link1_policy,)
    with _executor(args) as executor:
        summaries = run_sweeps(grid, backends, policies, args.store, executor=executor, jam_rule=args.jam_rule,
                               engine_scan=_engine_scan(args), engine_impl=args.engine_impl)
        sys.stderr.write(executor.line() + "\n")
    return 1 if any(s.failed for s in summaries) else 0  # follows what the store holds (see sweep --help)


def cmd_report(args):

    base = QUICK_GRID if args.quick else PAPER_GRID
    grid = base if args.phi_step is None else SweepGrid(args.phi_step, base.k_ratios, base.radii, base.mu, base.xc_step)
    ResultStore(args.store, readonly=True).close()  # a read command: never creates or changes a store
    output_folder(args.output)
    videos = report_videos(args.store, args.output, grid, sys.stderr) if args.videos else None
    with ResultStore(args.store, readonly=True) as store:
        print(build_report(store, grid, args.output, summaries=(), videos=videos, engine_scan=_engine_scan(args),
                           engine_impl=args.engine_impl))


def cmd_validate(args):

    writable_store(args.store)
    output_folder(args.output)
    with _executor(args) as executor:
        print(validate(args.store, args.output, quick=args.quick, engine_scan=_engine_scan(args), executor=executor,
                       grasp=True if args.grasp else None, engine_impl=args.engine_impl))
        sys.stderr.write(executor.line() + "\n")


def cmd_export(args):

    with ResultStore(args.store, readonly=True) as store:
        if args.output == "-":
            n = store.export_csv(sys.stdout, args.backend)
        else:
            try:
                with atomic_output(args.output, "w", newline="") as f:
                    n = store.export_csv(f, args.backend)
            except OSError as e:  # a failed write or flush names no file: name the output
                raise OSError(e.errno, e.strerror or str(e), e.filename or str(args.output)) from None
    sys.stderr.write(f"{n} rows exported\n")
