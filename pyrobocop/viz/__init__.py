"""Figures of solutions (matplotlib, imported lazily inside the functions; the core never imports this package)."""

from .plots import plot_solution, variable_labels

__all__ = ["plot_solution", "variable_labels"]
