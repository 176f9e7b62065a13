"""Animated GIFs drawn fast: the static part of the figure is rendered once, each frame only redraws its moving
artists over a copy of that background (blitting) and hands the Agg buffer straight to Pillow.

Every frame is mapped onto one palette, taken from the first frame over the full background (axes, colour bar,
obstacles), so frames need no per-frame colour quantisation and the GIF's colours do not flicker.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np

from .figure import save_gif

log = logging.getLogger(__name__)

#: Default number of frames of an animation (fewer when the solution has fewer points).
DEFAULT_FRAMES = 40
#: Default length of an animation in seconds (the frame duration follows from the number of frames).
DEFAULT_DURATION_S = 4.0


def frame_indices(n_points: int, max_frames: int = DEFAULT_FRAMES) -> list[int]:
    """Up to ``max_frames`` indices spread evenly over ``0 .. n_points − 1``, first and last included."""
    if n_points < 1:
        raise ValueError(f"an animation needs at least one point; got {n_points}")
    if max_frames < 1:
        raise ValueError(f"max_frames must be >= 1; got {max_frames}")
    return sorted(set(np.linspace(0, n_points - 1, min(max_frames, n_points)).round().astype(int).tolist()))


def write_gif(fig, moving: Sequence, update: Callable[[int], None], frames: Iterable[int], path: str | Path,
              duration_s: float = DEFAULT_DURATION_S) -> Path:
    """Render ``fig`` once without the ``moving`` artists, then for each frame ``i`` call ``update(i)`` (which sets
    the moving artists' data) and draw only those artists over the background; write the frames to ``path``.

    The moving artists must belong to ``fig``'s axes (or be figure texts). The figure gets its own Agg canvas.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    frames = list(frames)
    if not frames:
        raise ValueError("write_gif needs at least one frame")
    start = time.perf_counter()
    canvas = FigureCanvasAgg(fig)
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images, palette = [], None
    for i in frames:
        canvas.restore_region(background)
        update(i)
        for artist in moving:
            fig.draw_artist(artist)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        if palette is None:
            palette = rgb.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    path = save_gif(images, path, 1000 * duration_s / len(images))
    log.info("wrote %s: %d frames in %.2f s", path.name, len(images), time.perf_counter() - start)
    return path
