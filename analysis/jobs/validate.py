"""The main job: sweep both backends over the paper's grid, then the report and the sample videos.

``validate`` runs only what the store lacks (a rerun after a finished run
solves nothing), in this order: the analytic ``push`` and ``actuate`` sweeps
(``actuate`` reuses every push trial without a link-1 first contact), the
analytic ``push`` sweep once more under ``jam_rule=stop`` (the push ends
``jammed`` where equilibrium is lost), so the report can set both jam rules
side by side, then the engine's ``push`` and ``actuate`` sweeps; the engine is
swept once, under the default rule (its finger moves physically under either
rule). Each engine pass's stepping rate is then set against raw ``Batch.step``
on a full batch, measured once after the sweeps (:func:`engine_rates`), one
line a pass. Then, under ``--quick`` or when asked (``--grasp``), the grasp study
(problem.md section 8) on the report's grasp grid (:func:`report.grasp.grasp_grid_for`:
one scan of the quick grid under ``--quick``, 45/45 at k1/k2 0.1 and r/l 0.9; else the
15-deg grid, hours of engine time on two cores), reusing the engine's stored pushes;
its time is a line of its own. ``--quick`` uses :data:`QUICK_GRID`, a coarser grid labelled as such
in every output, and leaves out the convergence study (unless cached) and the
videos, to stay within two minutes.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from compliant_grasp.analysis import solver
from compliant_grasp.analysis.evaluation import named_cells
from compliant_grasp.analysis.report import build_report, gallery_examples
from compliant_grasp.analysis.report.grasp import grasp_cells_for, grasp_grid_for
from compliant_grasp.analysis.runs.grasp_runner import engine_grasp_runner
from compliant_grasp.analysis.runs import SweepSummary, analytic_runner, engine_runner, run_sweep
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.studies.grasp_study import run_grasp_study
from compliant_grasp.models import (
    PAPER_GRID, QUICK_GRID, EngineScan, FingerDesign, GraspObject, JamRule, Scenario, SweepGrid, grid_label,
)
from compliant_grasp import sim
from compliant_grasp.sim import convergence as engine_convergence
from compliant_grasp.sim.bench import raw_full_batch_rate, raw_full_batch_substeps
from compliant_grasp.videos import render_gallery

BACKENDS = ("analytic", "engine")


def _runner(backend: str, engine_impl: str = "c"):
    return analytic_runner() if backend == "analytic" else engine_runner(impl=engine_impl)


def warm_solver() -> None:
    """Compile (or load from numba's cache) the analytic kernel in this process, under both jam rules.

    The analytic sweep's workers fork from this process and inherit the
    compiled kernel; otherwise each fresh worker loads it itself, which on a
    busy machine can outlast the pool's chunk timeout, and the chunk is
    retried again and again.
    """
    for rule in JamRule:
        solver.run_trial(FingerDesign(25.0, 45.0, 0.1), GraspObject(0.9, 0.3), Scenario(jam_rule=rule))


def run_sweeps(grid: SweepGrid, backends: Sequence[str], policies: Sequence[str], store_path,
               stream=None, executor=None, jam_rule: JamRule = JamRule.SNAP,
               engine_scan: EngineScan = EngineScan(), engine_impl: str = "c") -> list[SweepSummary]:
    """Run the grid for each backend and link-1 policy (push first); print and return the summaries.

    jam_rule: the scenario's jam rule (the engine's finger behaves physically under either; the rule is in
        every row's key).
    engine_scan: how the engine's streamed scans run (single speed, or multi-fidelity: problem.md section 7.8);
        the named designs' whole scans always run at the scenario's speed.
    executor: an entered executor of :mod:`.executors` whose ``wrap`` spreads
        each runner's solving (None: solve in this process).
    engine_impl: the engine's implementation (``c`` or ``mjwarp``, whose rows are stored as backend ``mjwarp``).
    """
    stream = stream if stream is not None else sys.stderr
    out = []
    with ResultStore(store_path) as store:
        made = {b: _runner(b, engine_impl) for b in backends}
        runners = {b: r if executor is None else executor.wrap(r) for b, r in made.items()}
        for policy in sorted(policies, key=lambda p: p != "push"):
            for b, runner in runners.items():
                jobs = [(runner, None, "")]
                if runner.streaming and policy == "push":
                    whole = replace(runner, chunk=None)
                    jobs.append((whole, named_cells(grid), "named designs at r/l 0.9, whole scans"))
                for run, only, note in jobs:
                    scan = engine_scan.label() if run.streaming else ""
                    note = ", ".join(x for x in (f"jam_rule={jam_rule.value}", scan, note) if x)
                    s = run_sweep(grid, run, store, Scenario(link1_policy=policy, jam_rule=jam_rule), stream=stream,
                                  only=only, note=note, plan=engine_scan)
                    stream.write(s.line() + "\n")
                    for m in s.error_messages[:5]:
                        stream.write(f"  error: {m}\n")
                    out.append(s)
    return out


def engine_rates(summaries: Sequence[SweepSummary], stream) -> float | None:
    """Set each C-engine pass's substeps per second against raw ``Batch.step`` on one full batch of the engine
    bench's pushes (:func:`sim.bench.raw_full_batch_rate`), measured now, once for every pass, each push as long
    as the push pass's mean trial, as ``bench --what scan`` measures it; print one line a pass (and the raw
    rate with the seconds it took) and keep the ratio in each summary. Returns the raw rate, or None where no
    pass counted substeps (an executor's remote runs, MJWarp) or where the measurement would simulate more
    substeps than the passes did (a small grid: it says so in one line)."""
    passes = [s for s in summaries if s.backend == sim.BACKEND and s.substeps and s.wall_s > 0]
    if not passes:
        return None
    per_sim = passes[0].substeps // max(passes[0].trials_run, 1)
    cost, work = raw_full_batch_substeps(per_sim), sum(s.substeps for s in passes)
    if cost > work:
        stream.write(f"engine rates against raw Batch.step not measured: the measurement simulates {cost:.3g} "
                     f"substeps, the engine passes simulated {work:.3g}\n")
        return None
    t0 = time.monotonic()
    raw = raw_full_batch_rate(per_sim)
    stream.write(f"raw Batch.step on a full batch: {raw:.4g} substeps/s (measured in {time.monotonic() - t0:.1f} s)\n")
    for s in passes:
        s.rate_vs_raw = s.substeps / s.wall_s / raw
        stream.write(s.rate_line() + "\n")
    return raw


def write_report(store_path, out_dir, quick: bool = False, summaries: Sequence[SweepSummary] = (),
                 videos: dict | None = None, grid: SweepGrid | None = None,
                 engine_scan: EngineScan = EngineScan(), engine_impl: str = "c") -> Path:
    """Write report/index.html, summary.json and the figures from the store; returns the index path.

    grid: the grid the report covers (default: the paper's, or the quick one); a
        sub-grid that both backends ran in full gives a complete side-by-side
        comparison, and is labelled as a sub-grid everywhere.
    engine_impl: the engine implementation the report's engine side shows (see :func:`report.build_report`).
    """
    grid = grid or (QUICK_GRID if quick else PAPER_GRID)
    with ResultStore(store_path) as store:
        return build_report(store, grid, out_dir, summaries=summaries, videos=videos, engine_scan=engine_scan,
                            engine_impl=engine_impl)


def report_videos(store_path, out_dir, grid: SweepGrid, stream) -> dict:
    """Render the sample videos in a fresh child process; say why not when they fail.

    The child is started by spawn (vfork and exec), not fork: after a long
    sweep the main process can hold tens of GB of address space, and the video
    writer starts ffmpeg with a ``preexec_fn`` (imageio-ffmpeg's SIGINT guard),
    which makes Python fork that whole process instead of vforking; under the
    kernel's heuristic overcommit that fork can fail with ENOMEM (it did once,
    after the full-grid sweep). A small fresh process forks cheaply.
    """
    import concurrent.futures as cf
    import multiprocessing as mp

    try:
        with cf.ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as pool:
            clips = pool.submit(render_videos, str(store_path), str(out_dir), grid).result()
    except Exception as e:  # the child died (killed, out of memory): reported, the report is still written
        clips = {"status": "failed", "message": f"{type(e).__name__}: {e}"}
    if clips["status"] == "failed":
        stream.write(f"videos failed: {clips['message']}\n")
    return clips


def render_videos(store_path, out_dir, grid: SweepGrid) -> dict:
    """Render the sample videos of the store's grid into out_dir/videos; a dict saying what was made, or why not."""
    folder = Path(out_dir) / "videos"
    t0 = time.monotonic()
    try:
        with ResultStore(store_path) as store:
            examples = gallery_examples(store, grid)
        gallery = render_gallery(folder, examples=examples or None)
    except Exception as e:  # a video failure must not lose the report; it is reported instead
        return {"status": "failed", "message": f"{type(e).__name__}: {e}"}
    return {"status": "ok", "folder": str(folder), "wall_s": time.monotonic() - t0,
            "entries": [{"name": e.name, "file": f"videos/{Path(str(e.rendered.path)).name}"
                         if hasattr(e.rendered, "path") else None,
                         "design": e.design.as_dict(), "object": e.obj.as_dict()} for e in gallery.entries],
            "contact_sheet": f"videos/{Path(str(gallery.sheet)).name}" if gallery.sheet else None,
            "missing_classes": [c.value for c in gallery.missing]}


def convergence(store_path, stream) -> dict | None:
    """The engine's convergence study, cached as convergence.json next to the store for the engine and study code
    that ran it."""
    path = Path(store_path).with_name("convergence.json")
    version = engine_convergence.code_version()
    if path.exists():
        cached = json.loads(path.read_text())
        if cached.get("code_version") == version:
            return cached
    t0 = time.monotonic()
    result = engine_convergence.study()
    result["wall_s"] = time.monotonic() - t0
    result["code_version"] = version
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1))
    stream.write(f"convergence study done in {result['wall_s']:.1f} s\n")
    return result


