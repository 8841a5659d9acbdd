"""The engine-setting sensitivity study's inputs: the settings (factors around the baseline), the validation
subsets, and the cost book each setting's substeps and wall time are booked in."""

from __future__ import annotations

import itertools
import json
import sqlite3
from dataclasses import dataclass

from compliant_grasp.analysis.store import ResultStore, options_text
from compliant_grasp.models import EngineOptions, FingerDesign, ParameterError, Scenario, SweepGrid

# Each factor's alternatives to the baseline (the baseline's own value is read from EngineOptions()/Scenario()).
FACTORS: dict[str, tuple] = {
    "cone": ("elliptic", "pyramidal"),
    "impratio": (1.0, 10.0, 100.0),
    "noslip_iterations": (0, 3),
    "timestep": (0.0025, 0.005, 0.01),
    "tolerance": (1e-10, 1e-6),
    "integrator": ("implicitfast", "euler"),
    "push_speed": (0.05, 0.1, 0.2),
    "eps": (0.005, 0.01),
    "solref_timeconst": (0.01, 0.02),
}
DESIGNS = ("oat", "factorial")
AGREEMENT_SLACK = 0.01  # share of trials
XC_SLACK = 0.01  # [l]
CREEP_LIMIT = 0.02  # [l]: a recommended setting's sticking tip moves less than 2 % of a link (median)
CHUNK = 4  # engine xc values per cell per round


@dataclass(frozen=True)
class Setting:
    """One engine setting: the engine options and the push speed [l/s]; name lists what differs from the baseline."""

    name: str
    engine: EngineOptions
    push_speed: float

    def scenario(self, base: Scenario | None = None) -> Scenario:
        return (base or Scenario()).replace(push_speed=self.push_speed)

    def factors(self) -> dict:
        e = self.engine
        return {"cone": e.cone, "impratio": e.impratio, "noslip_iterations": e.noslip_iterations,
                "timestep": e.timestep, "tolerance": e.tolerance, "integrator": e.integrator,
                "push_speed": self.push_speed, "eps": e.eps, "solref_timeconst": e.solref[0]}


def _setting(values: dict, base: dict) -> Setting:
    e = EngineOptions()
    engine = e.replace(cone=values["cone"], impratio=float(values["impratio"]),
                       noslip_iterations=int(values["noslip_iterations"]), timestep=float(values["timestep"]),
                       tolerance=float(values["tolerance"]), integrator=values["integrator"],
                       eps=float(values["eps"]), solref=(float(values["solref_timeconst"]), e.solref[1]))
    return Setting(_name(values, base), engine, float(values["push_speed"]))


def _combinations(design: str, factors: dict[str, tuple]) -> tuple[list[dict], dict]:
    """The factor values of each setting of a design, and the baseline's."""
    base = Setting("baseline", EngineOptions(), Scenario().push_speed).factors()
    values = {k: tuple(dict.fromkeys((base[k],) + tuple(v))) for k, v in factors.items()}
    if design == "oat":
        return [base] + [base | {k: v} for k, vs in values.items() for v in vs if v != base[k]], base
    if design == "factorial":
        keys = list(values)
        return [dict(zip(keys, combo)) for combo in itertools.product(*(values[k] for k in keys))], base
    raise ParameterError(f"design={design!r} is not known; valid: {', '.join(DESIGNS)}")


def _name(values: dict, base: dict) -> str:
    changed = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in values.items() if v != base[k]]
    return ", ".join(changed) or "baseline"


def _built(design: str, factors: dict[str, tuple]) -> list[Setting | tuple[str, str]]:
    """Each setting of a design, or (its name, why) where :class:`models.EngineOptions` refuses it."""
    combos, base = _combinations(design, factors)
    out: list[Setting | tuple[str, str]] = []
    for values in combos:
        try:
            out.append(_setting(values, base))
        except ParameterError as e:
            out.append((_name(values, base), str(e)))
    return out


def settings(design: str = "oat", factors: dict[str, tuple] = FACTORS) -> list[Setting]:
    """The settings of a design: 'oat' (baseline, then one factor at a time) or 'factorial' (every combination),
    less those :class:`models.EngineOptions` refuses (a time step that cannot resolve the model, problem.md
    section 7.7; see :func:`refused_settings`)."""
    return [x for x in _built(design, factors) if isinstance(x, Setting)]


def refused_settings(design: str = "oat", factors: dict[str, tuple] = FACTORS) -> list[tuple[str, str]]:
    """(name, why) of each setting of a design that :class:`models.EngineOptions` refuses, so never runs."""
    return [x for x in _built(design, factors) if not isinstance(x, Setting)]


