"""Close the loop: controller and plant, sample by sample, with the record of every step."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ClosedLoopInterrupted
from .controller import MPCController, MPCStep
from .plant import Plant, PlantStep

log = logging.getLogger("pyrobocop")


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A closed-loop run: ``times`` (N+1) of the samples, the plant's ``states`` (N+1, n_d) at them, the applied
    ``controls`` (N, n_u), and per sample the controller's ``steps`` and the plant's ``plant_steps``."""

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    steps: tuple[MPCStep, ...]
    plant_steps: tuple[PlantStep, ...]

    @property
    def wall_s(self) -> np.ndarray:
        """Wall time of every controller step (s)."""
        return np.array([s.wall_s for s in self.steps])

    @property
    def iterations(self) -> np.ndarray:
        return np.array([s.iterations for s in self.steps])

    @property
    def fallbacks(self) -> int:
        """Steps whose solve failed (their control came from the shifted previous plan)."""
        return sum(s.fallback for s in self.steps)

    def timing(self) -> dict[str, float]:
        """Median, 95th percentile and maximum of the per-step wall time (s), and the median IPOPT iterations."""
        w = self.wall_s
        return {"median_s": float(np.median(w)), "p95_s": float(np.percentile(w, 95)), "max_s": float(w.max()),
                "median_iterations": float(np.median(self.iterations))}

    def plot(self, out: str | Path | None = None, *, state_names: Sequence[str] | None = None,
             control_names: Sequence[str] | None = None, modes: Sequence[str] | None = None,
             reference: np.ndarray | None = None, title: str = "") -> Any:
        """The closed-loop figure: states per unit against ``reference`` (N+1, n_d), the applied controls, the mode
        of each step (``modes``, one label per step, e.g. the contact state; default: solved or fallback) and the
        per-step time. Names default to ``x[i]`` / ``u[j]`` (write units in brackets: ``"θ [rad]"``). With ``out``
        the figure is written to ``out/closed_loop.png`` and that path is returned, else the ``Figure``."""
        from ..viz.figure import save_figure
        from ..viz.mpc import plot_closed_loop

        fig = plot_closed_loop(self, state_names=state_names or [f"x[{i}]" for i in range(self.states.shape[1])],
                               control_names=control_names or [f"u[{j}]" for j in range(self.controls.shape[1])],
                               modes=modes, reference=reference, title=title)
        return fig if out is None else save_figure(fig, Path(out) / "closed_loop.png")


def run_closed_loop(controller: MPCController, plant: Plant, x0, duration: float, *, t0: float = 0.0,
                    progress_every: int = 0) -> ClosedLoop:
    """Run ``duration`` seconds from ``x0``: at each sample the controller gets the state the plant returned (its
    measurement) and the plant advances one sampling time with the control held. ``progress_every`` > 0 logs every
    n-th step. A plant with ``check_sampling_time(dt)`` is asked first whether the controller's sampling time is its
    own.

    The finished steps are never lost: when the controller or the plant raises in step k, the exception reaches
    the caller unchanged (its type and message) with the attribute ``closed_loop``, the ``ClosedLoop`` of steps
    0..k-1 (the same numbers an uninterrupted run has there); Ctrl-C raises ``ClosedLoopInterrupted`` (a
    ``KeyboardInterrupt``) carrying it as ``.loop``."""
    dt = controller.sampling_time
    if not isinstance(plant, Plant):
        raise TypeError(f"run_closed_loop: the plant {type(plant).__name__} has no step(x, control, t, y_plan) "
                        "method (see pyrobocop.mpc.Plant)")
    check = getattr(plant, "check_sampling_time", None)
    if check is not None:  # a plant built for its own sampling time (MuJoCoPlant) refuses another
        check(dt)
    n = int(round(duration / dt))
    x = np.asarray(x0, dtype=float).copy()
    states: list[np.ndarray] = [x]
    steps: list[MPCStep] = []
    plant_steps: list[PlantStep] = []
    n_u = controller.compiled.spec.n_u

    def record() -> ClosedLoop:
        done = len(steps)
        controls = np.asarray([s.control for s in steps], dtype=float).reshape(done, n_u)
        return ClosedLoop(times=t0 + dt * np.arange(done + 1), states=np.array(states), controls=controls,
                          steps=tuple(steps), plant_steps=tuple(plant_steps))

    k = 0
    try:
        controller.reset()
        for k in range(n):
            t = t0 + k * dt
            step = controller.step(x, t)
            y_plan = step.solution.y[0, 0] if step.solution.y.size else None
            moved = plant.step(x, step.control, t, y_plan=y_plan)
            x = moved.x
            steps.append(step)
            plant_steps.append(moved)
            states.append(x)
            if progress_every and (k + 1) % progress_every == 0:
                log.info("  MPC step %d/%d  t = %.2f s  %.1f ms  %d iterations%s", k + 1, n, t, 1e3 * step.wall_s,
                         step.iterations, "  (fallback)" if step.fallback else "")
    except KeyboardInterrupt as stop:
        raise ClosedLoopInterrupted(record(), k, stop) from stop
    except Exception as exc:  # re-raised unchanged, with the finished steps attached
        setattr(exc, "closed_loop", record())  # noqa: B010 (an attribute the exception's class does not declare)
        add_note = getattr(exc, "add_note", None)  # Python 3.11+
        if add_note is not None:
            add_note(f"run_closed_loop: step {k} (t = {t0 + k * dt:g} s) raised; the {len(steps)} finished "
                     "step(s) are in the exception's .closed_loop")
        raise
    return record()
