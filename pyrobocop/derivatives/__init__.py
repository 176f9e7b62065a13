"""Derivative checks: the NLP's derivatives (the ones IPOPT is given) against finite differences."""

from .check import DerivativeCheck, check_derivatives

__all__ = ["DerivativeCheck", "check_derivatives"]
