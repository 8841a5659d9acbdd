"""One simulation on a plain ``MjData``: the driver's reference stepping (``mujoco.mj_step`` in a Python loop).

The batch is checked and benchmarked against it (``run_trials(..., plain=True)``); it decides no stored result.
"""

from __future__ import annotations

import mujoco
import numpy as np


class PlainData:
    """One simulation on a plain MjData, with the part of Batch's interface the driver uses.

    Stepping is a Python loop over ``mujoco.mj_step``: the slow reference the
    batch is checked and benchmarked against.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self._time = np.zeros(1)

    def set_models(self, models) -> None:
        (self.model,) = models  # same layout, so the one MjData serves it

    def reset(self, ids=None) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self._time[0] = 0.0

    def forward(self, ids=None) -> None:
        mujoco.mj_forward(self.model, self.data)

    def bind(self, name: str) -> np.ndarray:
        return self._time if name == "time" else getattr(self.data, name)[None]

    @property
    def warning(self) -> np.ndarray:
        return np.array([[[w.number, w.lastinfo] for w in self.data.warning]], dtype=float)

    def step(self, ids, nstep: int = 1) -> None:
        for _ in range(nstep):
            mujoco.mj_step(self.model, self.data)
        self._time[0] = self.data.time

    def error(self, sim: int) -> str:
        return ""
