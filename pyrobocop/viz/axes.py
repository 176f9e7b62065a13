"""Small helpers every figure of the package uses on its axes."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Literal


def fold_offset(ax: Any, fontsize: float = 10, into: Literal["title", "ylabel"] = "title") -> None:
    """Move the y axis' scientific multiplier or offset (``1e−6``, drawn by matplotlib above the axes, where it
    collides with a panel title) into the panel's left title, as ``"v1   (×1e−6)"``, or into its y label, and
    hide the original."""
    formatter = ax.yaxis.get_major_formatter()
    if not hasattr(formatter, "get_offset"):
        return
    ax.get_ylim()  # settles autoscaling, so the locations are the final ones
    formatter.set_locs(ax.yaxis.get_majorticklocs())
    offset = formatter.get_offset()
    if offset and into == "ylabel":
        ax.yaxis.offsetText.set_visible(False)
        ax.set_ylabel(f"{ax.get_ylabel()} (×{offset.lstrip('×')})")
    elif offset:
        ax.yaxis.offsetText.set_visible(False)
        title = ax.get_title(loc="left")
        ax.set_title(f"{title}   (×{offset.lstrip('×')})" if title else f"×{offset}", loc="left",
                     fontsize=fontsize)


def legend_entries(axes: Iterable[Any]) -> tuple[list, list[str]]:
    """The labelled handles of all ``axes``, each label once (first occurrence), for one figure legend."""
    handles, labels = [], []
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    return handles, labels
