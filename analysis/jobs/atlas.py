"""The atlas job: classify a store's disagreements, run each entry's experiment (what the store's atlas table
lacks), and write ``atlas.json`` and ``atlas.html``.

``compliant-grasp atlas`` runs it. The scans are the report's (:func:`..report.collect.report_scans`, default
reading, push policy, analytic ``jam_rule=snap``), so the atlas's classes are the report's confusion matrix.
A rerun after a finished run simulates nothing; a killed run keeps every experiment batch it finished.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from compliant_grasp.analysis.report.atlas import atlas_html
from compliant_grasp.analysis.report.collect import report_scans
from compliant_grasp.analysis.report.html_page import CSS
from compliant_grasp.analysis.store import ResultStore, write_text_atomic
from compliant_grasp.analysis.studies.atlas import SAMPLE_SIZE, run_atlas
from compliant_grasp.analysis.studies.atlas_summary import atlas_json, table_lines
from compliant_grasp.models import Link1Policy, ParameterError, SweepGrid, grid_label


def run_atlas_job(store_path, out_dir, grid: SweepGrid, sample_size: int = SAMPLE_SIZE,
                  stream=None) -> tuple[dict, Path]:
    """Run the atlas on the store's analytic and engine push sweeps of grid; returns (atlas, atlas.json's path)."""
    stream = stream if stream is not None else sys.stderr
    with ResultStore(store_path) as store:
        rows = {backend: store.trials(backend) for backend in ("analytic", "engine")}
        for backend, held in rows.items():
            if not held:
                raise ParameterError(f"--store {store_path}: holds no {backend} trials; run compliant-grasp validate "
                                     f"(or sweep --backend both) first")
        stream.write(f"atlas on {grid_label(grid)}, sample size {sample_size} per entry and level\n")
        scans = {b: report_scans(store, b, grid, Link1Policy.PUSH, held) for b, held in rows.items()}
        found, experiments, runner = run_atlas(store, scans["analytic"], scans["engine"], stream,
                                               sample_size=sample_size)
        atlas = atlas_json(found, experiments, runner.simulated)
    atlas["grid"] = grid_label(grid)
    atlas["sample_size"] = sample_size
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "atlas.json"
    write_text_atomic(path, json.dumps(atlas, indent=1, default=str))
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>Disagreement atlas</title><style>{CSS}"
            f"</style></head><body><p>{grid_label(grid)}; store {store_path}</p>{atlas_html(atlas)}</body></html>")
    write_text_atomic(out / "atlas.html", page)
    for line in table_lines(atlas):
        stream.write(line + "\n")
    return atlas, path
