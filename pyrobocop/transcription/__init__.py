"""Collocation: the schemes, the decision vector's layout and the transcribed rows (``transcribe`` ->
``Transcription``), the starting point (``InitialPoint``) and how user code is traced (``Tracing``, ``BuildPath``)."""

from .assemble import Transcription, transcribe
from .initial import InitialPoint
from .layout import Layout
from .original import OriginalRadau
from .paths import BuildPath, Tracing
from .schemes import ExplicitEuler, Legendre, Radau, Scheme

__all__ = ["BuildPath", "ExplicitEuler", "InitialPoint", "Layout", "Legendre", "OriginalRadau", "Radau", "Scheme",
           "Tracing", "Transcription", "transcribe"]
