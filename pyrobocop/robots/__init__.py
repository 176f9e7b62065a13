"""Robots from URDF: a rigid-body model (``urdf.py``), its dynamics as CasADi functions (``dynamics.py``), a protocol
class for fully actuated arms (``arm.py``), payload identification (``identify.py``), MJCF for MuJoCo (``mjcf.py``)
and the 3-D replay (``replay.py``). Only CasADi and NumPy are needed; MuJoCo (``pyrobocop[robotics]``) is needed
for the MuJoCo plant and the rendered strip. See docs/robots.md."""

from .arm import ArmProblem as ArmProblem
from .arm import ArmTask as ArmTask
from .arm import LinkBox as LinkBox
from .arm import Obstacle as Obstacle
from .arm import Target as Target
from .arm import bundled_urdf as bundled_urdf
from .arm import solve_ik as solve_ik
from .arm import urdf_link_boxes as urdf_link_boxes
from .dynamics import Dynamics as Dynamics
from .dynamics import Payload as Payload
from .identify import PayloadArm as PayloadArm
from .mjcf import to_mjcf as to_mjcf
from .urdf import RobotModel as RobotModel
from .urdf import example_robot_data as example_robot_data
from .urdf import load_urdf as load_urdf

__all__ = ["ArmProblem", "ArmTask", "Dynamics", "LinkBox", "Obstacle", "Payload", "PayloadArm", "RobotModel", "Target",
           "bundled_urdf", "example_robot_data", "load_urdf", "solve_ik", "to_mjcf", "urdf_link_boxes"]
