"""The layers import downward: no import cycle among uavland's modules.

Every module of ``src/uavland`` is parsed with :mod:`ast`; every import counts, a
function-level one as much as a top-level one (it is the same dependency, only later), except
those under ``if TYPE_CHECKING:`` (they never run). ``from uavland.x import y`` is an edge to
``uavland.x.y`` when that is a module, else to ``uavland.x`` (a package's ``__init__``
re-exporting its modules is an edge to the package). Importing a module also runs its parent
packages' ``__init__``, but that is not counted: a package re-exporting its own modules would
otherwise be a cycle with each of them.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import uavland

#: The package's source tree.
ROOT = Path(uavland.__file__).resolve().parent

#: Cycles known and accepted for now, each as the sorted tuple of its modules, with the reason
#: and who owns the files. Keep this empty where possible; a cycle not listed fails the test.
ALLOWED_CYCLES: dict[tuple[str, ...], str] = {
    # None today. An entry is a sorted tuple of the cycle's modules -> why it is allowed; the
    # last one (simulation <-> trajectory, through State) went with State into uavland.state.
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement, at any depth, except in the body of ``if TYPE_CHECKING:``."""
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is one of uavland's modules."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in _imports(ast.parse(path.read_text(), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - (node.level - 1)]
                    base = ".".join([*anchor, base] if base else anchor)
                targets = [f"{base}.{alias.name}" for alias in node.names]
            for target in targets:
                resolved = _resolve(target, modules)
                if resolved is not None and resolved != name:
                    graph[name].add(resolved)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def _path(graph: dict[str, set[str]], component: list[str]) -> str:
    """One cycle through the component's first module, as ``a -> b -> a``."""
    members = set(component)
    start = component[0]
    trail = [start]
    seen = {start}
    while True:
        here = trail[-1]
        nexts = sorted(graph[here] & members)
        if start in nexts and len(trail) > 1:
            return " -> ".join([*trail, start])
        step = next((n for n in nexts if n not in seen), None)
        if step is None:  # pragma: no cover - a component always closes on its start
            return " -> ".join(trail)
        trail.append(step)
        seen.add(step)


def test_the_cycle_finder_names_every_module_of_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}}
    assert _cycles(graph) == [["a", "b", "c"]]  # a self-import is not a cycle of modules
    assert _path(graph, ["a", "b", "c"]) == "a -> b -> c -> a"


def test_type_checking_imports_are_left_out() -> None:
    tree = ast.parse(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    import uavland.sweep\n"
        "def f():\n    import uavland.viz\n"
    )
    names = [alias.name for node in _imports(tree) for alias in node.names]
    assert sorted(names) == ["TYPE_CHECKING", "uavland.viz"]


def test_the_graph_sees_function_level_imports() -> None:
    graph = _graph()
    # uavland.__getattr__ imports the sweep inside the function.
    assert "uavland.sweep" in graph["uavland"]
    assert "uavland.sweep.boundary" in graph["uavland.sweep"]


def test_there_is_no_import_cycle() -> None:
    graph = _graph()
    cycles = [c for c in _cycles(graph) if tuple(c) not in ALLOWED_CYCLES]
    message = "; ".join(f"{{{', '.join(c)}}}: {_path(graph, c)}" for c in cycles)
    assert not cycles, f"import cycles: {message}"


def test_the_allowed_cycles_are_still_there() -> None:
    """An allowed cycle that was removed is taken off the list."""
    found = {tuple(c) for c in _cycles(_graph())}
    stale = [c for c in ALLOWED_CYCLES if c not in found]
    assert not stale, f"allowed cycles no longer found (remove them from the list): {stale}"
