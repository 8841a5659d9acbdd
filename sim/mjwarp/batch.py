"""A batch of finger pushes on MuJoCo Warp: one batched model, one world per slot.

:class:`WarpBatch` has the interface of ``mujoco.batch.Batch`` that the driver
uses (``set_models``, ``reset``, ``forward``, ``bind``, ``warning``, ``step``,
``error``), so :mod:`sim.driver` loads the pushes, classifies them with
:func:`sim.detect.decide` and builds the results exactly as for the C engine.

Design parameters per world: every slot's model is compiled by the C compiler
(:func:`sim.model.finger_model`), and MJWarp holds one model whose fields a
design changes have one row per world (``put_model(..., batch_sizes=...)``).
Which fields those are is found by comparing the converted models of three
designs that differ in every parameter (:func:`varying_fields`); each slot's
rows are copied from its own C-compiled model's conversion, derived fields
(invweight0, acc0, aabb, rbound) included. A model that differs from the
template in a field outside that set is refused (:class:`SharedFieldError`),
never run with the template's value.

The host holds float64 mirrors of the arrays the driver binds. MJWarp computes
in float32: the state is read back after every control step (the driver's
detection runs on the host) and ctrl is written back before the next. Idle and
finished worlds are parked: their object moved far away and their drives off,
so they hold no contacts and cannot overflow the shared contact pool.

Engine health: MJWarp has no ``mjData.warning``; its per-world overflow bits
(``Data.overflow``) stand in for it, mapped onto MuJoCo's warning of the same
meaning (contact pool or constraint rows full, bad qacc), so an overflow ends
the push as an engine error exactly as a C warning does. The solver's
iteration-limit bits are not errors (the C engine has no warning for them;
float32 never reaches the 1e-10 tolerance, so every step uses all iterations).
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from compliant_grasp.models import CompliantGraspError, EngineOptions, FingerDesign, Scenario
from compliant_grasp.models import Link1Policy

from ..model import finger_model

PARK = (0.0, 1.0e3, 0.0)  # where an idle world's object waits, far from any finger [l]
BOUND = ("qpos", "qvel", "ctrl", "time", "mocap_pos", "sensordata")  # the arrays the driver binds
# (MJWarp overflow bit name, the MuJoCo warning it stands for)
OVERFLOW_WARNINGS = (("NEFC", mujoco.mjtWarning.mjWARN_CNSTRFULL), ("NJMAX_NNZ", mujoco.mjtWarning.mjWARN_CNSTRFULL),
                     ("BROADPHASE", mujoco.mjtWarning.mjWARN_CONTACTFULL),
                     ("NARROWPHASE", mujoco.mjtWarning.mjWARN_CONTACTFULL),
                     ("CCD", mujoco.mjtWarning.mjWARN_CONTACTFULL), ("BADQACC", mujoco.mjtWarning.mjWARN_BADQACC))
# designs, radii and scenarios differing from each other in every parameter a model is built from
_PROBES = ((FingerDesign(20.0, 30.0, 0.5, 1.7, 1.3), 0.37, Scenario(mu=1.3, push_speed=0.07)),
           (FingerDesign(50.0, 10.0, 3.0, 0.6, 0.8), 0.61, Scenario(mu=0.7, push_speed=0.13,
                                                                      link1_policy=Link1Policy.ACTUATE)))


class SharedFieldError(CompliantGraspError):
    """A model differs from the batch's template in a field MJWarp shares among its worlds."""


def _warp():
    import warp  # noqa: PLC0415 (the [warp] extra: imported where a batch is made, not with the package)

    warp.config.quiet = True  # no line per kernel module loaded
    warp.config.log_level = warp.LOG_ERROR  # no greeting on stdout (a --json command prints one object there)
    return warp


def _mjw():
    import mujoco_warp  # noqa: PLC0415

    return mujoco_warp


def _array_fields(wm) -> dict[str, np.ndarray]:
    """Every array field of a converted (single-world) model, on the host."""
    warp = _warp()
    return {f.name: getattr(wm, f.name).numpy() for f in dataclasses.fields(wm)
            if isinstance(getattr(wm, f.name), warp.array)}


@functools.lru_cache(maxsize=4096)
def _converted(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """A C-compiled model converted by ``put_model``: its array fields (one world's rows)."""
    return _array_fields(_mjw().put_model(model))


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all((a == b) | ((a != a) & (b != b))))


def _batchable(name: str) -> bool:
    from mujoco_warp._src import types, warp_util  # noqa: PLC0415

    spec = {f.name: f.type for f in dataclasses.fields(types.Model)}.get(name)
    return spec is not None and warp_util.is_array_spec(spec) and getattr(spec, "shape", ())[:1] == ("*",)


def varying_fields(template: mujoco.MjModel, engine: EngineOptions) -> tuple[str, ...]:
    """The model fields a design, radius or scenario changes: those differing among the template's conversion
    and the probes' (every one a per-world field of the batched model)."""
    base = _converted(template)
    out = set()
    for design, r, scenario in _PROBES:
        other = _converted(finger_model(design, r, scenario, engine))
        out |= {k for k, v in base.items() if not _same(v, other[k])}
    unbatchable = sorted(k for k in out if not _batchable(k))
    if unbatchable:
        raise SharedFieldError(f"MJWarp shares these fields among worlds, but designs change them: {unbatchable}")
    return tuple(sorted(out))


