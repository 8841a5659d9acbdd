"""What each video frame shows: both fingers' engine state and analytic pose at one common travel.

The common clock is the object's centre height in the grasper frame, ``yc``
[l] (it falls as the robot advances). Both backends record each finger's push
as a FingerPath whose travel is ``y = first_contact_yc - yc``; the engine
simulates each finger alone, so its two paths are posed together on one clock.
A finger is at rest before its push reaches it and holds its final state after
its push ended.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from compliant_grasp.models import ContactState, Finger, FingerResult

FINGERS = (Finger.RIGHT, Finger.LEFT)


@dataclass(frozen=True)
class EngineTrack:
    """One finger's engine push as a joint-state history (arrays of shape (n,), travel increasing).

    first_yc: the object's centre height in the grasper frame at first contact [l] (NaN: never touched).
    y: travel since first contact [l]; th1, th2: the finger's joint deflections [rad];
    dth1, dth2: their rates [rad/s] at the push speed.
    """

    first_yc: float
    y: np.ndarray
    th1: np.ndarray
    th2: np.ndarray
    dth1: np.ndarray
    dth2: np.ndarray

    def __post_init__(self):
        n = len(self.y)
        for name in ("y", "th1", "th2", "dth1", "dth2"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"EngineTrack.{name} has shape {arr.shape}, expected ({n},)")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @classmethod
    def from_result(cls, result: FingerResult, push_speed: float) -> "EngineTrack":
        """The track of an engine finger's recorded path; rates by finite differences in time
        (travel / push_speed [l/s])."""
        p = result.path
        if len(p) < 2:
            z = np.zeros(len(p))
            return cls(result.first_contact_yc, p.y, p.th1, p.th2, z, z)
        t = p.y / push_speed
        return cls(result.first_contact_yc, p.y, p.th1, p.th2, np.gradient(p.th1, t), np.gradient(p.th2, t))

    def at(self, yc: float) -> tuple[float, float, float, float]:
        """(th1, th2, dth1, dth2) at centre height yc, linear in travel: at rest before first contact,
        the final state (at rest) after the end."""
        if len(self.y) == 0 or not math.isfinite(self.first_yc):
            return 0.0, 0.0, 0.0, 0.0
        y = self.first_yc - yc
        if y < self.y[0]:
            return 0.0, 0.0, 0.0, 0.0
        if y > self.y[-1]:
            return float(self.th1[-1]), float(self.th2[-1]), 0.0, 0.0
        return tuple(float(np.interp(y, self.y, v)) for v in (self.th1, self.th2, self.dth1, self.dth2))


def path_pose(result: FingerResult, yc: float) -> tuple[float, float, ContactState]:
    """(th1, th2 [rad], contact state) of a finger's recorded path at centre height yc,
    interpolated linearly in travel; rest and FREE before first contact, the final
    state after the end."""
    path = result.path
    if len(path) == 0 or not math.isfinite(result.first_contact_yc):
        return 0.0, 0.0, ContactState.FREE
    y = result.first_contact_yc - yc
    if y < path.y[0]:
        return 0.0, 0.0, ContactState.FREE
    th1 = float(np.interp(y, path.y, path.th1))
    th2 = float(np.interp(y, path.y, path.th2))
    return th1, th2, path.state_at(y)


def end_height(result: FingerResult) -> float:
    """The centre height where a finger's recorded push ends [l] (NaN without contact): its final
    travel, or the last recorded step for a push that stopped on an engine error."""
    if not math.isfinite(result.first_contact_yc):
        return math.nan
    last = float(result.path.y[-1]) if len(result.path) else 0.0
    return result.first_contact_yc - max(result.travel, last)


def push_window(deciding, others, start_yc: float) -> tuple[float, float]:
    """(first, last) centre height of the video's push [l]: from start_yc to the lowest end of the
    deciding FingerResults (each backend's), or of the others when no deciding one touched."""
    ends = [e for e in map(end_height, deciding) if math.isfinite(e)]
    if not ends:
        ends = [e for e in map(end_height, others) if math.isfinite(e)]
    end = min(ends) if ends else start_yc
    return float(start_yc), float(min(end, start_yc))


def frame_heights(start_yc: float, end_yc: float, push_frames: int, hold_frames: int) -> np.ndarray:
    """The centre height of every frame, shape (push_frames + hold_frames,) [l]: evenly spaced over
    the push, then the last one repeated while the outcome is shown."""
    push = np.linspace(start_yc, end_yc, max(push_frames, 2))
    return np.concatenate([push, np.full(max(hold_frames, 0), end_yc)])
