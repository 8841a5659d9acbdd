"""The grasp job: run the grasp study on a grid, then write its page (``grasp.html``, ``grasp.json``, figures).

``compliant-grasp grasp`` runs it; ``validate`` runs the study on its grasp grid
and puts the same section in the main report. Only what the store lacks is
simulated (a rerun after a finished run simulates nothing).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from compliant_grasp.analysis.evaluation.held import STORED_RULES
from compliant_grasp.analysis.report.grasp import grasp_section
from compliant_grasp.analysis.report.grasp_theory import theory_section
from compliant_grasp.analysis.report.html_page import CSS
from compliant_grasp.analysis.runs.grasp_runner import GraspRunner, engine_friction_holds, engine_grasp_runner
from compliant_grasp.analysis.store import ResultStore, write_text_atomic
from compliant_grasp.analysis.studies.grasp_study import GraspStudySummary, run_grasp_study
from compliant_grasp.models import EngineOptions, GraspOptions, SweepGrid, grid_label



def run_grasp(grid: SweepGrid, store_path, out_dir, stop_rules=None,
              engine_options: EngineOptions | None = None, grasp_options: GraspOptions | None = None,
              stream=None, chunk: int = 4, runner: GraspRunner | None = None,
              only=None, friction_cases: int = 12, page: bool = True) -> tuple[Path | None, GraspStudySummary]:
    """Run the study (what the store lacks) and write out_dir/grasp.html and grasp.json; returns the page's path
    and the study's summary. only: (phi1, phi2, k_ratio, r) cells to run (None: every cell). friction_cases:
    how many of the critical-friction test's cases to rerun in the engine (:func:`runs.grasp_runner.engine_friction_holds`).
    page: False stores the tests and writes nothing (the path is then None; :func:`grasp_page` writes it later)."""
    stream = stream if stream is not None else sys.stderr
    stream.write(f"grasp study on {grid_label(grid)}\n")
    with ResultStore(store_path) as store:
        runner = runner or engine_grasp_runner(store, engine_options, grasp_options)
        summary = run_grasp_study(grid, store, runner, stop_rules, chunk=chunk, stream=stream, only=only)
        if not page:
            return None, summary
        friction = (engine_friction_holds(store, engine_options, grasp_options, friction_cases) if friction_cases
                    else None)
        versions = {rule: runner.version_of(rule) for rule in STORED_RULES}
        page = write_grasp_page(store, grid, out_dir, summary, versions, friction)
    return page, summary


def grasp_page(grid: SweepGrid, store_path, out_dir, friction_cases: int = 0) -> Path:
    """The page of the grasp tests a store holds (a read-only open); the first friction_cases critical-friction
    reruns are simulated (nothing is stored)."""
    with ResultStore(store_path, readonly=True) as store:
        friction = engine_friction_holds(store, limit=friction_cases) if friction_cases else None
        return write_grasp_page(store, grid, out_dir, friction=friction)


def write_grasp_page(store: ResultStore, grid: SweepGrid, out_dir, summary: GraspStudySummary | None = None,
                     version: str | dict | None = None, friction=None) -> Path:
    """grasp.html and grasp.json of one grid from the store, figures beside them."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    body, numbers, _ = grasp_section(store, grid, out, extra=lambda d: theory_section(d, friction), version=version)
    numbers["study"] = summary.to_json() if summary is not None else None
    numbers["report_wall_s"] = time.monotonic() - t0
    write_text_atomic(out / "grasp.json", json.dumps(numbers, indent=1, default=str))
    study = f"<p>{summary.line()}</p>" if summary is not None else ""
    page = (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>compliant-grasp: grasps that hold"
            f"</title><style>{CSS}</style></head><body>{body}{study}</body></html>")
    index = out / "grasp.html"
    write_text_atomic(index, page)
    return index
