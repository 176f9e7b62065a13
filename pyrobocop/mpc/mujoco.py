"""MuJoCo as the plant of a closed loop: the controller's plan applied to a MuJoCo model, with MuJoCo's own
integrator and contacts.

``MuJoCoPlant(model, sampling_time)`` takes an ``mujoco.MjModel``, a path to an MJCF (or URDF) file or MJCF text.
Each ``step`` holds the control in ``data.ctrl`` for ``sampling_time / model.opt.timestep`` MuJoCo steps (a whole
number, checked) and returns the state at the end. MuJoCo's state (``qpos``, ``qvel``, warm-started contact
forces, actuator states) is kept from one step to the next: it is overwritten from the controller's ``x`` only on
the first step, after ``reset``, or when ``x`` is not the measurement this plant returned last (someone moved the
state, e.g. a push), so measurement noise never enters the simulation. The state maps default to x = (qpos, qvel)
(length nq + nv: with a free or ball joint qpos holds a quaternion, nq ≠ nv); give ``to_mujoco`` /
``from_mujoco`` for any other coordinates. ``noise_std`` adds Gaussian noise (seeded) to the returned
measurement; ``PlantStep.states`` holds the true states at every MuJoCo step.

Needs the ``mujoco`` package (``pip install 'pyrobocop[robotics]'``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .plant import PlantStep

ToMuJoCo = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
FromMuJoCo = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:
        raise ImportError("MuJoCoPlant needs MuJoCo: pip install 'pyrobocop[robotics]' (or pip install mujoco)",
                          name="mujoco") from exc
    return mujoco


def load_model(model: Any) -> Any:
    """An ``MjModel`` from an ``MjModel``, a path (MJCF or URDF) or MJCF text."""
    mujoco = _mujoco()
    if isinstance(model, mujoco.MjModel):
        return model
    text = str(model)
    if text.lstrip().startswith("<"):
        return mujoco.MjModel.from_xml_string(text)
    path = Path(model)
    if not path.is_file():
        raise FileNotFoundError(f"MuJoCoPlant: no such model file {path}")
    return mujoco.MjModel.from_xml_path(str(path))


class MuJoCoPlant:
    """The true system simulated by MuJoCo (see the module docstring).

    ``sampling_time`` [s] must be a whole number of ``model.opt.timestep``; ``run_closed_loop`` checks that it is
    the controller's (``check_sampling_time``). ``disturbance(t, x) -> dx`` adds a change of state (in the
    controller's coordinates) at the start of a sample, like ``ProtocolPlant``'s."""

    def __init__(self, model: Any, sampling_time: float, *, to_mujoco: ToMuJoCo | None = None,
                 from_mujoco: FromMuJoCo | None = None, noise_std: float | np.ndarray = 0.0, seed: int = 0,
                 disturbance: Callable[[float, np.ndarray], np.ndarray] | None = None) -> None:
        mujoco = _mujoco()
        self.model = load_model(model)
        self.data = mujoco.MjData(self.model)
        self._step_fn, self._forward = mujoco.mj_step, mujoco.mj_forward
        dt = float(self.model.opt.timestep)
        if not (math.isfinite(sampling_time) and sampling_time > 0):
            raise ValueError(f"MuJoCoPlant(sampling_time={sampling_time!r}): expected a number > 0")
        n = round(sampling_time / dt)
        if n < 1 or abs(n * dt - sampling_time) > 1e-9 * max(1.0, sampling_time):
            raise ValueError(f"MuJoCoPlant(sampling_time={sampling_time!r}): not a whole number of the model's "
                             f"timestep {dt!r} s ({sampling_time / dt:.6g} steps); change either")
        self.sampling_time, self.substeps = float(sampling_time), int(n)
        nq, nv = self.model.nq, self.model.nv
        self.to_mujoco = to_mujoco or (lambda x: (x[:nq], x[nq:nq + nv]))
        self.from_mujoco = from_mujoco or (lambda qpos, qvel: np.concatenate([qpos, qvel]))
        self._default_maps = to_mujoco is None
        self.noise_std = np.asarray(noise_std, dtype=float)
        if np.any(self.noise_std < 0) or not np.all(np.isfinite(self.noise_std)):
            raise ValueError(f"MuJoCoPlant(noise_std={noise_std!r}): expected finite numbers >= 0")
        self.rng = np.random.default_rng(seed)
        self.disturbance = disturbance
        self._last: np.ndarray | None = None
        #: how many steps set MuJoCo's state from the controller's x (1 in an undisturbed loop)
        self.resets = 0

    def check_sampling_time(self, sampling_time: float) -> None:
        """Raise ``ValueError`` unless the controller's ``sampling_time`` is this plant's."""
        if abs(float(sampling_time) - self.sampling_time) > 1e-9 * max(1.0, self.sampling_time):
            raise ValueError(f"MuJoCoPlant: the controller samples every {sampling_time!r} s but the plant was "
                             f"built for {self.sampling_time!r} s ({self.substeps} MuJoCo steps)")

    def reset(self) -> None:
        """Forget the kept state: the next ``step`` starts from the x it is given."""
        self._last = None

    def _set_state(self, x: np.ndarray) -> None:
        qpos, qvel = (np.asarray(v, dtype=float).reshape(-1) for v in self.to_mujoco(x))
        if qpos.shape != (self.model.nq,) or qvel.shape != (self.model.nv,):
            hint = (f"x has {x.size} entries; the default map expects nq + nv = {self.model.nq + self.model.nv}"
                    if self._default_maps else "check to_mujoco")
            raise ValueError(f"MuJoCoPlant: to_mujoco(x) gave qpos {qpos.shape}, qvel {qvel.shape}; the model has "
                             f"nq = {self.model.nq}, nv = {self.model.nv} ({hint})")
        self.data.qpos[:], self.data.qvel[:] = qpos, qvel
        self._forward(self.model, self.data)
        self.resets += 1

    def state(self) -> np.ndarray:
        """The true state in the controller's coordinates."""
        return np.asarray(self.from_mujoco(self.data.qpos.copy(), self.data.qvel.copy()), dtype=float)

    def step(self, x: np.ndarray, control: np.ndarray, t: float, y_plan: np.ndarray | None = None) -> PlantStep:
        """One sampling time from ``x`` (see the module docstring) with ``control`` in ``data.ctrl``."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if self._last is None or x.shape != self._last.shape or not np.array_equal(x, self._last):
            self._set_state(x)
        kick = None
        if self.disturbance is not None:
            kick = np.asarray(self.disturbance(t, self.state()), dtype=float)
            if np.any(kick):
                self._set_state(self.state() + kick)
        u = np.asarray(control, dtype=float).reshape(-1)
        if u.shape != (self.model.nu,):
            raise ValueError(f"MuJoCoPlant: the control has {u.size} entries; the model has nu = {self.model.nu} "
                             "actuators")
        self.data.ctrl[:] = u
        states, applied = [self.state()], []
        for _ in range(self.substeps):
            self._step_fn(self.model, self.data)
            states.append(self.state())
            applied.append(self.data.actuator_force.copy())
        true = states[-1]
        measured = true + self.rng.normal(size=true.shape) * self.noise_std if np.any(self.noise_std) else true
        self._last = measured.copy()
        return PlantStep(x=measured, states=np.array(states), u=np.array(applied), kick=kick)
