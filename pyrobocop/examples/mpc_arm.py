"""Closed-loop MPC of the 7-joint arm against MuJoCo with a model error (``pyrobocop mpc arm_mujoco``).

The controller is an ``ArmProblem`` of the bundled chain on a fixed horizon (``horizon`` elements of
``sampling_time`` s): Σ w (q − q_goal)² + costs on torques and joint rates, torque and position limits, inverse
dynamics in implicit form (the speed limits are not bounds: a measured speed above them would make every plan
infeasible). The plant is MuJoCo (``MuJoCoPlant``) simulating the MJCF written from the same URDF, with a payload of
``payload_kg`` on the hand the controller does not know, MuJoCo's own integrator (implicitfast, 2 ms steps), and
measurement noise on the joint angles and rates. The arm moves from a ready pose to one with the tool pointing down
above the table's corner. The tool settles short of the goal (``summary`` reports by how much): without integral action
the torque cost trades against the joint error (holding the arm against gravity costs torque), and the unknown payload
shifts that balance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mpc import MPCController, MPCOptions, run_closed_loop
from ..mpc.loop import ClosedLoop
from ..parametric.compiled import CompiledProblem
from ..robots.arm import ArmProblem, ArmTask, bundled_urdf, solve_ik
from ..robots.dynamics import Dynamics, Payload
from ..robots.mjcf import to_mjcf
from ..robots.urdf import load_urdf
from ..transcription.schemes import Radau
from .arm_reach import TOOL

GOAL = (0.45, 0.3, 0.5)  #: tool point above the table's corner [m]
READY = (0.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.0)  #: the start pose [rad]


@dataclass(frozen=True)
class ArmMPC:
    """The closed loop's settings (see the module docstring)."""

    horizon: int = 10
    sampling_time: float = 0.05
    duration: float = 2.0
    payload_kg: float = 1.0
    noise_std: float = 1e-3
    q_weight: float = 10.0
    torque_weight: float = 1.0
    rate_weight: float = 1.0
    max_iter: int = 30
    solver: object = None  #: None (IPOPT), Fatrop() or RTI(...): see MPCOptions.solver

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        model = load_urdf(bundled_urdf())
        dyn = Dynamics(model)
        q_goal = solve_ik(dyn, TOOL, GOAL, list(READY), z_axis=(0, 0, -1))
        return np.array(READY), q_goal

    def controller(self) -> MPCController:
        q_start, q_goal = self.poses()
        task = ArmTask(q0=tuple(q_start), q_final=tuple(q_goal), horizon=self.horizon * self.sampling_time,
                       T=self.horizon, q_weight=(self.q_weight,) * 7, torque_weight=self.torque_weight,
                       rate_weight=self.rate_weight,
                       rest_at_end=False, velocity_bounds=False)
        compiled = CompiledProblem(ArmProblem(bundled_urdf(), task), Radau(1))
        return MPCController(compiled, MPCOptions(max_iter=self.max_iter, solver=self.solver))

    def plant(self):
        from ..mpc.mujoco import MuJoCoPlant

        model = load_urdf(bundled_urdf())
        xml = to_mjcf(model, payload=Payload("hand", (0.0, 0.0, 0.1)), payload_mass=self.payload_kg)
        return MuJoCoPlant(xml, self.sampling_time, noise_std=self.noise_std)

    def run(self) -> ClosedLoop:
        plant = self.plant()  # first: a missing MuJoCo is reported before the controller is compiled
        q_start, _ = self.poses()
        return run_closed_loop(self.controller(), plant, np.concatenate([q_start, np.zeros(7)]), self.duration,
                               progress_every=10)


def summary(loop: ClosedLoop) -> dict:
    """The joint error at the end (the payload's offset), the tool's distance to the goal, timing, fallbacks."""
    model = load_urdf(bundled_urdf())
    dyn = Dynamics(model)
    _, q_goal = ArmMPC().poses()
    tool = np.array(dyn.link_pose(TOOL)(loop.states[-1, :7])[0]).ravel()
    return {"final_joint_error_rad": np.abs(loop.states[-1, :7] - q_goal).tolist(),
            "final_tool_error_m": float(np.linalg.norm(tool - np.array(GOAL))),
            "final_speed_rad_s": float(np.abs(loop.states[-1, 7:]).max()),
            **loop.timing(), "fallbacks": loop.fallbacks, "steps": len(loop.steps)}


def figures(loop: ClosedLoop) -> dict:
    """Joint angles and torques of the closed loop."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5))
    ax_q, ax_u = fig.subplots(2, 1, sharex=True)
    _, q_goal = ArmMPC().poses()
    for i in range(7):
        line, = ax_q.plot(loop.times, loop.states[:, i], label=f"joint{i + 1}")
        ax_q.axhline(q_goal[i], color=line.get_color(), ls=":", lw=0.8)
        ax_u.step(loop.times[:-1], loop.controls[:, i], where="post")
    ax_q.set_ylabel("q [rad]")
    ax_u.set_ylabel("τ [N m]")
    ax_u.set_xlabel("t [s]")
    ax_q.legend(ncol=4, fontsize=7)
    ax_q.set_title("MPC of the 7-joint arm against MuJoCo (unknown 1 kg payload); dotted: goal")
    return {"arm_closed_loop": fig}
