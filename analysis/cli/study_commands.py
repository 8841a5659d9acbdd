"""The study and benchmark subcommands: each calls one library function and prints its figures."""

from __future__ import annotations

import json
from pathlib import Path

from compliant_grasp.analysis.report.figures import convergence_figure
from compliant_grasp.analysis.solver.bench import certify as analytic_certify
from compliant_grasp.analysis.studies.analytic_bench import bench_analytic
from compliant_grasp.analysis.store import ResultStore, write_text_atomic
from compliant_grasp.analysis.studies.close_compare import close_study
from compliant_grasp.analysis.studies.engine_settings import settings as sensitivity_settings
from compliant_grasp.analysis.studies.implementations import compare_implementations
from compliant_grasp.analysis.studies import (
    DEFAULT_READINGS, SUBSETS, OptimumSettings, bench_scan, certify_settings, friction_study, optimum_study,
    sensitivity, width_study, write_json, write_studies,
)
from compliant_grasp.models import EngineOptions, EngineScan, ParameterError, Scenario, SweepGrid
from compliant_grasp.sim import convergence as engine_convergence
from compliant_grasp.sim.bench import bench as engine_bench
from compliant_grasp.sim.mjwarp.bench import bench as mjwarp_bench

from .commands import _print

def _study_engines(args):
    grid = SweepGrid(phi_step_deg=args.phi_step, k_ratios=args.k_ratio, radii=args.r, xc_step=args.xc_step)
    with ResultStore(args.store, readonly=True) as store:
        study = compare_implementations(store, grid, args.closure, args.fingers)
    out = Path(args.output or "results/engines.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps(study, indent=1))
    print(out)


def _study_close(args):
    with ResultStore(args.store, readonly=True) as store:
        data, text = close_study(store)
    out = Path(args.output or "results/close.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, json.dumps(data, indent=1))
    print(text)
    print(out)


def _bench_engine(args):
    if args.engine_impl == "mjwarp":
        _print(mjwarp_bench(batch=args.batch), args.json)
        return
    _print(engine_bench(repeats=args.repeats), args.json)


def _bench_analytic(args):
    grid = SweepGrid(args.phi_step, args.k_ratio, args.r, args.mu, args.xc_step)
    result = bench_analytic(grid, workers=args.workers)
    if args.certify:
        result["certificate"] = analytic_certify(grid, workers=args.workers)
    _print(result, args.json)


def _bench_scan(args):
    grid = SweepGrid(args.phi_step, args.k_ratio, args.r, args.mu, args.xc_step)
    result = bench_scan(grid, EngineScan(fast_speed=args.fast_speed))
    if not args.json:
        differ = result.pop("cells_differing")
        _print(result, False)
        for d in differ:
            print(f"  differs: {d}")
        return
    _print(result, True)


def cmd_bench(args):
    """Dispatch on --what; each bench prints its own figures."""
    handlers = {"engine": _bench_engine, "analytic": _bench_analytic, "scan": _bench_scan}
    return handlers[args.what](args)


def cmd_convergence(args):
    if args.grid_step is not None:
        return _speed_certificate(args)

    result = engine_convergence.study(levels=args.levels)
    if args.output:
        convergence_figure(result, args.output)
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

    if len(args.speeds) < 2:
        raise ParameterError(f"--speeds={args.speeds!r} is out of range; valid: two or more speeds > 0 [l/s]")
    timesteps = list(args.timesteps) if args.timesteps else None
    if timesteps and any(not 0.0 < dt <= 0.1 for dt in timesteps):
        raise ParameterError(f"--timesteps={args.timesteps!r} is out of range; valid: time steps 0 < dt <= 0.1 s")
    for dt in timesteps or ():
        try:
            EngineOptions(timestep=dt)  # the time step must resolve the default model's time constants
        except ParameterError as e:
            raise ParameterError(f"--timesteps: {e}") from None
    result = certify_settings(SweepGrid(phi_step_deg=args.grid_step), list(args.speeds), args.store_dir, timesteps)
    write_text_atomic(Path(args.store_dir) / "certificate.json", json.dumps(result, indent=1))  # the report shows it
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

    if args.setting:
        names = {x.name for x in sensitivity_settings(args.design)}
        unknown = sorted(set(args.setting) - names)
        if unknown:
            raise ParameterError(f"--setting {', '.join(unknown)} is not in the '{args.design}' design; valid: "
                                 f"{', '.join(sorted(names))}")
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

    grid = SweepGrid(phi_step_deg=args.phi_step)
    if args.which == "engines":
        return _study_engines(args)
    if args.which == "close":
        return _study_close(args)
    with ResultStore(args.store) as store:
        if args.which == "friction":
            study = friction_study(store, grid, args.mu, args.closure, args.fingers)
        else:
            study = width_study(store, grid, args.closure, args.fingers)
    out = args.output or f"results/{args.which}.json"
    write_json(study, out)
    print(out)
