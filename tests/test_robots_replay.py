"""The 3-D replay as a user sees it: the page is self-contained (no address outside itself), and headless Chromium
renders it to a screenshot that shows the robot and changes between two slider positions (chosen by the address,
``#t=``). Skipped when Chromium is absent (Debian: apt-get install chromium)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from pyrobocop.examples.arm_reach import make_problem
from pyrobocop.robots.replay import arm_scene, render_strip
from pyrobocop.viz.replay3d import write_replay_html

BACKGROUND = np.array([0xF4, 0xF4, 0xF2])


def _motion(problem, frames: int = 21):
    """A joint-space motion from the start to the goal guess (the page draws any trajectory)."""
    s = np.linspace(0, 1, frames)[:, None]
    q = (1 - s) * problem.q0 + s * problem.q_final
    return SimpleNamespace(x=np.hstack([q, np.zeros_like(q)]), physical_times=np.linspace(0.0, 0.8, frames))


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    problem = make_problem(T=20)
    path = write_replay_html(tmp_path_factory.mktemp("replay") / "replay.html", arm_scene(_motion(problem), problem))
    return problem, path


def test_page_is_self_contained(page):
    html = page[1].read_text()
    assert not re.search(r"\b(src|href)\s*=", html)
    assert "http://" not in html and "https://" not in html and "import(" not in html
    assert "<\\/" not in html.split("const D = ")[0]  # the data cannot close the script early


def _shot(chromium: str, url: str, out: Path, profile: Path) -> np.ndarray:
    subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    f"--user-data-dir={profile}", "--window-size=800,600", f"--screenshot={out}", url],
                   check=True, capture_output=True, timeout=120)
    return np.asarray(Image.open(out).convert("RGB"), dtype=int)


@pytest.mark.slow
def test_chromium_shows_the_robot_moving(page, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium)")
    _, path = page
    first = _shot(chromium, f"{path.as_uri()}#t=0", tmp_path / "a.png", tmp_path / "profile_a")
    last = _shot(chromium, f"{path.as_uri()}#t=0.8", tmp_path / "b.png", tmp_path / "profile_b")
    for image in (first, last):
        drawn = np.abs(image - BACKGROUND).sum(axis=2) > 30
        assert drawn.mean() > 0.03, "the page rendered (almost) nothing but its background"
        orange = (image[..., 0] > image[..., 2] + 60) & (image[..., 0] > 120)  # the avoiding link boxes, shaded
        assert orange.sum() > 500, "no link box on the screenshot"
    changed = np.abs(first - last).sum(axis=2) > 30
    assert changed.mean() > 0.01, "the two slider positions look the same"


@pytest.mark.slow
def test_mujoco_strip_or_a_clear_message(page, tmp_path, caplog):
    pytest.importorskip("mujoco", reason="MuJoCo is in the robotics extra: pip install '.[robotics]'")
    problem, _ = page
    out = render_strip(_motion(problem), problem, tmp_path / "strip.png", frames=3, width=160, height=120)
    if out is None:
        assert "cannot render offscreen" in caplog.text and "the strip is skipped" in caplog.text
        pytest.skip(f"no offscreen OpenGL here: {caplog.text.strip()}")
    image = np.asarray(Image.open(out).convert("RGB"), dtype=int)
    assert image.shape == (120, 480, 3)
    assert np.abs(image[:, :160] - image[:, 320:]).mean() > 1.0  # first and last frames differ


def test_a_backend_that_cannot_render_skips_the_strip_with_its_reason(page, tmp_path, caplog, monkeypatch):
    pytest.importorskip("mujoco", reason="MuJoCo is in the robotics extra: pip install '.[robotics]'")
    problem, _ = page
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")  # the user's choice is the only one tried
    out = render_strip(_motion(problem), problem, tmp_path / "strip.png", frames=2, width=80, height=60)
    assert out is None and not (tmp_path / "strip.png").exists()
    assert "MUJOCO_GL=no-such-backend:" in caplog.text and "the strip is skipped" in caplog.text
    assert "MUJOCO_GL=egl:" not in caplog.text  # no other backend was tried
