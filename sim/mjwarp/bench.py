"""MJWarp throughput: one full batch of the engine bench's pushes, stepped with and without the driver's detection.

The pushes are those of :func:`sim.bench.bench_specs` (every cell of the
15-degree grid, six xc values per cell), the first ``batch`` of them (cycled
when there are fewer), loaded as the driver loads them. (a) raw: every world
stepped together for ``control_steps`` control steps; (b) sweep: the driver's
control step (step, read-back, :func:`sim.detect.decide`), counting only the
substeps of pushes still running, as a sweep does. Kernels are compiled (or
loaded from warp's cache) before timing. (c) the same pushes and control
steps on MuJoCo's C engine (``mujoco.batch``, every CPU thread), measured in
the same run as (b), so ``mjwarp_over_c`` is a ratio of one run.
"""

from __future__ import annotations

import functools
import time
from importlib.metadata import version

import numpy as np

from compliant_grasp.models import EngineOptions, ParameterError

from ..bench import RAW_XC_PER_CELL, bench_specs
from ..driver import _pushes_of, _Slots
from ..model import finger_model
from . import batch as warp_batch

CPU_BATCH, GPU_BATCH = 512, 2048  # default worlds per batch on each kind of device
WARMUP_STEPS = 3


def _device() -> str:
    return str(warp_batch._warp().get_device())


def bench(batch: int | None = None, control_steps: int = 100, engine: EngineOptions | None = None) -> dict:
    """World-steps per second on warp's default device, raw and with detection, for one batch size."""
    if batch is not None and not (isinstance(batch, int) and batch >= 1):
        raise ParameterError(f"batch={batch!r} is out of range; valid: an integer >= 1")
    engine = engine or EngineOptions()
    warp = warp_batch._warp()
    warp.init()
    device = _device()
    size = batch or (CPU_BATCH if device == "cpu" else GPU_BATCH)
    pushes = [p for t, spec in enumerate(bench_specs(per_cell=RAW_XC_PER_CELL)) for p in _pushes_of(t, spec, engine)[0]]
    pushes = [pushes[i % len(pushes)] for i in range(size)]
    make = functools.partial(warp_batch.WarpBatch, engine=engine)
    slots = _Slots(size, finger_model(pushes[0].design, pushes[0].r, pushes[0].scenario, engine), engine, 0,
                   batch=lambda template, n, threads: make(template, n, threads))
    sweep_s, sweep_steps = _timed_sweep(slots, pushes, control_steps)
    every = np.arange(size, dtype=np.int32)
    t = time.perf_counter()
    for _ in range(control_steps):
        slots.batch.step(every, nstep=engine.check_every)
    raw_s = time.perf_counter() - t
    raw_rate = size * control_steps * engine.check_every / raw_s
    sweep_rate = sweep_steps / sweep_s
    c_rate = _c_rate(pushes, engine, control_steps)
    return {
        "impl": "mjwarp",
        "device": device,
        "batch_size": size,
        "steps_per_s": sweep_rate,
        "raw_steps_per_s": raw_rate,
        "sweep_over_raw": sweep_rate / raw_rate,
        "c_steps_per_s": c_rate,
        "mjwarp_over_c": sweep_rate / c_rate,
        "ms_per_control_step": 1e3 * sweep_s / control_steps,
        "control_steps": control_steps,
        "running_share": sweep_steps / (size * control_steps * engine.check_every),
        "mujoco_warp": version("mujoco-warp"),
        "warp": version("warp-lang"),
        "gpu": "measured" if device != "cpu" else "not measured (no GPU: warp's cpu device)",
    }


def _c_rate(pushes, engine: EngineOptions, control_steps: int) -> float:
    """Substeps per second of the same pushes in the driver's control step on MuJoCo's C batch (all threads)."""
    size = len(pushes)
    slots = _Slots(size, finger_model(pushes[0].design, pushes[0].r, pushes[0].scenario, engine), engine, 0)
    seconds, steps = _timed_sweep(slots, pushes, control_steps)
    return steps / seconds


def _timed_sweep(slots: _Slots, pushes, control_steps: int) -> tuple[float, int]:
    """(seconds, substeps) of control_steps driver control steps over the loaded pushes, after a warm-up."""
    slots.load(np.arange(len(pushes)), pushes)
    for _ in range(WARMUP_STEPS):
        slots.step()
    steps0, t = slots.steps, time.perf_counter()
    for _ in range(control_steps):
        slots.step()
    return time.perf_counter() - t, slots.steps - steps0
