"""The 3-D replay of an arm's trajectory: ``replay.html`` (``viz/replay3d.py``, opens in any browser) and, where
MuJoCo can render offscreen, ``replay_strip.png`` (frames side by side, rendered by MuJoCo from the MJCF of the
same model).

MuJoCo needs an OpenGL backend to render without a display: ``MUJOCO_GL=egl`` (Debian: libegl1 and Mesa's EGL
driver) or ``osmesa`` (libosmesa6). The strip is rendered with the user's ``MUJOCO_GL`` when one is set, else with
EGL and, should EGL fail, OSMesa; when rendering fails the strip is skipped with a warning that says why, and the
HTML page is written anyway.
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..viz.replay3d import ReplayScene, write_replay_html
from .arm import ArmProblem, urdf_link_boxes

log = logging.getLogger("pyrobocop")

AVOIDING, OTHER, OBSTACLE = "#e8891a", "#9aa0a8", "#a0784f"
#: MuJoCo's free camera for the strip: look-at point [m], distance [m], azimuth and elevation [deg]
CAMERA = (0.3, 0.0, 0.4, 2.0, -135.0, -20.0)


def joint_values(solution: Any, problem: ArmProblem) -> np.ndarray:
    """q (F, n) at the solution's element boundaries."""
    return np.asarray(solution.x, dtype=float)[:, :problem.n]


def arm_scene(solution: Any, problem: ArmProblem) -> ReplayScene:
    """The replay scene of an ``ArmProblem`` solution: the avoiding link boxes in orange, the URDF's other
    collision boxes in grey, the obstacles, the joint origins as a line, the tool's path and the targets."""
    q = joint_values(solution, problem)
    dyn, model = problem.dynamics, problem.model
    drawn = [(b, AVOIDING) for b in problem.task.link_boxes]
    avoiding = {(b.link, b.center, b.half_extents) for b in problem.task.link_boxes}
    drawn += [(b, OTHER) for b in urdf_link_boxes(model, list(model.links))
              if (b.link, b.center, b.half_extents) not in avoiding]
    fns = [dyn.points(b.link, b.box().vertices()) for b, _ in drawn]
    boxes = np.array([[np.array(fn(qk)).T for fn in fns] for qk in q]).reshape(len(q), len(fns), 8, 3)
    links = [model.root] + [model.joint(j).child for j in model.moving]
    tool = getattr(problem, "tool", None)
    skeleton_fns = [dyn.link_pose(link) for link in links]
    path = None
    if tool is not None:
        tool_fn = dyn.points(tool[0], np.asarray(tool[1], dtype=float).reshape(3, 1))
        path = np.array([np.array(tool_fn(qk)).ravel() for qk in q])
    skeleton = np.array([[np.array(fn(qk)[0]).ravel() for fn in skeleton_fns] for qk in q])
    if path is not None:
        skeleton = np.concatenate([skeleton, path[:, None, :]], axis=1)
    obstacles = problem.task.obstacles
    times = np.asarray(solution.physical_times, dtype=float)
    return ReplayScene(
        title=f"{model.name}: {len(q) - 1} elements, t_f = {times[-1]:.3f} s (drag to turn, wheel to zoom)",
        times=times, boxes=boxes, box_colors=tuple(c for _, c in drawn),
        static=np.array([o.vertices().T for o in obstacles]).reshape(len(obstacles), 8, 3),
        static_colors=(OBSTACLE,) * len(obstacles), static_names=tuple(o.name for o in obstacles), path=path,
        targets=np.array([t.position for t in problem.task.targets], dtype=float).reshape(-1, 3),
        skeleton=skeleton)


def render_strip(solution: Any, problem: ArmProblem, path: str | Path, frames: int = 6, width: int = 320,
                 height: int = 360) -> Path | None:
    """``frames`` MuJoCo renderings at evenly spaced instants side by side in one PNG (rendered by
    ``robots/strip.py`` in a process of its own); None, with a warning that says why, when MuJoCo is missing or
    cannot render offscreen here."""
    import importlib.util
    import subprocess
    import tempfile

    if importlib.util.find_spec("mujoco") is None:
        log.warning("replay: no MuJoCo (pip install 'pyrobocop[robotics]'): the rendered strip is skipped; "
                    "replay.html shows the motion")
        return None
    from ..results.files import replacing
    from .mjcf import to_mjcf

    model = problem.model
    boxes = tuple(problem.task.link_boxes) + tuple(b for b in urdf_link_boxes(model, list(model.links))
                                                   if b not in problem.task.link_boxes)
    q = joint_values(solution, problem)
    picks = np.linspace(0, len(q) - 1, frames).round().astype(int)
    # the user's MUJOCO_GL, else EGL (hardware or Mesa's software rasteriser), then OSMesa
    backends = [os.environ["MUJOCO_GL"]] if os.environ.get("MUJOCO_GL") else ["egl", "osmesa"]
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "frames.npz", Path(tmp) / "strip.png"
        with replacing(src) as handle:
            np.savez(handle, xml=np.array(to_mjcf(model, boxes, problem.task.obstacles)), qpos=q[picks],
                     size=np.array([width, height]), camera=np.array(CAMERA, dtype=float))
        failures = []
        for backend in backends:
            run = subprocess.run([sys.executable, "-m", "pyrobocop.robots.strip", str(src), str(out)],
                                 env={**os.environ, "MUJOCO_GL": backend}, capture_output=True, text=True,
                                 timeout=300, cwd=str(Path(__file__).parents[2]), check=False)
            if run.returncode == 0 and out.is_file():
                break
            failures.append(f"MUJOCO_GL={backend}: {(run.stderr.strip().splitlines() or ['no message'])[-1]}")
        else:
            log.warning("replay: MuJoCo cannot render offscreen here (%s); the strip is skipped. Install an "
                        "OpenGL backend (Debian: libegl1 and libgl1-mesa-dri for MUJOCO_GL=egl, or libosmesa6 "
                        "for MUJOCO_GL=osmesa); replay.html shows the motion", "; ".join(failures))
            return None
        path = Path(path)
        with replacing(path) as handle:
            handle.write(out.read_bytes())
    return path


def write_replay(solution: Any, problem: ArmProblem, out_dir: str | Path) -> list[Path]:
    """``replay.html`` and, where rendering works, ``replay_strip.png`` in ``out_dir``; the paths written."""
    out = Path(out_dir)
    written = [write_replay_html(out / "replay.html", arm_scene(solution, problem))]
    strip = render_strip(solution, problem, out / "replay_strip.png")
    return written + ([strip] if strip is not None else [])
