"""Compatibility with the original PyRoboCOP's classes: the NumPy aliases they use.

The original's stored collocation roots are a scheme: ``pyrobocop.transcription.original.OriginalRadau``.
"""

from __future__ import annotations

import numpy as np


def numpy_aliases() -> None:
    """Restore ``np.infty``, ``np.Infinity`` and ``np.NINF`` (removed in NumPy 2) for original classes that use them.

    Opt-in, because it changes the ``numpy`` module for the whole process.
    """
    for name, value in (("infty", np.inf), ("Infinity", np.inf), ("NINF", -np.inf), ("PINF", np.inf)):
        if not hasattr(np, name):
            setattr(np, name, value)
