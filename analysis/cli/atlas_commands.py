"""``compliant-grasp atlas``: the disagreement atlas of a store (every class of disagreement, its mechanism and
the experiment that moves it), written as ``atlas.json`` and ``atlas.html`` into ``-o``.

The experiments' trials are stored in the store's atlas table; a rerun simulates nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

from compliant_grasp.analysis.jobs.atlas import run_atlas_job
from compliant_grasp.analysis.studies.atlas import SAMPLE_SIZE
from compliant_grasp.models import PAPER_GRID, QUICK_GRID, ParameterError


def add_parser(sub, count) -> None:
    p = sub.add_parser("atlas", help="every class of disagreement between the backends, its mechanism, and an engine "
                                     "experiment that moves it (atlas.json, atlas.html)")
    p.add_argument("--store", default="results/results.sqlite",
                   help="SQLite result store holding the analytic and engine sweeps (validate's); the experiment "
                        "trials are added to its atlas table")
    p.add_argument("--quick", action="store_true", help="the store holds the quick grid (validate --quick's)")
    p.add_argument("--sample-size", type=count(1, 10000), default=SAMPLE_SIZE,
                   help=f"trials per entry and experiment level, 1..10000; larger entries run a deterministic, "
                        f"evenly spaced sample (default {SAMPLE_SIZE})")
    p.add_argument("-o", "--output", default="results/atlas", help="output folder (atlas.json, atlas.html)")


def cmd_atlas(args) -> int:
    if not Path(args.store).is_file():
        raise ParameterError(f"--store {args.store}: no such file; valid: a result store written by validate or sweep")
    atlas, path = run_atlas_job(args.store, args.output, QUICK_GRID if args.quick else PAPER_GRID,
                                args.sample_size, sys.stderr)
    print(f"wrote {path}")
    return 0
