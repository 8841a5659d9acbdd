"""The disagreement atlas's experiments: for each (class, mechanism) entry, the parameter that controls the
mechanism changed both ways on the entry's trials, and the share whose engine outcome moves to the analytic one.

An experiment is a list of :class:`Level` s. An engine level reruns the entry's
sampled trials in the engine with one option (or the push speed) changed; a trial
*moves* when its new engine outcome equals its stored analytic outcome. A design
level perturbs the design (phi1 or phi2) and reruns the trial in both backends; a
trial moves when the two backends agree at the perturbed design. For engine
errors a trial moves when the change removes the error, and each level also runs
a control sample of trials of the same designs whose outcomes agree, counting
how many of them it moves (an engine change that removes the errors must move
nothing else); every other engine level runs a smaller control sample, so that
a change that moves the class to the analytic outcome can be told from one that
moves everything. ``toward`` is the direction the mechanism predicts moves the
engine to the analytic outcome; the other direction is its control.

Entries larger than ``sample_size`` run a deterministic sample
(:func:`..evaluation.atlas.sample`). Every experiment trial is stored in the
store's atlas table (:mod:`..store.atlas_table`) under the trials' own key, so a
rerun simulates nothing, and each trial's engine cost (substeps, wall seconds)
is stored with it and summed per level.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

from compliant_grasp import sim
from compliant_grasp.analysis import solver
from compliant_grasp.analysis.evaluation.atlas import Entry, agreeing_trials, entries, disagreements, sample
from compliant_grasp.analysis.evaluation.workspace import Scans
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.store.atlas_table import AtlasTable
from compliant_grasp.models import ClosureReading, EngineOptions, FingersOption, ParameterError

SAMPLE_SIZE = 16  # trials per entry and level
CONTROL_SIZE = 16  # agreeing trials per engine-error level
OTHER_CONTROL_SIZE = 8  # agreeing trials per engine level of any other entry
BASE = EngineOptions()


@dataclass(frozen=True)
class Level:
    """One change of an experiment: name, engine option changes (or push_speed, or a design field change in deg,
    run in both backends), and whether the mechanism predicts it moves the engine towards the analytic outcome."""

    name: str
    engine: dict = field(default_factory=dict)
    push_speed: float | None = None
    design: dict = field(default_factory=dict)
    toward: bool = True

    @property
    def both_backends(self) -> bool:
        return bool(self.design)


def _times(name: str, factor: float, toward: bool) -> Level:
    base = getattr(BASE, name)
    if name == "solref":
        return Level(f"solref[0] x{factor:g} ({base[0] * factor:g} s)", {"solref": (base[0] * factor, base[1])},
                     toward=toward)
    return Level(f"{name} x{factor:g} ({base * factor:g})", {name: base * factor}, toward=toward)


STIFFER, SOFTER = _times("solref", 0.5, True), _times("solref", 2.0, False)
# the push speed: the engine's quasi-static limit is approached as it falls (docs/engine.md)
SLOWER = Level("push_speed x0.25 (0.025 l/s)", push_speed=0.025)
FASTER = Level("push_speed x2 (0.2 l/s)", push_speed=0.2, toward=False)
EXPERIMENTS: dict[str, tuple[Level, ...]] = {
    "engine_error": (_times("timestep", 0.5, True), _times("timestep", 2.0, False), STIFFER, SOFTER,
                     _times("penetration_tol", 2.0, True), _times("penetration_tol", 0.5, False)),
    "drive_saturation_face": (_times("jam_force", 2.0, True), _times("jam_force", 0.5, False),
                              Level("phi2 +0.5 deg, both backends", design={"phi2_deg": 0.5})),
    "knee_singularity": (_times("eps", 0.5, True), _times("eps", 0.25, True), _times("eps", 2.0, False),
                         _times("jam_force", 0.5, True), _times("jam_force", 2.0, False), STIFFER, SOFTER),
    "phi1_edge": (Level("phi1 +0.5 deg, both backends", design={"phi1_deg": 0.5}),),
    "knee_bifurcation": (Level("phi2 +0.5 deg, both backends", design={"phi2_deg": 0.5}),),
    "knee_straight_rest": (Level("phi2 +0.5 deg, both backends", design={"phi2_deg": 0.5}),
                           Level("phi2 -0.5 deg, both backends", design={"phi2_deg": -0.5})),
    "snap_landing": (Level("noslip_iterations 0 (no noslip post-solver)", {"noslip_iterations": 0}),
                     Level("noslip_iterations 10", {"noslip_iterations": 10}, toward=False),
                     Level("cone pyramidal", {"cone": "pyramidal"}), SLOWER, FASTER),
    "capsule_cap": (_times("eps", 0.5, True), _times("eps", 2.0, False)),
    "tip_pass": (_times("eps", 0.5, True), _times("eps", 2.0, False)),
    "two_point_face_race": (SLOWER, FASTER, STIFFER, SOFTER),
    "engine_dynamics": (SLOWER, FASTER, STIFFER, SOFTER),
}
# where a design level of a mechanism has only one valid side (problem.md section 1.4: phi1, phi2 >= 0)
ONE_SIDED = {"phi1_edge": "phi1 -0.5 deg is no valid design (phi1 >= 0); at phi1 + phi2 = 90, phi2 is lowered by 0.5",
             "knee_bifurcation": "phi2 -0.5 deg is no valid design (phi2 >= 0); at phi1 + phi2 = 90, phi1 is lowered "
                                 "by 0.5"}


@dataclass(frozen=True)
class Run:
    """One experiment trial to look up or simulate: backend, spec and engine options (None: the analytic solver)."""

    backend: str
    design: object
    obj: object
    scenario: object
    engine: EngineOptions | None

    @property
    def options(self) -> dict:
        return self.engine.as_dict() if self.engine is not None else solver.SOLVER_OPTIONS


def _perturbed(design, change: dict):
    """The design with one angle changed by change [deg]; where phi1 + phi2 would pass 90, the other angle is
    lowered by as much (the nearest valid design); None where no valid design is that near (an angle below 0)."""
    changed = {k: getattr(design, k) + v for k, v in change.items()}
    for name, other in (("phi1_deg", "phi2_deg"), ("phi2_deg", "phi1_deg")):
        rise = change.get(name, 0.0)
        if rise > 0 and changed[name] + getattr(design, other) > 90.0 + 1e-9:
            changed[other] = getattr(design, other) - rise
    try:
        return design.replace(**changed)
    except ParameterError:
        return None


def _runs(level: Level, t) -> tuple[Run, Run | None] | None:
    """(engine run, analytic run or None) of a level on a stored trial; None where the level's design is invalid."""
    design, scenario = t.design, t.scenario
    if level.design:
        design = _perturbed(design, level.design)
        if design is None:
            return None
    if level.push_speed is not None:
        scenario = scenario.replace(push_speed=level.push_speed)
    engine = BASE.replace(**level.engine)
    analytic = Run(solver.BACKEND, design, t.obj, t.scenario, None) if level.both_backends else None
    return Run(sim.BACKEND, design, t.obj, scenario, engine), analytic


