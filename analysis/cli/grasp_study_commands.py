"""``compliant-grasp grasp``: the grasp study over a grid (problem.md section 8), its page and numbers.

Grid flags as the sweep's (``--quick`` for the quick grid), the grasp options as
``trial --grasp``'s; the study runs what the store lacks, prints progress and
its summary line, and writes ``grasp.html`` and ``grasp.json`` into ``-o``.
"""

from __future__ import annotations

import argparse
import sys

from compliant_grasp.analysis.jobs.grasp import grasp_page, run_grasp
from compliant_grasp.models import QUICK_GRID, GraspOptions, ParameterError, SweepGrid

from .grasp_commands import FLAGS, grasp_options


def add_parser(sub, add_grid, count) -> None:
    p = sub.add_parser("grasp", help="close and hold after every touching engine push of a grid; the held workspace")
    add_grid(p)
    p.add_argument("--quick", action="store_true",
                   help="the quick grid (phi step 15 deg, xc step 0.05), labelled as such; overrides the grid flags")
    p.add_argument("--designs", type=_designs, default=None,
                   help="only these designs of the grid, as phi1/phi2 pairs in deg, comma-separated (e.g. 25/45,10/25)")
    p.add_argument("--chunk", type=count(1, 1000), default=4,
                   help="xc values of each open scan per round, 1..1000 (default 4)")
    p.add_argument("--report-only", action="store_true",
                   help="simulate nothing: write the page from the grasp tests the store holds (a stopped study's)")
    p.add_argument("--no-page", action="store_true",
                   help="simulate and store only; write no page (a later --report-only writes it: a grid run in parts)")
    p.add_argument("--friction", type=count(0, 10000), default=12,
                   help="critical-friction cases rerun in the engine for the page (each two grasp tests), 0..10000 "
                        "(default 12)")
    p.add_argument("--store", default="results/results.sqlite", help="SQLite result store")
    p.add_argument("-o", "--output", default="results/grasp", help="output directory (grasp.html, grasp.json)")
    defaults = GraspOptions()
    for flag, (field, kind) in FLAGS.items():
        p.add_argument(flag, dest=f"grasp_{field}", type=kind, default=getattr(defaults, field),
                       help=f"GraspOptions.{field} (default {getattr(defaults, field):g})")


def _designs(text):
    try:
        pairs = tuple(tuple(float(v) for v in item.split("/")) for item in text.split(",") if item.strip())
    except ValueError:
        pairs = ()
    if not pairs or any(len(p) != 2 or not (0 <= p[0] and 0 <= p[1] and p[0] + p[1] <= 90) for p in pairs):
        raise argparse.ArgumentTypeError(f"{text!r} is not valid; valid: phi1/phi2 pairs [deg], each >= 0 with "
                                         "phi1 + phi2 <= 90, comma-separated (e.g. 25/45,10/25)")
    return pairs


def cmd_grasp(args) -> int:
    options = grasp_options(args)  # a bad value is one line naming the flag, exit 2
    grid = QUICK_GRID if args.quick else SweepGrid(args.phi_step, tuple(args.k_ratio), tuple(args.r), args.mu,
                                                   args.xc_step)
    only = None
    if args.designs:
        on_grid = {(d.phi1_deg, d.phi2_deg) for d in grid.designs()}
        off = [p for p in args.designs if p not in on_grid]
        if off:
            raise ParameterError(f"--designs {off[0][0]:g}/{off[0][1]:g} is not on the grid (phi step "
                                 f"{grid.phi_step_deg:g} deg); valid: multiples of the --phi-step")
        only = [(p1, p2, k, r) for p1, p2 in args.designs for k in grid.k_ratios for r in grid.radii]
    if args.report_only:
        print(f"wrote {grasp_page(grid, args.store, args.output, friction_cases=args.friction)}")
        return 0
    page, summary = run_grasp(grid, args.store, args.output, grasp_options=options, friction_cases=args.friction,
                              chunk=args.chunk, stream=sys.stderr, only=only, page=not args.no_page)
    print(summary.line())
    if page is not None:
        print(f"wrote {page}")
    return 1 if summary.errors else 0
