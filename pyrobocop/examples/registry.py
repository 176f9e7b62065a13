"""Registry of bundled examples: name -> how to build, solve and coarsen it.

Each example module defines ``EXAMPLES: list[Example]``; ``MODULES`` lists the modules scanned.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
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

#: the extra of pyproject.toml ([project.optional-dependencies]) that installs each distribution an example may
#: require (``Example.requires``); tests/test_examples.py checks it against pyproject.toml
EXTRAS: Mapping[str, str] = MappingProxyType({"example-robot-data": "robot-data", "mujoco": "robotics",
                                              "pin": "robotics"})
#: the module each imported distribution of ``EXTRAS`` is imported as (the name a ``ModuleNotFoundError`` carries
#: when it is missing); example-robot-data is only read as files (``robots.urdf.example_robot_data``), never
#: imported. tests/test_package.py checks the names against the installed distributions' files
IMPORT_NAMES: Mapping[str, str] = MappingProxyType({"mujoco": "mujoco", "pin": "pinocchio"})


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
    ``requires`` names the distributions (as pip spells them, e.g. ``"example-robot-data"``) the example needs
    beyond the core install. Whether they are installed is looked up when asked (``missing()``), never stored:
    distributions rather than modules, since example-robot-data installs data files and no importable module.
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
    requires: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        # a bare string would be read as a tuple of one-letter names, each of them "missing"
        if not isinstance(self.requires, tuple) or not all(isinstance(r, str) and r for r in self.requires):
            raise TypeError(f"Example {self.name!r}: requires must be a tuple of distribution names; got "
                            f"{self.requires!r}")

    def missing(self) -> tuple[str, ...]:
        """The distributions of ``requires`` that are not installed here, in the order given."""
        return tuple(name for name in self.requires if not _installed(name))

    def unavailable(self) -> str:
        """Why the example cannot run here, naming what to install (``pip install '.[robot-data]'``); ``""`` when
        every distribution it requires is installed."""
        missing = self.missing()
        if not missing:
            return ""
        which = "is" if len(missing) == 1 else "are"
        return (f"example {self.name!r} needs {' and '.join(missing)}, which {which} not installed: "
                f"{install_hint(missing)}")


def install_hint(distributions: tuple[str, ...]) -> str:
    """The command that installs ``distributions``: the extras of ``EXTRAS`` for those it lists, the distribution
    itself for the others."""
    extras = sorted({EXTRAS[d] for d in distributions if d in EXTRAS})
    words = ([f"'.[{','.join(extras)}]'"] if extras else []) + [d for d in distributions if d not in EXTRAS]
    return "pip install " + " ".join(words)


def _installed(distribution: str) -> bool:
    try:
        metadata.distribution(distribution)
    except metadata.PackageNotFoundError:
        return False
    return True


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
