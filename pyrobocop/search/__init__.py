"""Searches over starting points: multi-start with clustering of the local optima, and automatic starting guesses."""

from .cluster import Optimum as Optimum
from .multistart import MultistartResult as MultistartResult
from .multistart import StartRecord as StartRecord
from .multistart import multistart as multistart