class WarpBatch:
    """nsim worlds of one batched MJWarp model; host mirrors of the bound arrays (see the module text)."""

    def __init__(self, template: mujoco.MjModel, nsim: int, nthread: int = 0, engine: EngineOptions | None = None):
        warp, mjw = _warp(), _mjw()
        warp.init()
        self.template, self.nsim = template, nsim
        self.fields = varying_fields(template, engine or EngineOptions())
        self._shared = {k: v for k, v in _converted(template).items() if k not in self.fields}
        self.m = mjw.put_model(template, batch_sizes={k: nsim for k in self.fields})
        self.m.opt.warn_overflow = 0  # overflows are read from Data.overflow, not printed
        self.d = mjw.make_data(template, nworld=nsim)
        self._models: list[mujoco.MjModel | None] = [None] * nsim
        self.host = {name: getattr(self.d, name).numpy().astype(np.float64) for name in BOUND}
        self._bits = np.array([int(getattr(mjw.OverflowType, b)) for b, _ in OVERFLOW_WARNINGS])
        self._codes = np.array([int(w) for _, w in OVERFLOW_WARNINGS])
        self._warning = np.zeros((nsim, int(mujoco.mjtWarning.mjNWARNING), 2))
        self._parked = np.ones(nsim, dtype=bool)
        self.host["mocap_pos"][:] = PARK
        self._upload(("mocap_pos", "ctrl", "qvel"))

    # -- the Batch interface --------------------------------------------------------------------------------------
    def bind(self, name: str) -> np.ndarray:
        return self.host[name]

    @property
    def warning(self) -> np.ndarray:
        """(nsim, mjNWARNING, 2): the overflow bits of each world as MuJoCo's warning counters."""
        return self._warning

    def error(self, sim: int) -> str:
        return ""

    def set_models(self, models) -> None:
        """Copy each changed slot's per-world fields from its C-compiled model (refusing shared-field changes)."""
        changed = [w for w, mjm in enumerate(models) if mjm is not self._models[w]]
        if not changed:
            return
        rows = {}
        for w in changed:
            mjm = models[w]
            rows[w] = conv = _converted(mjm)
            self._check_shared(conv)
            self._models[w] = mjm
        for name in self.fields:
            arr = getattr(self.m, name)
            host = arr.numpy()
            for w in changed:
                host[w] = rows[w][name][0]
            arr.assign(host)

    def reset(self, ids=None) -> None:
        """Reset the given worlds (state, time, warm start, overflow bits) and read their state back."""
        warp, mjw = _warp(), _mjw()
        ids = np.arange(self.nsim) if ids is None else np.asarray(ids, dtype=np.int64)
        mask = np.zeros(self.nsim, dtype=bool)
        mask[ids] = True
        mjw.reset_data(self.m, self.d, reset=warp.array(mask, dtype=bool))
        for name in BOUND:
            self.host[name][ids] = getattr(self.d, name).numpy()[ids]
        self._warning[ids] = 0.0
        self._parked[ids] = False

    def forward(self, ids=None) -> None:
        """Write the host state of the given worlds (the driver's start state) to the device.

        MJWarp's forward pass runs every world, and a running world's sensors must stay those of its last
        substep, so none is run here: a world's sensors are first read after its first step, whose forward
        pass computes them from this state (as the C driver's first decision reads them)."""
        self._upload(("qpos", "qvel", "ctrl", "mocap_pos"))

    def step(self, ids, nstep: int = 1) -> None:
        """Step every world nstep substeps (the worlds not in ids parked), then read the state back."""
        mjw = _mjw()
        running = np.zeros(self.nsim, dtype=bool)
        running[np.asarray(ids, dtype=np.int64)] = True
        newly = ~running & ~self._parked
        if newly.any():
            self._parked |= newly
            self.host["mocap_pos"][newly] = PARK
            self.host["qvel"][newly] = 0.0
            self._upload(("mocap_pos", "qvel"))
        self.host["ctrl"][self._parked] = 0.0
        self._upload(("ctrl",))
        for _ in range(nstep):
            mjw.step(self.m, self.d)
        for name in ("qpos", "qvel", "time", "sensordata"):
            self.host[name][:] = getattr(self.d, name).numpy()
        bits = self.d.overflow.numpy()
        self._warning[:, :, 0] = 0.0
        for bit, code in zip(self._bits, self._codes):
            self._warning[:, code, 0] += (bits & bit) != 0

    # -- helpers ---------------------------------------------------------------------------------------------------
    def _upload(self, names) -> None:
        for name in names:
            arr = getattr(self.d, name)
            arr.assign(self.host[name].astype(np.float32))

    def _check_shared(self, conv: dict[str, np.ndarray]) -> None:
        for k, v in self._shared.items():
            if not _same(v, conv[k]):
                raise SharedFieldError(f"MJWarp batch: field {k} differs from the template's, but its worlds "
                                       "share it (not a per-world field)")
