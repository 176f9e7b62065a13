"""Infeasibility diagnosis: an elastic solve over named constraint groups and a minimal conflicting set."""

from .diagnose import DiagnoseOptions as DiagnoseOptions
from .diagnose import diagnose as diagnose
from .groups import Group as Group
from .report import Diagnosis as Diagnosis
from .report import Relaxation as Relaxation
