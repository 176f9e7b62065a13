"""What a test can see of a figure a reviewer would flag: text outside the canvas, texts drawn over each other, axes
without labels, quantities without units.

The figure is drawn once on an Agg canvas; every visible, non-empty text artist (titles, axis labels, tick labels,
offset texts, legend entries, annotations, figure texts) is measured with matplotlib's own renderer.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

UNIT = re.compile(r"\[[^\]]+\]")


def _texts(fig):
    from matplotlib.text import Text

    out = []
    for text in fig.findobj(Text):
        if not text.get_visible() or not text.get_text().strip():
            continue
        if text.axes is not None and not text.axes.get_visible():
            continue
        # tick labels of an axis whose ticks are hidden are not drawn
        out.append(text)
    return out


def _extent(text, renderer):
    box = text.get_window_extent(renderer)
    return np.array([box.x0, box.y0, box.x1, box.y1])


def layout_problems(fig, *, overlap_tolerance_px: float = 1.0) -> list[str]:
    """Texts outside the canvas and pairs of texts that overlap (by more than ``overlap_tolerance_px`` in both
    directions). Tick labels of one axis are not compared with each other (matplotlib thins them itself) but are
    compared with every other text."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig) if not isinstance(fig.canvas, FigureCanvasAgg) else fig.canvas
    canvas.draw()
    renderer = canvas.get_renderer()
    width, height = canvas.get_width_height()
    group = {}
    for ax in fig.axes:
        for axis_name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                for label in (tick.label1, tick.label2):
                    group[id(label)] = (id(ax), axis_name)
    drawn = _drawn_tick_labels(fig)
    from matplotlib.text import Text

    in_3d = {id(t) for ax in fig.axes if ax.name == "3d" for t in ax.findobj(Text) if t is not ax.title}
    texts = [t for t in _texts(fig) if (id(t) not in group or id(t) in drawn) and id(t) not in in_3d]
    boxes = [(_extent(t, renderer), t) for t in texts]
    problems = []
    for box, t in boxes:
        if box[0] < -0.5 or box[1] < -0.5 or box[2] > width + 0.5 or box[3] > height + 0.5:
            problems.append(f"outside the canvas ({width}x{height}): {t.get_text()!r} at {box.round(1).tolist()}")
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (a, ta), (b, tb) = boxes[i], boxes[j]
            ga, gb = group.get(id(ta)), group.get(id(tb))
            if ga is not None and ga == gb:
                continue
            if _legend_of(ta) is not None and _legend_of(ta) is _legend_of(tb):
                continue
            dx = min(a[2], b[2]) - max(a[0], b[0])
            dy = min(a[3], b[3]) - max(a[1], b[1])
            if dx > overlap_tolerance_px and dy > overlap_tolerance_px:
                problems.append(f"overlap: {ta.get_text()!r} and {tb.get_text()!r}")
    return problems


def _drawn_tick_labels(fig) -> set[int]:
    """Ids of the tick labels matplotlib draws: those of the ticks inside each axis' view interval."""
    drawn = set()
    for ax in fig.axes:
        if ax.name == "3d":  # a 3-D axis places its tick labels in the projection when drawn: not measured here
            continue
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis._update_ticks():  # the ticks Axis.draw draws (private, stable since matplotlib 3.1)
                for label in (tick.label1, tick.label2):
                    if tick.get_visible() and label.get_visible():
                        drawn.add(id(label))
    return drawn


def _legend_of(text):
    fig = text.figure
    for owner in [*fig.legends, *[ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]]:
        if any(text is t for t in owner.get_texts()) or text is owner.get_title():
            return owner
    return None


def unlabelled_axes(fig, *, need_units: bool) -> list[str]:
    """Axes whose x quantity (when its tick labels show) or y quantity has no label (an axis label, or a panel
    title naming the plotted variable), or, with ``need_units``, a label without a unit in brackets."""
    problems = []
    for ax in fig.axes:
        if not ax.get_visible() or not (ax.lines or ax.patches or ax.collections or ax.images):
            continue
        if ax.get_label() == "<colorbar>":
            continue
        shows_x = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
        ylab = ax.get_ylabel() or ax.get_title(loc="left") or ax.get_title()
        if shows_x and not ax.get_xlabel():
            problems.append(f"axes {ylab!r}: no x label")
        if not ylab:
            problems.append(f"axes at {ax.get_position().bounds}: no y label or title")
        if need_units:
            for name, label in (("x", ax.get_xlabel() if shows_x else "[ok]"), ("y", ylab)):
                if label and not UNIT.search(label):
                    problems.append(f"axes {ylab!r}: {name} label {label!r} has no unit")
    return problems


def png_size(path: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(path) as image:
        return image.size
