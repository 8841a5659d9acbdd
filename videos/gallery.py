"""A gallery: one video per outcome class from the paper's grid, the paper's optimum, and a contact sheet.

Examples are found with the analytic solver (fast) on the paper's grid
(problem.md section 5), confirmed with the engine where it agrees within a few
tries, then rendered; each entry records both backends' outcomes, so an
example whose engine outcome differs says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.models.atomic_file import atomic_path
from compliant_grasp.models import (
    EQUATOR, TWO_POINT, ClosureReading, FingerDesign, FingersOption, GraspObject, Outcome, Scenario, SweepGrid, xc_scan,
)

from .render import Rendered, check_size, render_trial
from .writer import check_folder

CLASSES = (Outcome.SUCCESS, Outcome.INCOMPLETE_CLOSURE, Outcome.DEFLECTION_LIMIT, Outcome.RELEASED,
           Outcome.JAMMED, Outcome.NO_CONTACT)
OPTIMUM = (FingerDesign(25.0, 45.0, 0.1), GraspObject(0.9, 0.4))  # the paper's near-optimum design (problem.md section 6), a long push
# searched first: the paper's named designs, then a coarse pass over the grid
NAMED = ((25.0, 45.0), (10.0, 25.0), (25.0, 40.0))


@dataclass(frozen=True)
class Entry:
    """One gallery video: what it shows (the class it was chosen for, or 'optimum') and both outcomes."""

    name: str
    design: FingerDesign
    obj: GraspObject
    rendered: Rendered

    def line(self) -> str:
        d, o, r = self.design, self.obj, self.rendered
        eng = r.engine_outcome.value if r.engine_outcome else "error"
        ana = r.analytic_outcome.value if r.analytic_outcome else "-"
        return (f"{self.name}: {r.path}  phi1={d.phi1_deg:g} phi2={d.phi2_deg:g} k1/k2={d.k_ratio:g} "
                f"r={o.r:g} xc={o.xc:g}  closure={r.engine.reading.name}  engine={eng} analytic={ana}")


@dataclass(frozen=True)
class Gallery:
    """The rendered entries, the contact sheet, and the classes no example was found for."""

    entries: tuple[Entry, ...]
    sheet: Path
    missing: tuple[Outcome, ...]


def candidates(grid: SweepGrid = SweepGrid(), coarse_deg: float = 15.0, xc_step: float = 0.05
               ) -> Iterator[tuple[FingerDesign, GraspObject]]:
    """Grid trials in search order: largest objects first, the named designs, then every
    coarse_deg-th design of the grid; xc from outside in on a coarse_step subset of the grid's xc."""
    coarse = [(p1, p2) for p1, p2 in grid.angles()
              if p1 % coarse_deg == 0 and p2 % coarse_deg == 0 and (p1, p2) not in NAMED]
    stride = max(1, int(round(xc_step / grid.xc_step)))
    for r in sorted(grid.radii, reverse=True):
        for k in grid.k_ratios:
            for p1, p2 in (*NAMED, *coarse):
                design = FingerDesign(p1, p2, k)
                for xc in xc_scan(design, r, grid.xc_step)[::stride]:
                    yield design, GraspObject(r, float(xc))


def find_examples(outcome_of: Callable[[FingerDesign, GraspObject], Outcome | None], classes=CLASSES,
                  pool=None, budget: int = 4000, confirm: Callable | None = None, tries: int = 4
                  ) -> dict[Outcome, tuple[FingerDesign, GraspObject]]:
    """The first trial of pool (default :func:`candidates`) per outcome class, by outcome_of.

    confirm: a second classifier (the engine); a class takes the first trial both agree on, or,
    after ``tries`` disagreements, its first trial. Stops when every class has one or after
    budget trials.
    """
    found, fallback, misses = {}, {}, {}
    for n, (design, obj) in enumerate(pool if pool is not None else candidates()):
        if n >= budget or len(found) == len(classes):
            break
        outcome = outcome_of(design, obj)
        if outcome not in classes or outcome in found:
            continue
        fallback.setdefault(outcome, (design, obj))
        if confirm is None or confirm(design, obj) is outcome:
            found[outcome] = (design, obj)
        else:
            misses[outcome] = misses.get(outcome, 0) + 1
            if misses[outcome] >= tries:
                found[outcome] = fallback[outcome]
    found = {**fallback, **found}
    return {c: found[c] for c in classes if c in found}


