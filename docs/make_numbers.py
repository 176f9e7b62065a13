"""The numbers the documentation quotes from pyrobocop's own results, produced by running the code.

A page marks each generated block::

    <!-- numbers: NAME -->
    ...written by this script...
    <!-- /numbers -->

``python docs/make_numbers.py`` recomputes every block and rewrites it in place; ``python docs/make_numbers.py NAME ...``
only those. ``tests/test_docs_numbers.py`` recomputes them and checks that the pages say what the code gives today
(iterations within a few per cent, numbers to the digits shown), so a page cannot go stale silently.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

BLOCK = re.compile(r"(<!-- numbers: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- /numbers -->)", re.S)

#: formulation label -> how to build it (``None``: the default)
FORMULATIONS = {
    "(i) PerPair(1e-4)": lambda P: P.PerPair(delta=1e-4),
    "(ii) PerElement(1e-4)": lambda P: P.PerElement(delta=1e-4),
    "(iii) PerPair(BarrierLinked())": lambda P: P.PerPair(delta=P.BarrierLinked()),
    "(iv) PerElement(BarrierLinked())": lambda P: P.PerElement(delta=P.BarrierLinked()),
    "(v) Penalty(1e3)": lambda P: P.Penalty(weight=1e3),
    "Homotopy()": lambda P: P.Homotopy(),
    "Homotopy(per_element=True), the default": lambda P: None,
    "the original's driver (per element, barrier link, its scaling)":
        lambda P: P.complementarity.from_original(1, 1),
}


def complementarity_pushing() -> str:
    """Every complementarity formulation on planar pushing with slipping, T = 100, Radau(1)."""
    import pyrobocop as P
    from pyrobocop.examples.registry import get_example

    example = get_example("pushing")
    rows = ["| pushing, T = 100, Radau(1) | status | iterations | objective | residual |",
            "|---|---|---|---|---|"]
    for label, make in FORMULATIONS.items():
        sol = P.solve(example.factory(), example.scheme, complementarity=make(P))
        rows.append(f"| {label} | {sol.status.name} | {sol.iterations} | {sol.objective:.6f} | "
                    f"{sol.complementarity_residual:.1e} |")
    return "\n".join(rows) + "\n"


def gallery_optima() -> str:
    """The peer-gallery examples' optima with their default settings, against the published ones."""
    import pyrobocop as P
    from pyrobocop.examples.registry import get_example

    rows = ["| example | published | pyrobocop (`pyrobocop solve NAME`) | iterations |", "|---|---|---|---|"]
    published = {"brachistochrone": ("t_f = 1.8016 s (dymos)", lambda s: f"t_f = {s.p[0]:.5f} s"),
                 "goddard": ("h(t_f) = 1.0128 (COPS)", lambda s: f"h(t_f) = {-s.objective:.5f}"),
                 "cartpole_dymos": ("J = 58.83 (dymos, Radau 40 × 3)", lambda s: f"J = {s.objective:.4f}"),
                 "switching": ("J = 0.040552 (analytic)", lambda s: f"J = {s.objective:.7f}")}
    for name, (reference, show) in published.items():
        example = get_example(name)
        sol = example.run() if example.run is not None else P.solve(
            example.factory(), example.scheme, ipopt_options=dict(example.ipopt_options),
            **dict(example.solve_kwargs))
        rows.append(f"| `{name}` | {reference} | {show(sol)} | {sol.iterations} |")
    return "\n".join(rows) + "\n"


def pendulum_estimation() -> str:
    """The damped pendulum's length and friction estimated from its noisy angle (the example's defaults)."""
    from pyrobocop.examples.registry import get_example

    sol = get_example("pendulum_estimation").run()
    truth = sol.report["true"]
    cells = []
    for name, value in sol.report["estimate"].items():
        cells.append(f"{value:.5f} ({100 * abs(value - truth[name]) / truth[name]:.2g} % error)")
    header = " | ".join(sol.report["estimate"])
    return (f"| | {header} |\n|---|---|---|\n| true | {' | '.join(f'{v:g}' for v in truth.values())} |\n"
            f"| pyrobocop, noise std {sol.report['noise std [rad]']:g} rad | {' | '.join(cells)} |\n")


BLOCKS: dict[str, Callable[[], str]] = {
    "complementarity-pushing": complementarity_pushing,
    "gallery-optima": gallery_optima,
    "pendulum-estimation": pendulum_estimation,
}


def pages() -> dict[Path, str]:
    return {p: p.read_text("utf-8") for p in sorted(HERE.rglob("*.md"))}


def blocks_in(text: str) -> dict[str, str]:
    """``{name: body}`` of every generated block in a page's text."""
    return {m["name"]: m["body"] for m in BLOCK.finditer(text)}


def rewrite(names: list[str]) -> None:
    computed = {name: BLOCKS[name]() for name in names}
    for path, text in pages().items():
        new = BLOCK.sub(lambda m: m.group(1) + computed.get(m["name"], m["body"]) + m.group(4), text)
        if new != text:
            path.write_text(new, "utf-8")
            print(f"rewrote {path.relative_to(HERE)}")  # noqa: T201 - a script's report


if __name__ == "__main__":
    import logging

    logging.disable(logging.INFO)
    unknown = sorted(set(sys.argv[1:]) - set(BLOCKS))
    if unknown:
        raise SystemExit(f"unknown block(s) {unknown}; known: {sorted(BLOCKS)}")
    rewrite(sys.argv[1:] or list(BLOCKS))
