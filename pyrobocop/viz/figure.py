"""One way to make a figure: ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state)."""

from __future__ import annotations


def new_figure(**kwargs):
    """A matplotlib ``Figure``; matplotlib is imported only here, on first use."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - matplotlib is a declared dependency
        raise ImportError("pyrobocop's plots need matplotlib: pip install matplotlib") from exc
    return Figure(**kwargs)
