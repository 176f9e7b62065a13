"""A 7-joint arm brings its hand from under a table to a point above it in minimum time (docs/examples/arm.md).

The arm is the 7-joint chain shipped with the package (``pyrobocop/robots/data/chain7.urdf``, example ``arm_reach``),
or the Franka Emika Panda of ``example-robot-data`` (``robot="panda"``, example ``arm_reach_panda``, listed and
runnable when that package is installed). The table is a slab
(0.5 x 0.8 x 0.05 m, top at z = 0.3 m); the forearm, the wrist, the last link and the hand carry boxes that stay at
least the collision margin (0.02 m) from it. Start: the tool point 0.12 m above the floor under the table, pointing
forward; target: (0.5, 0.15, 0.45) m above the table, at rest, in minimum time under the URDF's torque, speed and
position limits. The guess passes the table's front edge (joint values from ``solve_ik``).
"""

from __future__ import annotations

import functools
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..collision.wrap import CollisionOptions
from ..robots.arm import ArmProblem, ArmTask, LinkBox, Obstacle, Target, bundled_urdf, solve_ik, urdf_link_boxes
from ..robots.dynamics import Dynamics
from ..robots.urdf import example_robot_data, load_urdf
from ..transcription.initial import InitialPoint
from ..transcription.schemes import Radau
from .registry import Example

TABLE = Obstacle("table", (0.6, 0.0, 0.275), (0.25, 0.4, 0.025))
START, VIA, GOAL = (0.45, 0.0, 0.12), (0.22, 0.0, 0.3), (0.5, 0.15, 0.45)
MARGIN = 0.02
TOOL = "tcp"


@functools.lru_cache(maxsize=2)
def _chain_scene() -> tuple:
    model = load_urdf(bundled_urdf("chain7"))
    dyn = Dynamics(model)
    q_start = solve_ik(dyn, TOOL, START, [0.0, 1.2, 0, -1.0, 0, 1.0, 0], z_axis=(1, 0, 0))
    q_via = solve_ik(dyn, TOOL, VIA, [0.0, 0.3, 0, -2.0, 0, 1.0, 0])
    q_goal = solve_ik(dyn, TOOL, GOAL, [0.0, 0.5, 0, -1.5, 0, 2.0, 0], z_axis=(0, 0, -1))
    boxes = urdf_link_boxes(model, ("link4", "link6", "link7", "hand"))
    return model, boxes, TOOL, (0.0, 0.0, 0.0), q_start, q_via, q_goal


#: boxes around the Panda's links (its URDF has mesh collision shapes), in the link frames [m]
PANDA_BOXES = (LinkBox("panda_link4", (0.06, 0.06, 0.1), (-0.04, 0.04, 0.0)),
               LinkBox("panda_link5", (0.06, 0.06, 0.13), (0.0, 0.04, -0.12)),
               LinkBox("panda_link7", (0.05, 0.05, 0.05), (0.0, 0.0, 0.03)),
               LinkBox("panda_hand", (0.03, 0.1, 0.06), (0.0, 0.0, 0.05)))


@functools.lru_cache(maxsize=2)
def _panda_scene() -> tuple:
    model = load_urdf(example_robot_data("panda_description/urdf/panda.urdf"),
                      locked={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    dyn = Dynamics(model)
    tool, offset = "panda_hand", (0.0, 0.0, 0.1034)
    lim = model.limits()
    # the chain's poses are close to the Panda's (the chain copies its joint layout): the IK starts from them
    _, _, _, _, *chain = _chain_scene()
    guesses = [np.clip(q, lim["lower"], lim["upper"]) for q in chain]
    q_start = solve_ik(dyn, tool, START, guesses[0], offset, z_axis=(1, 0, 0))
    q_via = solve_ik(dyn, tool, VIA, guesses[1], offset)
    q_goal = solve_ik(dyn, tool, GOAL, guesses[2], offset, z_axis=(0, 0, -1))
    return model, PANDA_BOXES, tool, offset, q_start, q_via, q_goal


def make_problem(T: int = 50, robot: str = "chain7") -> ArmProblem:
    """The reaching problem on ``T`` elements for ``robot`` (``"chain7"`` or ``"panda"``)."""
    if robot not in ("chain7", "panda"):
        raise ValueError(f"arm_reach: robot={robot!r}; expected 'chain7' or 'panda'")
    model, boxes, tool, offset, q_start, q_via, q_goal = _chain_scene() if robot == "chain7" else _panda_scene()
    task = ArmTask(q0=tuple(q_start), q_final=tuple(q_goal), via=(tuple(q_via),), T=int(T),
                   targets=(Target(tool, GOAL, offset),), link_boxes=boxes, obstacles=(TABLE,), tf_guess=0.6)
    problem = ArmProblem(model, task)
    problem.tool = (tool, offset)
    return problem


def make_panda_problem(T: int = 50) -> ArmProblem:
    """The reaching problem on ``T`` elements for example-robot-data's Franka Panda; ``ImportError`` without it."""
    return make_problem(T, robot="panda")


def plots(solution, problem, out_dir) -> list[Path]:
    """Distances of the link boxes to the table, the HTML replay and (where MuJoCo can render offscreen) a rendered
    strip. No GIF: the replay page is the animation (it plays in real time and turns in 3-D)."""
    from ..robots.replay import write_replay
    from ..viz.collision import plot_distances, save

    written = [save(plot_distances(solution, problem, MARGIN), Path(out_dir) / "collision_distances.png")]
    return written + write_replay(solution, problem, out_dir)


EXAMPLES = [
    Example(
        name="arm_reach",
        description="7-joint arm (URDF): hand from under a table to above it in minimum time, torque limits, link "
                    "boxes kept 0.02 m from the table (arm_reach_panda: the same on the Franka Panda).",
        factory=make_problem, scheme=Radau(1), coarse=MappingProxyType({"T": 16}),
        ipopt_options=MappingProxyType({"mu_strategy": "adaptive"}),
        solve_kwargs=MappingProxyType({"initial_point": InitialPoint(states="user"),
                                       "collision": CollisionOptions(margin=MARGIN)}),
        plots=plots,
    ),
    Example(
        name="arm_reach_panda",
        description="Franka Emika Panda (example-robot-data's URDF): arm_reach's hand from under a table to above it "
                    "in minimum time, boxes around its links kept 0.02 m from the table.",
        factory=make_panda_problem, scheme=Radau(1), coarse=MappingProxyType({"T": 10}),
        ipopt_options=MappingProxyType({"mu_strategy": "adaptive"}),
        solve_kwargs=MappingProxyType({"initial_point": InitialPoint(states="user"),
                                       "collision": CollisionOptions(margin=MARGIN)}),
        plots=plots, requires=("example-robot-data",),
    ),
]