class Runner:
    """Looks up experiment trials in the atlas table and simulates the missing ones, batch by options."""

    def __init__(self, store: ResultStore, stream=None, simulate: bool = True):
        self.table = AtlasTable(store)
        self.stream = stream
        self.simulate = simulate
        self.simulated = 0

    def key(self, run: Run) -> str:
        return self.table.key(run.backend, run.design, run.obj, run.scenario, run.options)

    def ensure(self, runs: list[Run], label: str) -> dict:
        """The stored rows of runs by key, simulating (and storing) those missing when simulate is on."""
        keys = [self.key(r) for r in runs]
        have = self.table.get_many(keys)
        missing = list({k: r for k, r in zip(keys, runs) if k not in have}.values())
        if missing and self.simulate and not self.table.store.readonly:
            groups: dict[tuple, list[Run]] = defaultdict(list)
            for r in missing:
                groups[(r.backend, self.key_options(r))].append(r)
            for rs in groups.values():
                self._simulate(rs, label)
            have = self.table.get_many(keys)
        return have

    @staticmethod
    def key_options(r: Run) -> str:
        return repr(sorted(r.options.items()))

    def _simulate(self, runs: list[Run], label: str) -> None:
        specs = [(r.design, r.obj, r.scenario) for r in runs]
        start = time.monotonic()
        if runs[0].engine is None:
            done = [(t, 0.0, 0.0) for group in solver.run_trials(specs) for t in group]
            self.table.put(done, solver.SOLVER_OPTIONS)
            self._say(f"atlas: {label}: {len(done)} analytic trials solved, {time.monotonic() - start:.1f} s")
            return
        stats: dict = {"push_steps": {}}
        index = {spec: i for i, spec in enumerate(specs)}
        n, last = 0, start
        for group in sim.run_trials(specs, runs[0].engine, stats=stats):
            now = time.monotonic()
            wall, last = (now - last) / len(group), now  # the wall time since the last group, split over this one
            rows = []
            for t in group:
                i = index[(t.design, t.obj, t.scenario)]
                steps = sum(v for (j, _), v in stats["push_steps"].items() if j == i)
                rows.append((t, steps, wall))
            self.table.put(rows, runs[0].engine.as_dict())
            n += len(group)
        self.simulated += n
        self._say(f"atlas: {label}: {n} engine trials simulated, {stats.get('steps', 0):.3g} substeps, "
                  f"{time.monotonic() - start:.1f} s")

    def _say(self, line: str) -> None:
        if self.stream is not None:
            self.stream.write(line + "\n")
            self.stream.flush()


