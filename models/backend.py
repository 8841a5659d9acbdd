"""The contract both backends implement: one trial, many trials, one xc scan, with identical signatures.

The analytic solver (:mod:`compliant_grasp.analysis.solver`) and the engine
(:mod:`compliant_grasp.sim`) are modules that satisfy :class:`Backend`; a test
checks that their three functions' signatures equal the protocol's, so code
that takes "a backend" calls either one the same way. Each backend's options
(``SolverOptions`` or ``EngineOptions``) go by keyword, ``options=``; ``None``
means the backend's defaults.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Protocol, runtime_checkable

from .grid import XcMax
from .options import TWO_POINT, ClosureReading, FingersOption
from .params import FingerDesign, GraspObject, Scenario
from .results import TrialResult

Spec = tuple[FingerDesign, GraspObject, Scenario]


@runtime_checkable
class Backend(Protocol):
    """A backend as every caller sees it (the module-level functions of ``sim`` and ``analysis.solver``)."""

    BACKEND: str  # the name stored with each result row: 'analytic' or 'engine'

    def run_trial(self, design: FingerDesign, obj: GraspObject, scenario: Scenario,
                  reading: ClosureReading = TWO_POINT, fingers: FingersOption = FingersOption.INDEPENDENT,
                  options=None) -> TrialResult:
        """Both fingers' pushes of one trial, classified under (reading, fingers)."""

    def run_trials(self, specs: Iterable[Spec], options=None) -> Iterator[list[TrialResult]]:
        """Many trials under the default reading; each group of results is yielded as soon as it is finished.

        specs: (design, object, scenario) triples, or a :class:`TrialQueue` that
            may grow while the results are consumed.
        """

    def xc_max(self, design: FingerDesign, r: float, scenario: Scenario, reading: ClosureReading = TWO_POINT,
               fingers: FingersOption = FingersOption.INDEPENDENT, options=None, step: float = 0.01) -> XcMax:
        """``(xc)max`` [l]: xc scanned from outside in on a grid of ``step`` [l] to the first success."""