def validate(store_path, out_dir, quick: bool = False, stream=None, videos: bool = True,
             engine_scan: EngineScan = EngineScan(), executor=None, grid: SweepGrid | None = None,
             grasp: bool | None = None, engine_impl: str = "c") -> Path:
    """Sweep what is missing for both backends and both link-1 policies, then report and videos.

    executor: an entered executor of :mod:`..runs.executors` that every sweep's solving goes through (None:
        this process), as in :func:`run_sweeps`.
    grid: the grid swept and reported (default: the paper's, or the quick one).
    grasp: run the grasp study (problem.md section 8) on the report's grasp grid; None: only for the quick grid,
        whose grasp grid is one scan. On the paper's grid it is the 15-deg grid, hours of engine time on two
        cores, so it runs only when asked (``validate --grasp``, or ``compliant-grasp grasp``).
    engine_impl: the engine's implementation (``c``, or ``mjwarp``: its pushes run on MuJoCo Warp and are stored
        and reported as backend ``mjwarp``). The grasp study, the convergence study and the videos run on the C
        engine only: under ``mjwarp`` the grasp study is left out (a line says so; ``--grasp`` is refused), and
        the report says that its convergence study and videos are the C engine's.
    """
    stream = stream if stream is not None else sys.stderr
    grid = grid or (QUICK_GRID if quick else PAPER_GRID)
    stream.write(f"validate on {grid_label(grid)}\n")
    t0 = time.monotonic()
    warm_solver()
    # the analytic sweeps fork their worker processes: they run first, while this process is small (after the
    # engine's batch of simulations, a fork of it can be refused for memory)
    sweeps = lambda backend, policies, **kw: run_sweeps(grid, (backend,), policies, store_path, stream,
                                                        executor=executor, **kw)
    summaries = sweeps("analytic", ("push", "actuate"))
    summaries += sweeps("analytic", ("push",), jam_rule=JamRule.STOP)
    summaries += sweeps("engine", ("push", "actuate"), engine_scan=engine_scan, engine_impl=engine_impl)
    stream.write(f"sweeps done in {time.monotonic() - t0:.1f} s\n")
    engine_rates(summaries, stream)
    run_grasp = grid == QUICK_GRID if grasp is None else grasp
    if run_grasp and engine_impl != "c":
        stream.write("grasp study left out: it runs on the C engine only (--engine-impl c)\n")
        run_grasp = False
    if run_grasp:
        t1 = time.monotonic()
        grasp_grid = grasp_grid_for(grid)
        with ResultStore(store_path) as store:
            run_grasp_study(grasp_grid, store, engine_grasp_runner(store), stream=stream, only=grasp_cells_for(grid))
        stream.write(f"grasp study on {grid_label(grasp_grid)} done in {time.monotonic() - t1:.1f} s\n")
    if quick:
        clips = {"status": "skipped", "message": "the quick run makes no videos"}
    else:
        convergence(store_path, stream)
        clips = report_videos(store_path, out_dir, grid, stream) if videos else {"status": "skipped",
                                                                          "message": "videos not requested"}
    index = write_report(store_path, out_dir, quick, summaries, clips, grid, engine_scan=engine_scan,
                         engine_impl=engine_impl)
    stream.write(f"validate done in {time.monotonic() - t0:.1f} s\n")
    return index
