"""The entry points a researcher calls, each returning a small result with a one-line repr.

Each function builds the parameter objects of :mod:`compliant_grasp.models` (which check every value and
name the one out of range) and calls the same library function as the ``compliant-grasp`` command, so the
results are the command's. Angles in degrees, lengths in link lengths l.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from compliant_grasp.analysis.jobs import run_sweeps
from compliant_grasp.analysis.runs import BACKEND_MODULES, SweepSummary, backend_module
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.models import (
    ClosureReading, FingerDesign, FingersOption, GraspObject, JamRule, Link1Policy, Scenario,
    SweepGrid, TrialResult, XcMax,
)

_backend = backend_module


def _scenario(mu, link1_policy, jam_rule) -> Scenario:
    return Scenario(mu=mu, link1_policy=Link1Policy.parse(link1_policy), jam_rule=JamRule.parse(jam_rule))


def _design_text(d: FingerDesign) -> str:
    return f"{d.phi1_deg:g}/{d.phi2_deg:g} deg, k1/k2 {d.k_ratio:g}"


@dataclass(frozen=True)
class Trial:
    """One trial on one backend; ``result`` is the full :class:`~compliant_grasp.models.TrialResult`."""

    result: TrialResult

    @property
    def outcome(self) -> str | None:
        """The trial's outcome under its reading (problem.md section 4), None for an engine error."""
        outcome = self.result.outcome
        return outcome.value if outcome is not None else None

    def to_dict(self) -> dict:
        """Every field at full precision (the command's ``trial --json``)."""
        return self.result.to_json()

    def __repr__(self) -> str:
        r, f = self.result, self.result.deciding
        contact = f"first contact {f.first_contact.value}" + (f", travel {f.travel:.3f} l" if math.isfinite(f.travel) else "")
        return (f"Trial({r.backend}, {_design_text(r.design)}, r {r.obj.r:g} l, xc {r.obj.xc:g} l: "
                f"{self.outcome or 'error'}; {f.finger.value} finger decides, {contact})")


@dataclass(frozen=True)
class Scan:
    """A design's workspace scan; ``scan`` is the full :class:`~compliant_grasp.models.XcMax`."""

    backend: str
    design: FingerDesign
    r: float
    scan: XcMax

    @property
    def xc_max(self) -> float | None:
        """The largest grid xc with success [l], None when none succeeds."""
        return self.scan.xc_max

    @property
    def outcome_beyond(self) -> str | None:
        return self.scan.outcome_beyond.value if self.scan.outcome_beyond is not None else None

    def __repr__(self) -> str:
        found = "no success" if self.xc_max is None else f"(xc)max {self.xc_max:g} l"
        return (f"Scan({self.backend}, {_design_text(self.design)}, r {self.r:g} l: {found}, "
                f"beyond it {self.outcome_beyond}; {len(self.scan.xcs)} trials)")


@dataclass(frozen=True)
class Sweep:
    """What a sweep did: one :class:`SweepSummary` per backend and link-1 policy."""

    store: str
    summaries: tuple[SweepSummary, ...]

    @property
    def trials_run(self) -> int:
        return sum(s.trials_run for s in self.summaries)

    @property
    def errors(self) -> int:
        return sum(s.errors for s in self.summaries)

    def __repr__(self) -> str:
        stored = sum(s.skipped_stored for s in self.summaries)
        return (f"Sweep({self.store}: {len(self.summaries)} sweeps, {self.trials_run} trials run, "
                f"{stored} already stored, {self.errors} errors)")


def trial(phi1: float, phi2: float, k_ratio: float = 1.0, *, r: float, xc: float, backend: str = "analytic",
          mu: float = 2.0, closure: str = "two_point", link1_policy: str = "push", fingers: str = "independent",
          jam_rule: str = "snap") -> Trial:
    """One trial (both fingers) of design phi1/phi2 [deg], k1/k2 against an object of radius r at xc [l]."""
    result = _backend(backend).run_trial(FingerDesign(phi1, phi2, k_ratio), GraspObject(r, xc),
                                         _scenario(mu, link1_policy, jam_rule), reading=ClosureReading.parse(closure),
                                         fingers=FingersOption.parse(fingers))
    return Trial(result)


