"""Regenerate the gallery's figures in docs/figures/ from real solves of the bundled examples.

Usage: ``python docs/make_figures.py [NAME ...]`` (default: every figure of the gallery). Each example is solved at
its default size exactly as ``pyrobocop solve`` does, its figures are written to a scratch folder, and the ones the
gallery shows are copied here as 256-colour PNGs (small enough to commit).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

#: gallery file -> (example, figure the CLI writes)
FIGURES = {
    "pushing_path.png": ("pushing", "pushing_path.png"),
    "pushing_contact.png": ("pushing", "pushing_contact.png"),
    "pushing_obstacles_path.png": ("pushing_obstacles_mintime", "pushing_path.png"),
    "mode_sequence_frames.png": ("mode_sequence_original", "mode_frames.png"),
    "estimation_fit.png": ("cartpole_softwalls_estimation_noisy", "estimation_fit.png"),
    "bdu_hook_keypoints.png": ("bdu_hook", "keypoints.png"),
    "pendulum_states.png": ("pendulum", "states.png"),
    "vbp2_algebraic.png": ("vbp2", "algebraic.png"),
    "car_two_obstacles_path.png": ("car_two_obstacles", "collision_path.png"),
    "brachistochrone_states.png": ("brachistochrone", "states.png"),
    "goddard_thrust.png": ("goddard", "controls.png"),
    "cartpole_dymos_states.png": ("cartpole_dymos", "states.png"),
    "switching_states.png": ("switching", "states.png"),
    "pendulum_estimation_fit.png": ("pendulum_estimation", "estimation_fit.png"),
}


def main(names: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from PIL import Image

    from pyrobocop.cli.examples import solve_example
    from pyrobocop.cli.output import write_plots
    from pyrobocop.examples.registry import get_example

    wanted = {k: v for k, v in FIGURES.items() if not names or k in names or v[0] in names}
    for example_name in dict.fromkeys(e for e, _ in wanted.values()):
        example = get_example(example_name)
        problem, solution = solve_example(example, {}, scheme=None, verbose=False)
        if problem is None and example.plots is not None:
            problem = example.factory()
        print(f"{example_name}: {solution.status.name}, objective {solution.objective:.6g}")
        with tempfile.TemporaryDirectory() as tmp:
            write_plots(solution, example, problem, Path(tmp))
            for target, (name, figure) in wanted.items():
                if name == example_name:
                    with Image.open(Path(tmp) / figure) as im:
                        im.convert("RGB").quantize(colors=256).save(HERE / "figures" / target, optimize=True)
                    print(f"  docs/figures/{target}")


if __name__ == "__main__":
    main(sys.argv[1:])
