"""Render MuJoCo frames side by side into one PNG, in a process of its own: ``python -m pyrobocop.robots.strip
FRAMES.npz OUT.png`` (``FRAMES.npz``: ``xml`` the MJCF text, ``qpos`` (k, nq), ``size`` (width, height),
``camera`` (lookat x, y, z, distance, azimuth, elevation)).

A process of its own because MuJoCo picks its OpenGL backend (``MUJOCO_GL``) once, when it is imported: the caller
may have imported it already for another purpose, and a backend that fails must not take the caller down.
"""

from __future__ import annotations

import os
import sys

import numpy as np


def main(argv: list[str]) -> int:
    src, out = argv
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco
    from PIL import Image

    with np.load(src, allow_pickle=False) as data:
        xml, qpos = str(data["xml"]), data["qpos"]
        width, height = (int(v) for v in data["size"])
        cam = data["camera"]
    model = mujoco.MjModel.from_xml_string(xml)
    state = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height, width)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = cam[:3]
    camera.distance, camera.azimuth, camera.elevation = cam[3], cam[4], cam[5]
    images = []
    for q in qpos:
        state.qpos[:] = q
        mujoco.mj_forward(model, state)
        renderer.update_scene(state, camera)
        images.append(renderer.render().copy())
    renderer.close()
    from ..results.files import replacing

    with replacing(out) as handle:
        Image.fromarray(np.concatenate(images, axis=1)).save(handle, format="png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