def xcmax(phi1: float, phi2: float, k_ratio: float = 1.0, *, r: float, backend: str = "analytic", mu: float = 2.0,
          closure: str = "two_point", link1_policy: str = "push", fingers: str = "independent",
          jam_rule: str = "snap") -> Scan:
    """The workspace (xc)max of a design for objects of radius r [l] (problem.md section 5.2)."""
    design = FingerDesign(phi1, phi2, k_ratio)
    scan = _backend(backend).xc_max(design, r, _scenario(mu, link1_policy, jam_rule),
                                    reading=ClosureReading.parse(closure), fingers=FingersOption.parse(fingers))
    return Scan(backend, design, r, scan)


def sweep(store: str, *, phi_step: float = 5.0, k_ratios=(0.1, 1.0, 10.0), radii=(0.1, 0.5, 0.9), mu: float = 2.0,
          xc_step: float = 0.01, backend: str = "both", link1_policy: str = "push", jam_rule: str = "snap",
          stream=None) -> Sweep:
    """Every trial of a design grid that the store lacks, on one or both backends (progress on stream, stderr)."""
    backends = tuple(BACKEND_MODULES) if backend == "both" else (_backend(backend).BACKEND,)
    policies = ("push", "actuate") if link1_policy == "both" else (Link1Policy.parse(link1_policy).value,)
    grid = SweepGrid(phi_step, tuple(k_ratios), tuple(radii), mu, xc_step)
    summaries = run_sweeps(grid, backends, policies, store, stream=stream or sys.stderr,
                           jam_rule=JamRule.parse(jam_rule))
    return Sweep(str(store), tuple(summaries))


COLUMNS = ("backend", "phi1", "phi2", "k_ratio", "r", "xc", "mu", "link1_policy", "jam_rule", "outcome", "finger",
           "first_contact", "travel", "theta1_deg", "theta2_deg", "status")
_FLOAT_COLUMNS = ("phi1", "phi2", "k_ratio", "r", "xc", "mu", "travel", "theta1_deg", "theta2_deg")


def _record(stored) -> dict:
    t = stored.trial()
    f, outcome = t.deciding, t.outcome
    return {
        "backend": stored.backend, "phi1": stored.design.phi1_deg, "phi2": stored.design.phi2_deg,
        "k_ratio": stored.design.k_ratio, "r": stored.obj.r, "xc": stored.obj.xc, "mu": stored.scenario.mu,
        "link1_policy": stored.scenario.link1_policy.value, "jam_rule": stored.scenario.jam_rule.value,
        "outcome": outcome.value if outcome is not None else None, "finger": f.finger.value,
        "first_contact": f.first_contact.value, "travel": f.travel,
        "theta1_deg": math.degrees(f.theta1), "theta2_deg": math.degrees(f.theta2), "status": t.status.value,
    }


def read_store(store: str, backend: str | None = None, as_arrays: bool = False):
    """The stored trials (of one backend) under the default reading, in insertion order.

    Returns a list of plain dicts, one per trial (columns: backend, phi1, phi2 [deg], k_ratio, r, xc [l], mu,
    link1_policy, jam_rule, outcome, finger, first_contact, travel [l], theta1_deg, theta2_deg, status); with
    as_arrays, one numpy array per column instead (floats as float64, the rest as str, a missing outcome "").
    Opens the store read-only: it is never created or changed.
    """
    with ResultStore(store, readonly=True) as db:
        records = [_record(s) for s in db.trials(None if backend is None else _backend(backend).BACKEND)]
    if not as_arrays:
        return records
    return {n: (np.array([rec[n] for rec in records], dtype=float) if n in _FLOAT_COLUMNS
                else np.array(["" if rec[n] is None else rec[n] for rec in records], dtype=str)) for n in COLUMNS}
