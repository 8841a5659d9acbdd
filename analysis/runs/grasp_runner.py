"""The engine's grasp tests as the grasp study runs them (problem.md section 8).

A :class:`GraspRunner` maps a list of ``(spec, stop_rule)`` pairs to groups of
finished :class:`store.grasp_table.GraspRow` (each group committed at once).
Its options and version are part of every row's key.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from compliant_grasp.analysis.store.grasp_table import GraspRow
from compliant_grasp.analysis.store.result_store import trial_key
from compliant_grasp.analysis.store.versions import version_of
from compliant_grasp.models import Spec

GraspSpec = tuple[Spec, str]  # ((design, object, scenario), stop rule)


@dataclass
class GraspRunner:
    """The grasp tests as the study sees them.

    name: the backend that pushed ('engine'); engine_options, grasp_options: part of every row's key.
    version: the version of the code that decides a grasp test (part of every key).
    run: maps a list of grasp specs to an iterator of lists of finished rows (keys not yet set).
    """

    name: str
    engine_options: dict | None
    grasp_options: dict | None
    version: str
    run: Callable[[list[GraspSpec]], Iterator[list[GraspRow]]]

    def trial_key(self, design, obj, scenario) -> str:
        """The key the trials table gives this push (the sweep's row of the same push, if it ran)."""
        return trial_key(self.name, design, obj, scenario, self.engine_options, version_of(self.name))
