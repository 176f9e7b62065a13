"""Searches over starting points: multi-start with clustering of the local optima, and automatic starting guesses."""

from .cluster import Optimum
from .guesses import solve_from, solve_guessed
from .multistart import MultistartResult, StartRecord, multistart

__all__ = ["multistart", "MultistartResult", "StartRecord", "Optimum", "solve_from", "solve_guessed"]
