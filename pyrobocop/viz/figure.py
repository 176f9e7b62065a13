"""One way to make a figure: ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state); one way
to write it: atomically, never through a symbolic link (``pyrobocop.results.files.replacing``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..results.files import replacing


def new_figure(**kwargs):
    """A matplotlib ``Figure``; matplotlib is imported only here, on first use."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - matplotlib is a declared dependency
        raise ImportError("pyrobocop's plots need matplotlib: pip install matplotlib") from exc
    return Figure(**kwargs)


def save_figure(fig: Any, path: str | Path, dpi: float | str = 120, bbox_inches: str | None = "tight") -> Path:
    """Write ``fig`` to ``path`` (format from the suffix; folders created) and return the path. ``dpi`` and
    ``bbox_inches`` are ``savefig``'s (``dpi="figure"``: the figure's own; ``bbox_inches=None``: the whole canvas)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as handle:
        fig.savefig(handle, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches=bbox_inches)
    return path


def save_gif(frames: Sequence[Any], path: str | Path, frame_ms: int) -> Path:
    """Write PIL images ``frames`` as a looping GIF showing each for ``frame_ms`` milliseconds; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path) as handle:
        frames[0].save(handle, format="GIF", save_all=True, append_images=list(frames[1:]), loop=0,
                       duration=max(int(frame_ms), 20))
    return path