@dataclass(frozen=True)
class Subset:
    """The validation subset: designs (phi1, phi2) [deg] on the phi_step grid x k_ratios x radii.

    xc_step: the scan step [l]; window: engine scans start this far outside the
    analytic (xc)max [l] (None: at the finger's reach, as the paper scans).
    creep_cases: trials rerun with full paths for the tip creep.
    """

    name: str
    designs: tuple[tuple[float, float], ...]
    k_ratios: tuple[float, ...]
    radii: tuple[float, ...]
    xc_step: float = 0.01
    window: float | None = 0.1
    phi_step_deg: float = 5.0
    creep_cases: int = 4

    def __post_init__(self):
        for p1, p2 in self.designs:
            FingerDesign(p1, p2)
            if any(abs(v / self.phi_step_deg - round(v / self.phi_step_deg)) > 1e-9 for v in (p1, p2)):
                raise ParameterError(f"Subset.designs: ({p1}, {p2}) is not on the {self.phi_step_deg:g} deg grid")
        if self.window is not None and not self.window > 0:
            raise ParameterError(f"Subset.window={self.window!r} is out of range; valid: > 0 or None")

    @property
    def grid(self) -> SweepGrid:
        return SweepGrid(self.phi_step_deg, self.k_ratios, self.radii, 2.0, self.xc_step)

    def cells(self) -> list[tuple[float, float, float, float]]:
        return [(p1, p2, k, r) for r in self.radii for k in self.k_ratios for p1, p2 in self.designs]

    def describe(self) -> str:
        w = "full scans from the reach" if self.window is None else f"engine scans from {self.window:g} l outside the analytic edge"
        return (f"subset '{self.name}': {len(self.designs)} designs x k1/k2 {', '.join(f'{k:g}' for k in self.k_ratios)}"
                f" x r/l {', '.join(f'{r:g}' for r in self.radii)} = {len(self.cells())} cells, xc step "
                f"{self.xc_step:g}, {w}")


# The paper's named designs, a tip-sticking region design, and designs across the triangle.
SMALL = Subset("small", ((25.0, 45.0), (10.0, 25.0), (25.0, 40.0), (35.0, 45.0), (45.0, 15.0), (15.0, 60.0)),
               (0.1, 1.0), (0.5, 0.9))
# 40 designs (the 10 deg grid without its degenerate edges, and the named four) x 3 radii x k1/k2 0.1 and 1, full
# scans. Some hours of engine time per setting on 2 cores: run it on a cluster.
WIDE = Subset("wide", tuple(sorted({(float(a), float(b)) for a in range(10, 90, 10) for b in range(10, 90 - a + 1, 10)}
                                     | {(25.0, 45.0), (10.0, 25.0), (25.0, 40.0), (35.0, 45.0)})),
               (0.1, 1.0), (0.1, 0.5, 0.9), window=None)
SUBSETS = {"small": SMALL, "wide": WIDE}


class CostBook:
    """Engine cost per setting, booked as trials are simulated: in the store's file, or in memory for ':memory:'."""

    def __init__(self, store: ResultStore):
        self._mem: dict[str, list] = {}
        self._db = None
        if store.path != ":memory:":
            self._db = sqlite3.connect(store.path, timeout=30.0)
            self._db.execute("CREATE TABLE IF NOT EXISTS sensitivity_cost (setting TEXT PRIMARY KEY, "
                             "trials INTEGER NOT NULL, steps INTEGER NOT NULL, wall_s REAL NOT NULL)")
        self.version = store.version_of("engine")

    def _key(self, setting: Setting) -> str:
        return json.dumps({"options": options_text(setting.engine.as_dict()), "push_speed": setting.push_speed,
                           "version": self.version}, sort_keys=True)

    def add(self, setting: Setting, trials: int, steps: int, wall_s: float) -> None:
        key = self._key(setting)
        if self._db is None:
            t = self._mem.setdefault(key, [0, 0, 0.0])
            t[0] += trials
            t[1] += steps
            t[2] += wall_s
            return
        with self._db:
            self._db.execute("INSERT INTO sensitivity_cost VALUES (?, ?, ?, ?) ON CONFLICT(setting) DO UPDATE SET "
                             "trials = trials + excluded.trials, steps = steps + excluded.steps, "
                             "wall_s = wall_s + excluded.wall_s", (key, trials, steps, wall_s))

    def get(self, setting: Setting) -> tuple[int, int, float]:
        key = self._key(setting)
        if self._db is None:
            return tuple(self._mem.get(key, (0, 0, 0.0)))
        row = self._db.execute("SELECT trials, steps, wall_s FROM sensitivity_cost WHERE setting = ?", (key,)).fetchone()
        return tuple(row) if row else (0, 0, 0.0)

    def close(self) -> None:
        if self._db is not None:
            self._db.close()
