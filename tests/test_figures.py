"""The scene figures (pushing, objects) and the fast GIF writer: geometry drawn where the model puts it, what each
figure shows (units, time as colour, goal, margin, labels), one GIF frame per requested instant, the CLI switches."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import pyrobocop
from pyrobocop.cli import main as cli
from pyrobocop.examples.pushing import HALF_SIDE, MU, PUSHER_RADIUS, PlanarPushing, scene
from pyrobocop.viz.animation import frame_indices, write_gif
from pyrobocop.viz.drawing import convex_outline, margin_outline
from pyrobocop.viz.figure import new_figure
from pyrobocop.viz.pushing import PushingScene, animate, plot_contact, plot_path, slider_shapes

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def pushed():
    problem = PlanarPushing(T=30)
    return problem, pyrobocop.solve(problem).raise_for_status()


def _box_distance(p, lo, hi):
    return float(np.linalg.norm(np.maximum(np.maximum(lo - p, p - hi), 0.0)))


def test_slider_shapes_follow_the_pose_and_the_contact_coordinate():
    a, r = HALF_SIDE, PUSHER_RADIUS
    centre = np.array([0.1, 0.2])
    s = slider_shapes(np.array([0.1, 0.2, np.pi / 2, 0.5]), a, r)  # turned a quarter counter-clockwise
    np.testing.assert_allclose(np.sort(s.outline[:-1], axis=0), np.sort(centre + a * np.array(
        [[-1, -1], [1, -1], [1, 1], [-1, 1]]), axis=0), atol=1e-15)
    np.testing.assert_allclose(s.front.mean(axis=0), centre + [0.0, a], atol=1e-15)  # body +x now points up
    np.testing.assert_allclose(s.contact, centre + [-0.5 * a, -a], atol=1e-15)  # left face, s = 0.5 along it
    np.testing.assert_allclose(s.pusher, centre + [-0.5 * a, -a - r], atol=1e-15)
    assert np.linalg.norm(s.pusher - s.contact) == pytest.approx(r)


def test_outlines_and_margins():
    square = np.array([[1.0, 1.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # any order
    hull = convex_outline(square)
    x, y = hull[:-1, 0], hull[:-1, 1]
    assert 0.5 * (x @ np.roll(y, -1) - y @ np.roll(x, -1)) == pytest.approx(1.0)  # area, counter-clockwise
    grown = margin_outline(hull[:-1], 0.1, samples=16)
    d = [_box_distance(p, np.zeros(2), np.ones(2)) for p in grown[:-1]]
    assert min(d) >= 0.1 * np.cos(np.pi / 16) - 1e-12 and max(d) == pytest.approx(0.1)


def test_frame_indices():
    idx = frame_indices(101, 40)
    assert len(idx) == 40 and idx[0] == 0 and idx[-1] == 100 and idx == sorted(set(idx))
    assert frame_indices(5, 40) == [0, 1, 2, 3, 4]
    with pytest.raises(ValueError, match="max_frames"):
        frame_indices(5, 0)


def test_write_gif_redraws_only_the_moving_artist(tmp_path):
    fig = new_figure(figsize=(2, 2), dpi=50)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 4)
    ax.set_ylim(0, 1)
    ax.axvspan(0, 4, color="0.8")
    dot, = ax.plot([0.5], [0.5], "ks", ms=8)
    path = write_gif(fig, [dot], lambda i: dot.set_data([i + 0.5], [0.5]), range(4), tmp_path / "a.gif")
    gif = Image.open(path)
    assert gif.n_frames == 4
    frames = []
    for n in range(4):
        gif.seek(n)
        frames.append(np.asarray(gif.convert("L"), dtype=int))
    column = [int(np.argmin(f[50, :])) for f in frames]  # the dark square moves right by a quarter each frame
    assert all(np.diff(column) > 15)
    assert all((f[5, :] == frames[0][5, :]).all() for f in frames)  # the background row is the same


def test_pushing_path_shows_time_units_goal_obstacles_and_margin(pushed):
    problem, sol = pushed
    box = np.array([[0.2, 0.2], [0.3, 0.2], [0.3, 0.3], [0.2, 0.3]])
    fig = plot_path(sol, scene(problem, obstacles=[box], obstacle_names=["box A"], margin=0.02), frames=6)
    ax, bar = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel(), bar.get_ylabel()) == ("x [m]", "y [m]", "time [s]")
    assert bar.get_ylim() == pytest.approx((sol.physical_times[0], sol.physical_times[-1]))
    circles = [p for p in ax.patches if type(p).__name__ == "Circle"]
    assert len(circles) == 6 and all(c.radius == PUSHER_RADIUS for c in circles)
    colours = {c.get_facecolor() if c.get_fill() else c.get_edgecolor() for c in circles}
    assert len(colours) == 6  # one colour per instant
    # filled exactly while a normal force acts over the element that starts at the drawn instant
    from pyrobocop.viz.animation import frame_indices
    from pyrobocop.viz.pushing import pushing_mask

    expected = [bool(pushing_mask(sol)[i]) for i in frame_indices(len(sol.x), 6)]
    assert [c.get_fill() for c in circles] == expected
    label = next(t for t in ax.texts if t.get_text() == "box\nA")
    assert 0.2 < label.get_position()[0] < 0.3 and 0.2 < label.get_position()[1] < 0.3
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "safety margin 0.02 m" in legend and any(t.startswith("goal (0 m, 0 m, 3.14 rad)") for t in legend)
    assert any("pusher pushing (r = 5 mm)" in t for t in legend) and "pusher, no normal force" in legend
    assert any(t.startswith("start (") for t in legend)


def test_contact_figure_draws_the_cone_in_seconds(pushed):
    _, sol = pushed
    fig = plot_contact(sol, MU)
    axes = fig.axes
    assert axes[-1].get_xlabel() == "time [s]"
    ft, cone, _ = axes[1].patches[:3]
    np.testing.assert_allclose(ft.get_data().values, sol.u[:, -1, 1])
    np.testing.assert_allclose(cone.get_data().values, MU * sol.u[:, -1, 0])
    np.testing.assert_allclose(ft.get_data().edges, sol.physical_times)


def test_pushing_gif_frames(pushed, tmp_path):
    problem, sol = pushed
    path = animate(sol, scene(problem), tmp_path / "p.gif", max_frames=12)
    gif = Image.open(path)
    assert gif.n_frames == 12 and gif.size == (384, 384)


def test_scene_checks_its_names():
    with pytest.raises(ValueError, match="2 obstacle names for 1 obstacles"):
        PushingScene(0.045, 0.005, 0.3, (0, 0, 0), obstacles=[np.zeros((4, 2))], obstacle_names=["a", "b"])


def test_cli_writes_the_animation_only_with_gif(tmp_path, capsys):
    plain, animated = tmp_path / "plain", tmp_path / "animated"
    cli.main(["solve", "pushing", "--coarse", "--quiet", "--out", str(plain)])
    out = capsys.readouterr().out
    assert f"writing figures to {plain} ..." in out and "wrote 5 figures in" in out
    assert (plain / "pushing_path.png").is_file() and not (plain / "pushing.gif").exists()
    cli.main(["solve", "pushing", "--coarse", "--quiet", "--gif", "--out", str(animated)])
    assert "(with animation)" in capsys.readouterr().out and (animated / "pushing.gif").is_file()


def test_viz_never_imports_the_examples():
    for path in (ROOT / "pyrobocop" / "viz").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.ImportFrom):
                assert "examples" not in (node.module or ""), f"{path.name} imports {node.module}"
