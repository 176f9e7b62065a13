"""Bundled example problems, written in the PyRoboCOP class protocol.

Reach them through ``pyrobocop.examples.registry`` (``get_example``, ``all_examples``) or their modules. This face
imports nothing: ``examples.registry`` sits in a layer of its own (``pyrobocop/_layers.py``) and importing it runs
this file.
"""

__all__: list[str] = []