def _outcomes(scenario, reading, fingers):
    """(analytic, engine) classifiers of one trial under a reading."""
    def analytic(design, obj):
        return solver.run_trial(design, obj, scenario, reading=reading, fingers=fingers).outcome

    def engine(design, obj):
        return sim.run_trial(design, obj, scenario, reading=reading, fingers=fingers).outcome

    return analytic, engine


def contact_sheet(entries, path, columns: int = 3) -> Path:
    """Tile the entries' final frames (already captioned) into one PNG, in entry order."""
    import imageio.v3 as iio

    tiles = [e.rendered.final_frame for e in entries]
    h, w = tiles[0].shape[:2]
    rows = math.ceil(len(tiles) / columns)
    sheet = np.full((rows * h, columns * w, 3), 255, dtype=np.uint8)
    for i, tile in enumerate(tiles):
        r, c = divmod(i, columns)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = tile
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, sheet)
    return Path(path)


def render_gallery(folder, scenario: Scenario | None = None, *, reading: ClosureReading = TWO_POINT,
                   fingers: FingersOption = FingersOption.INDEPENDENT, examples=None, ext: str = ".mp4",
                   **render_kw) -> Gallery:
    """Render one video per outcome class found on the paper's grid, plus the paper's optimum,
    into folder (``<class>.mp4``, ``optimum.mp4``), and ``contact_sheet.png`` of their final frames.

    examples: {Outcome: (design, obj)} to render instead of searching (e.g. from a sweep's store);
        the search takes, per class, the first grid trial (outside in) on which the engine agrees
        with the analytic solver. Under ``two_point`` no two-point contact fails closure, so the
        incomplete-closure example is searched and rendered under ``equator`` (its caption says so).
    render_kw: passed to :func:`render_trial` (fps, width, height, gl, ghost, seconds, ...).
    """
    scenario = scenario or Scenario()
    check_size(render_kw.get("width", 640), render_kw.get("height", 480), render_kw.get("fps", 30),
               render_kw.get("seconds", 4.0), render_kw.get("hold_seconds", 1.0))
    folder = check_folder(folder)
    readings = {c: reading for c in CLASSES}
    if examples is None:
        analytic, engine = _outcomes(scenario, reading, fingers)
        examples = find_examples(analytic, confirm=engine)
        if Outcome.INCOMPLETE_CLOSURE not in examples and reading != EQUATOR:
            # two_point passes every two-point contact: incomplete closure exists only under a stricter reading
            analytic, engine = _outcomes(scenario, EQUATOR, fingers)
            extra = find_examples(analytic, (Outcome.INCOMPLETE_CLOSURE,), confirm=engine)
            examples = {**examples, **extra}
            readings[Outcome.INCOMPLETE_CLOSURE] = EQUATOR
    jobs = [(c.value, readings[c], *examples[c]) for c in CLASSES if c in examples] + [("optimum", reading, *OPTIMUM)]
    entries = []
    for name, job_reading, design, obj in jobs:
        rendered = render_trial(design, obj, folder / f"{name}{ext}", scenario, reading=job_reading, fingers=fingers,
                                **render_kw)
        entries.append(Entry(name, design, obj, rendered))
    sheet = contact_sheet(entries, folder / "contact_sheet.png")
    return Gallery(tuple(entries), sheet, tuple(c for c in CLASSES if c not in examples))
