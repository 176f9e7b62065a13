"""The layering of ``pyrobocop/_layers.py``, checked on every module's imports (parsed with ``ast``, so imports
inside functions count as much as those at the top)."""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

from pyrobocop._layers import LAYERS, ROOT, layer_of, unit_of

PACKAGE = Path(__file__).resolve().parents[1] / ROOT


@dataclass(frozen=True)
class Import:
    source: str  # the importing module
    target: str  # the imported module (a module of the package)
    line: int
    annotation_only: bool  # under `if TYPE_CHECKING:`


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return out


MODULES = _modules()


def _known(name: str) -> str:
    while name not in MODULES and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    inside: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            inside.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return inside


def imports_of(module: str) -> list[Import]:
    """Every import of the package's modules in ``module``, resolved to module names."""
    path, is_package = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    annotation = _type_checking_nodes(tree)
    here = module.split(".") if is_package else module.split(".")[:-1]
    found: dict[tuple[str, int], Import] = {}
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names if a.name == ROOT or a.name.startswith(ROOT + ".")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(here[:len(here) - node.level + 1] + ([node.module] if node.module else []))
            elif node.module and (node.module == ROOT or node.module.startswith(ROOT + ".")):
                base = node.module
            else:
                continue
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
        for target in targets:
            target = _known(target)
            if target != module:
                found[target, node.lineno] = Import(module, target, node.lineno, id(node) in annotation)
    return list(found.values())


ALL_IMPORTS = [imp for module in MODULES for imp in imports_of(module)]


def test_every_module_has_a_layer():
    orphans = sorted(m for m in MODULES if not unit_of(m))
    assert not orphans, f"modules in no layer of pyrobocop/_layers.py: {orphans}"
    units = [u for layer in LAYERS for u in layer]
    assert len(units) == len(set(units)), "a unit is listed twice in LAYERS"


def test_a_package_split_across_layers_has_an_empty_face():
    # importing pyrobocop.examples.registry runs pyrobocop/examples/__init__.py: it must import nothing
    for unit in (u for layer in LAYERS for u in layer if "." in u):
        face = unit.rsplit(".", 1)[0]
        assert not imports_of(f"{ROOT}.{face}"), f"{face}/__init__.py imports modules; {unit} is layered on its own"


def _against_the_order(imp: Import) -> str | None:
    source, target = unit_of(imp.source), unit_of(imp.target)
    if source == target:
        return None
    if target == "__init__":
        return "imports the package's face (pyrobocop/__init__.py); import the module that defines the name"
    i, j = layer_of(source), layer_of(target)
    if j > i:
        return f"{target} is in layer {j}, right of {source} (layer {i})"
    if j == i:
        return f"{target} and {source} share layer {i}: independent packages do not import each other"
    return None


def test_imports_follow_the_layers():
    broken = [f"{imp.source}:{imp.line} imports {imp.target}: {why}"
              for imp in ALL_IMPORTS if (why := _against_the_order(imp))]
    assert not broken, "imports against pyrobocop/_layers.py:\n" + "\n".join(broken)


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def _runtime_edges() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {}
    for imp in ALL_IMPORTS:
        if not imp.annotation_only:
            edges.setdefault(imp.source, set()).add(imp.target)
    return edges


def test_no_module_cycles():
    cycles = _cycles(_runtime_edges())
    assert not cycles, "modules importing each other (directly or around a loop): " + "; ".join(
        " <-> ".join(c) for c in cycles)


# ---- the checks themselves catch what they are for -----------------------------------------------------------
def test_the_parser_sees_function_level_and_relative_imports():
    # parametric/compiled.py imports lean at the top; batch/task.py imports the registry inside functions
    assert any(i.target == "pyrobocop.parametric.lean" and not i.annotation_only
               for i in imports_of("pyrobocop.parametric.compiled"))
    task = [i for i in imports_of("pyrobocop.batch.task") if i.target == "pyrobocop.examples.registry"]
    assert task and all(not i.annotation_only for i in task)
    lean = [i for i in imports_of("pyrobocop.parametric.lean") if i.target == "pyrobocop.parametric.compiled"]
    assert lean and all(i.annotation_only for i in lean)


@pytest.mark.parametrize(("source", "target", "expected"), [
    ("pyrobocop.protocol.compat", "pyrobocop.transcription.schemes", "right of protocol"),
    ("pyrobocop.batch.task", "pyrobocop.examples.cartpole", "right of batch"),
    ("pyrobocop.nlp.ipopt", "pyrobocop", "the package's face"),
    ("pyrobocop.nlp.ipopt", "pyrobocop.transcription.layout", None),
    ("pyrobocop.batch.task", "pyrobocop.examples.registry", None),
])
def test_an_import_against_the_order_is_named(source, target, expected):
    why = _against_the_order(Import(source, target, 1, False))
    assert (why is None) if expected is None else (expected in why)


def test_a_cycle_is_found():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
