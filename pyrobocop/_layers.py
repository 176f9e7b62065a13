"""The package's layers, left to right: the one written statement of which module may import which.

A module may import from its own package (a folder, or a top-level module) and from packages in layers to its
left, never from its own layer's other packages or from the right. Inside a package, modules import each other
freely but without a cycle: the import graph of the package's modules (top-level and function-level imports alike)
is acyclic. An annotation-only import (under ``if TYPE_CHECKING:``, never executed) must respect the layers too, but
may point back inside its package: that is how a helper module names the class that owns it
(``parametric/lean.py`` annotates ``CompiledProblem``).

``tests/test_layers.py`` parses every module's imports with ``ast`` and fails on an import against this order, on
a cycle, and on a module that belongs to no layer (a new package is placed here first).

Why this order (data flow, see DEVELOPERS.md): the user's class becomes a ``ProblemSpec`` (``protocol``), which the
collision pass wraps (``collision``) and the transcription turns into z, rows and element maps (``transcription``);
``nlp`` holds the NLP and the solvers that run it, which the complementarity strategies build and drive
(``complementarity``); ``results`` reads a solve; ``pipeline`` and ``_solve`` wire one solve; everything right of
them is built on ``solve``: compiled problems, batches, the search for starts and the diagnosis of infeasibility
(both run batches), mode sequences, figures (which draw mode sequences; ``ClosedLoop.plot`` and the estimation
fits call them), estimation, MPC, robots from URDF (protocol classes built from a model file; the 3-D
replay draws through ``viz``), the bundled examples and the command line. ``examples.registry`` (the
catalogue: names, factories imported by module name when asked for) sits left of ``batch``, whose ``Task.example``
resolves names through it; the examples themselves use everything. ``pyrobocop/__init__.py`` is the face, right of all.
``filippov`` (Filippov systems written as protocol problems) needs only ``protocol``: it sits beside ``collision``.
"""

from __future__ import annotations

#: Each layer is a tuple of independent packages (``pyrobocop.<name>``; a dotted name places one module on its own).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("_version", "_layers", "errors", "_logging"),
    ("_validate",),
    ("protocol",),
    ("collision", "filippov"),
    ("transcription",),
    ("nlp",),
    ("complementarity",),
    ("results",),
    ("pipeline",),
    ("_solve",),
    ("derivatives",),
    ("parametric",),
    ("examples.registry",),
    ("batch",),
    ("search",),
    ("diagnosis",),
    ("modes",),
    ("viz",),
    ("estimation",),
    ("mpc",),
    ("robots",),
    ("examples",),
    ("cli",),
    ("__init__", "__main__"),
)

ROOT = "pyrobocop"


def unit_of(module: str) -> str:
    """The layer entry a module belongs to: the longest entry that is the module or a package above it
    (``"pyrobocop"`` itself is ``"__init__"``); ``""`` when none."""
    if module == ROOT:
        return "__init__"
    rel = module[len(ROOT) + 1:] if module.startswith(ROOT + ".") else module
    best = ""
    for layer in LAYERS:
        for name in layer:
            if (rel == name or rel.startswith(name + ".")) and len(name) > len(best):
                best = name
    return best


def layer_of(unit: str) -> int:
    """The index of the layer holding ``unit`` (an entry of ``LAYERS``)."""
    for i, layer in enumerate(LAYERS):
        if unit in layer:
            return i
    raise KeyError(unit)
