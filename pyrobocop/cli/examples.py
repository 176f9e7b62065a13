"""The bundled example a command line names: finding it, its factory's arguments, the schemes it takes, solving it,
and recognising the one a saved solution records."""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable, Mapping
from typing import Any

from .. import _solve
from ..examples.registry import Example, all_examples, unknown_example_message
from ..results.files import json_safe
from ..results.solution import Solution
from ..transcription.schemes import Scheme
from .usage import UsageError

log = logging.getLogger("pyrobocop")


def find_example(name: str) -> Example:
    """The bundled example ``name``; a ``UsageError`` suggesting the closest names otherwise."""
    examples = all_examples()
    if name not in examples:
        raise UsageError(unknown_example_message(name, examples))
    return examples[name]


def check_available(example: Example) -> None:
    """A ``UsageError`` naming what to install when a distribution the example requires is missing here."""
    reason = example.unavailable()
    if reason:
        raise UsageError(reason)


def example_arguments(example: Example, *, coarse: bool, original: bool) -> dict[str, Any]:
    """The keyword arguments for the example's factory (and ``run``): its coarse grid, ``original=True``."""
    kwargs = dict(example.coarse) if coarse else {}
    if original:
        if not has_original(example):
            having = [name for name, ex in all_examples().items() if has_original(ex)]
            raise UsageError(f"example {example.name!r} has no original=True variant; examples with one: "
                             f"{', '.join(having)}")
        kwargs["original"] = True
    return kwargs


def check_scheme(example: Example, scheme: Scheme | None) -> None:
    """Refuse ``--scheme`` for examples that are valid with their own scheme only (``Example.fixed_scheme``) and
    for those whose ``run`` makes its own solves without a ``scheme`` keyword (before anything is written)."""
    if scheme is None:
        return
    if example.fixed_scheme and scheme != example.scheme:
        raise UsageError(f"example {example.name!r} works with {example.scheme!r} only ({example.fixed_scheme}); "
                         f"--scheme {scheme!r} is refused")
    accepted = accepted_keywords(example.run) if example.run is not None else None
    if accepted is not None and "scheme" not in accepted:
        raise UsageError(f"example {example.name!r} runs its own solves and does not take --scheme")



def example_of(solution: Solution) -> tuple[Example | None, Any]:
    """The bundled example recorded in ``solution.example`` and its problem rebuilt from the recorded arguments;
    (None, None) with a warning when the solution records none, an unknown one, or arguments ``pyrobocop solve``
    does not write (the file is untrusted: only the example's own grids reach its factory): then generic figures."""
    name = solution.example.get("name")
    examples = all_examples()
    if name not in examples:
        what = f"names the unknown example {name!r}" if name else "records no bundled example"
        log.warning("the solution %s: drawing the generic figures only", what)
        return None, None
    example = examples[name]
    reason = example.unavailable()
    if reason:
        log.warning("%s; drawing the generic figures only", reason)
        return None, None
    arguments = solution.example.get("arguments")
    if arguments not in _recordable_arguments(example):
        log.warning("the solution records arguments %r for example %r, which `pyrobocop solve` does not write: "
                    "drawing the generic figures only", arguments, name)
        return None, None
    return example, example.factory(**arguments)


def _recordable_arguments(example: Example) -> list[dict[str, Any]]:
    """Every ``example_arguments`` the command line can record for ``example``, as JSON gives them back."""
    found = []
    for coarse in (False, True):
        for original in (False, True):
            try:
                found.append(json_safe(example_arguments(example, coarse=coarse, original=original)))
            except UsageError:  # no original=True variant
                pass
    return found


def solve_example(example: Example, kwargs: Mapping[str, Any], *, scheme: Scheme | None,
                  verbose: bool) -> tuple[Any, Solution]:
    """Solve ``example`` with the factory's ``kwargs``; returns (problem or None when ``run`` builds its own, solution).

    ``example.run(**kwargs)`` also receives ``verbose`` and ``scheme`` when its signature accepts them.
    """
    if example.run is None:
        problem = example.factory(**kwargs)
        solution = _solve.solve(problem, scheme=scheme or example.scheme, ipopt_options=dict(example.ipopt_options),
                                verbose=verbose, **example.solve_kwargs)
        return problem, solution
    accepted = accepted_keywords(example.run)
    extra: dict[str, Any] = {}
    if accepted is None or "verbose" in accepted:
        extra["verbose"] = verbose
    if scheme is not None:  # check_scheme refused a run without the keyword
        extra["scheme"] = scheme
    return None, example.run(**kwargs, **extra)


def has_original(example: Example) -> bool:
    """Whether the example's factory (and ``run``) take ``original=``: it has the original's model variant."""
    return all(_takes(fn, "original") for fn in (example.factory, example.run) if fn is not None)


def has_animation(example: Example) -> bool:
    """Whether the example draws an animation: its ``plots`` take ``gif=``."""
    return example.plots is not None and _takes(example.plots, "gif")


def _takes(fn: Callable[..., Any], keyword: str) -> bool:
    accepted = accepted_keywords(fn)
    return accepted is None or keyword in accepted


def accepted_keywords(fn: Callable[..., Any]) -> set[str] | None:
    """Keyword names ``fn`` accepts; None when it takes ``**kwargs`` (anything goes)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}

