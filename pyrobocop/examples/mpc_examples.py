"""The closed-loop examples (``pyrobocop mpc NAME``): how to run each, its figures and its summary numbers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from . import mpc_arm, mpc_cartpole, mpc_pushing


@dataclass(frozen=True)
class MPCExample:
    """``settings`` is the example's frozen settings object (``run() -> ClosedLoop``); ``coarse`` the shorter
    settings the tests use. ``figures(loop)`` returns ``{name: Figure}``, ``summary(loop)`` JSON-safe numbers."""

    name: str
    description: str
    settings: Any
    coarse: Any
    figures: Callable[[Any], dict]
    summary: Callable[[Any], dict]


MPC_EXAMPLES = {e.name: e for e in (
    MPCExample(
        name="pushing",
        description="Planar pushing tracks a line then a curve (horizon 30 x 0.1 s, sticking/slipping by "
                    "complementarity); plant friction 20 % low, lateral push at 5 s.",
        settings=mpc_pushing.PushingMPC(), coarse=replace(mpc_pushing.PushingMPC(), duration=1.5, push=False),
        figures=mpc_pushing.figures, summary=mpc_pushing.summary,
    ),
    MPCExample(
        name="cartpole_softwalls",
        description="Cart-pole with soft walls (LCS) balanced against pushes into the walls (horizon 20 x 0.05 s); "
                    "exact LCS plant.",
        settings=mpc_cartpole.CartPoleMPC(), coarse=replace(mpc_cartpole.CartPoleMPC(), duration=1.0),
        figures=mpc_cartpole.figures, summary=mpc_cartpole.summary,
    ),
    MPCExample(
        name="arm_mujoco",
        description="7-joint arm (URDF) to a pose, horizon 10 x 0.05 s, against MuJoCo with an unknown 1 kg "
                    "payload and measurement noise (needs pyrobocop[robotics]).",
        settings=mpc_arm.ArmMPC(), coarse=replace(mpc_arm.ArmMPC(), duration=0.5),
        figures=mpc_arm.figures, summary=mpc_arm.summary,
    ),
)}
