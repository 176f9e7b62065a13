"""Figures of solutions (matplotlib, imported lazily inside the functions; the core never imports this package)."""

from .plots import plot_solution as plot_solution
from .plots import variable_labels as variable_labels
