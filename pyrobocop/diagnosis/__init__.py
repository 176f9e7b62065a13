"""Infeasibility diagnosis: an elastic solve over named constraint groups and a minimal conflicting set."""

from .diagnose import DiagnoseOptions, diagnose
from .groups import Group
from .report import Diagnosis, Relaxation

__all__ = ["diagnose", "DiagnoseOptions", "Diagnosis", "Relaxation", "Group"]
