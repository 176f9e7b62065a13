"""Registry of bundled examples: name -> how to build, solve and coarsen it.

Each example module defines ``EXAMPLES: list[Example]``; ``MODULES`` lists the modules scanned.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ..transcription.schemes import Radau, Scheme

MODULES = (
    "pendulum",
    "cartpole",
    "acrobot",
    "quadrotor",
    "pushing",
    "pendulum_softwalls",
    "vbp",
    "car",
    "pushing_obstacles",
    "mode_sequence",
    "bdu",
    "cartpole_softwalls",
    "brachistochrone",
    "goddard",
    "cartpole_dymos",
    "switching",
    "learned_pendulum",
    "pendulum_estimation",
    "arm_reach",
    "arm_payload",
)


@dataclass(frozen=True)
class Example:
    """A bundled example.

    ``factory(**kwargs)`` returns a problem instance in the PyRoboCOP protocol; ``coarse`` are the keyword arguments
    the test suite uses for a small grid. ``solve_kwargs`` are extra keyword arguments for ``pyrobocop.solve``
    (for instance ``complementarity=...``); ``run`` replaces the plain ``solve`` call for examples that need
    more than one solve (mode enumeration, estimation): ``run(**kwargs) -> Solution``. ``plots(solution, problem,
    out_dir) -> list[Path]`` writes example-specific figures (paths of the files written) beside the generic ones.
    ``fixed_scheme``, when set, says why the example is valid with its own ``scheme`` only (for instance data
    simulated with that scheme); the command line then refuses other schemes and ``pyrobocop examples`` says so.
    """

    name: str
    description: str
    factory: Callable[..., Any]
    scheme: Scheme = Radau(1)
    ipopt_options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    coarse: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    solve_kwargs: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    run: Callable[..., Any] | None = None
    plots: Callable[..., Any] | None = None
    labels: Mapping[str, tuple[str, ...]] | None = None  # {"x": names, "y": ..., "u": ...} for the plots
    fixed_scheme: str = ""


def all_examples() -> dict[str, Example]:
    """Every bundled example by name, in registry order."""
    found: dict[str, Example] = {}
    for module in MODULES:
        for example in importlib.import_module(f"{__package__}.{module}").EXAMPLES:
            if example.name in found:
                raise RuntimeError(f"duplicate example name {example.name!r} in module {module!r}")
            found[example.name] = example
    return found


def get_example(name: str) -> Example:
    """The example called ``name``; a ``KeyError`` lists the known names."""
    examples = all_examples()
    if name not in examples:
        raise KeyError(unknown_example_message(name, examples))
    return examples[name]


def unknown_example_message(name: str, known: Mapping[str, Example]) -> str:
    """``unknown example 'pendulm'; did you mean 'pendulum'?`` followed by every known name."""
    close = difflib.get_close_matches(name, list(known), n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return f"unknown example {name!r}{hint} (known examples: {', '.join(known)})"
