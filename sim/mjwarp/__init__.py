"""The engine on MuJoCo Warp (MJWarp): the same pushes, detection and results as the C driver, in float32.

Public surface: :func:`run_trial`, :func:`run_trials` and :func:`xc_max` (the
signatures of :mod:`sim`'s),
``BACKEND`` (the name its results carry, so its rows are never mixed with
the C engine's), :func:`code_version`, and :func:`available` /
:func:`require` for the optional ``[warp]`` extra. Everything but the batch
(:mod:`.batch`) is the C driver's (:mod:`sim.driver`): the model each push
compiles, the start state, the per-control-step classification and snap
detection (:func:`sim.detect.decide`, on float64 host copies of the float32
state), the engine-health checks and the endings.

MJWarp runs on warp's default device: a CUDA GPU where one is present, else
the CPU (correct, but a thousand times slower per world than on a GPU).
"""

from __future__ import annotations

import functools
import importlib.util
from collections.abc import Iterable, Iterator
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from compliant_grasp.models import (
    TWO_POINT, EngineOptions, FingersOption, MissingDependencyError, TrialResult, XcMax, source_version,
)
from compliant_grasp.models.backend import Spec

from .. import api, driver
from ..model import RESULT_SOURCES
from .batch import WarpBatch

BACKEND = "mjwarp"
INSTALL = 'pip install -e ".[warp]"'
MAX_SIMS = 2048  # worlds of one batched model
# the files that decide an MJWarp result: the C driver's and this package's batch (editing the bench keeps rows)
_SOURCES = (*RESULT_SOURCES, *(Path(__file__).resolve().parent / f for f in ("__init__.py", "batch.py")))


def available() -> bool:
    """Whether MuJoCo Warp (the [warp] extra) is installed."""
    return importlib.util.find_spec("mujoco_warp") is not None and importlib.util.find_spec("warp") is not None


def require() -> None:
    """Raise :class:`MissingDependencyError` (the CLI exits 2) naming the install command when MJWarp is missing."""
    if not available():
        raise MissingDependencyError(f"--engine-impl mjwarp needs MuJoCo Warp, which is not installed; install it with: "
                             f"{INSTALL}")


def _installed(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "absent"


@functools.lru_cache(maxsize=None)
def code_version() -> str:
    """The version stored with every MJWarp row: the C driver's sources, this package's, and the installed
    mujoco-warp and warp-lang versions (a new MJWarp never reuses a row)."""
    return f"{source_version(_SOURCES)}.mjwarp{_installed('mujoco-warp')}.warp{_installed('warp-lang')}"


def run_trials(specs: Iterable[Spec], options: EngineOptions | None = None, stats: dict | None = None,
               max_sims: int = MAX_SIMS, nthread: int = 0,
               path_pack: driver.PathPack | None = None) -> Iterator[list[TrialResult]]:
    """Many trials as the worlds of one batched MJWarp model, each group as it finishes (see
    :func:`sim.driver.run_trials`); results carry ``BACKEND``. nthread is unused (warp picks its device)."""
    require()
    options = options or EngineOptions()
    batch = functools.partial(_make_batch, engine=options)
    return driver.run_trials(specs, options, max_sims=max_sims, stats=stats, batch=batch, backend=BACKEND,
                             path_pack=path_pack)


def run_trial(design, obj, scenario, reading=TWO_POINT, fingers=FingersOption.INDEPENDENT,
              options: EngineOptions | None = None) -> TrialResult:
    """One trial on MJWarp (the signature of :func:`sim.run_trial`)."""
    return api.run_trial(design, obj, scenario, reading, fingers, options, trials=run_trials)


def xc_max(design, r, scenario, reading=TWO_POINT, fingers=FingersOption.INDEPENDENT,
           options: EngineOptions | None = None, step: float = 0.01, progress=None) -> XcMax:
    """(xc)max on MJWarp: the C engine's scan (:func:`sim.xc_max`)."""
    return api.xc_max(design, r, scenario, reading, fingers, options, step, progress, trials=run_trials)


def _make_batch(template, nsim: int, nthread: int, engine: EngineOptions) -> WarpBatch:
    return WarpBatch(template, nsim, nthread, engine)


__all__ = ["BACKEND", "INSTALL", "MAX_SIMS", "WarpBatch", "available", "code_version", "require", "run_trial",
           "run_trials", "xc_max"]