def run_level(runner: Runner, level: Level, trials: list, error_class: bool, label: str) -> dict:
    """Run one level on the sampled (analytic, engine) stored trials; the share whose engine outcome moves."""
    pairs = [(ta, tb, _runs(level, ta)) for ta, tb in trials]
    pairs = [(ta, tb, rr) for ta, tb, rr in pairs if rr is not None]
    runs = [r for _, _, rr in pairs for r in rr if r is not None]
    rows = runner.ensure(runs, f"{label}, {level.name}")
    moved = ran = agree = 0
    steps = wall = 0.0
    for ta, tb, (er, ar) in pairs:
        e, a = rows.get(runner.key(er)), rows.get(runner.key(ar)) if ar is not None else None
        if e is None or (ar is not None and a is None):
            continue
        ran += 1
        steps, wall = steps + e.steps, wall + e.wall_s
        analytic = a.outcome if a is not None else _outcome_label(ta)
        agree += e.outcome == analytic
        moved += (e.outcome != "error") if error_class else (e.outcome == analytic)
    return {"level": level.name, "toward": level.toward, "trials": len(pairs), "run": ran, "moved": moved,
            "share_moved": moved / ran if ran else None, "agree_with_analytic": agree,
            "engine_substeps": steps, "engine_wall_s": round(wall, 3)}


def _outcome_label(t) -> str:
    o = t.trial().outcome_under(ClosureReading(None), FingersOption.INDEPENDENT)[0]
    return "error" if o is None else o.value


def _controls(runner: Runner, level: Level, controls: list, label: str) -> dict:
    """How many agreeing control trials a level moves (their engine outcome changes)."""
    runs = [(tb, _runs(level, ta)[0]) for ta, tb in controls]
    rows = runner.ensure([r for _, r in runs], f"{label}, {level.name}, controls")
    got = [(tb, rows.get(runner.key(r))) for tb, r in runs]
    got = [(tb, row) for tb, row in got if row is not None]
    moved = sum(row.outcome != _outcome_label(tb) for tb, row in got)
    return {"controls": len(controls), "run": len(got), "moved": moved,
            "engine_substeps": sum(row.steps for _, row in got),
            "engine_wall_s": round(sum(row.wall_s for _, row in got), 3)}


def run_entry(runner: Runner, entry: Entry, a: Scans, b: Scans, sample_size: int = SAMPLE_SIZE,
              control_size: int | None = None) -> dict:
    """The experiment of one entry: every level on its deterministic sample; every engine level also on a
    control sample of agreeing trials of the entry's designs (CONTROL_SIZE for engine errors, else
    OTHER_CONTROL_SIZE, unless control_size is given)."""
    chosen = sample(entry.members, sample_size)
    trials = [(m.analytic, m.engine) for m in chosen]
    error_class = entry.mechanism == "engine_error"
    size = control_size if control_size is not None else (CONTROL_SIZE if error_class else OTHER_CONTROL_SIZE)
    levels = []
    controls = None
    for level in EXPERIMENTS[entry.mechanism]:
        result = run_level(runner, level, trials, error_class, entry.name)
        if not level.both_backends and size:
            if controls is None:
                agreeing = agreeing_trials(a, b, set(entry.designs))
                controls = [(ta, tb) for _, _, ta, tb in _evenly(agreeing, size)]
            result["control"] = _controls(runner, level, controls, entry.name)
        levels.append(result)
    return {"sample_size": len(chosen), "levels": levels, "note": ONE_SIDED.get(entry.mechanism)}


def _evenly(items: list, size: int) -> list:
    n = len(items)
    return items if n <= size else [items[(i * n) // size] for i in range(size)]


def run_atlas(store: ResultStore, a: Scans, b: Scans, stream=None, simulate: bool = True,
              sample_size: int = SAMPLE_SIZE) -> tuple[list[Entry], dict[str, dict], Runner]:
    """Classify the disagreements of a (analytic) and b (engine) and run (or read) every entry's experiment.

    Returns (entries, experiment by entry name, the runner: ``runner.simulated`` counts the trials simulated).
    simulate=False reads what the atlas table holds and simulates nothing (a report).
    """
    runner = Runner(store, stream, simulate)
    found = entries(disagreements(a, b))
    results = {}
    for i, e in enumerate(found, 1):
        runner._say(f"atlas: entry {i} of {len(found)}: {e.name}, {e.count} trials")
        results[e.name] = run_entry(runner, e, a, b, sample_size)
    return found, results, runner
