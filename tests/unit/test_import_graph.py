"""The import graph of ``headopt``: no cycle between its modules, no upward layer import.

Every ``import`` statement of every module under ``src/headopt`` counts, wherever it is
written: at module top, inside a function, under ``if TYPE_CHECKING:`` or in a
``try:``. An import hidden in a function still states a dependency, and a cycle or an
upward dependency hidden that way is still one.

Run as a script to print the graph's problems (exit status 1 if there are any)::

    PYTHONPATH=src python tests/unit/test_import_graph.py
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "headopt"

# The layers, lowest first (docs/ARCHITECTURE.md). A module may import its own layer and
# the layers below it. Rooms on one line are peers (they may import each other, cycles
# apart); the first package component after ``headopt`` names the room. The report
# builders sit below the study runner, which calls them (they never read a study).
LAYERS: tuple[tuple[str, ...], ...] = (
    # the dependency guard, lazy package names, input errors and the closest-name helper,
    # progress lines and bars, figures without pyplot, remembered stop signals:
    # none imports anything of headopt
    ("_versions", "_lazy", "_figures", "errors", "progress", "interrupts"),
    ("laws",),
    ("geometry",),
    ("params",),
    ("trees", "head"),
    ("sim",),
    ("uq", "opt", "calibration"),
    ("report",),
    ("study",),
    # the interactive explorer: views and runs of a design, saved as a study
    ("explore",),
    ("cli", "bench_commands"),
)
# The package's own ``headopt/__init__.py`` is the version string only; it sits below all.
RANK = {room: rank for rank, rooms in enumerate(LAYERS) for room in rooms}


@dataclass(frozen=True)
class ImportEdge:
    """One ``import`` statement of ``source`` naming the headopt module ``target``."""

    source: str
    target: str
    line: int

    def __str__(self) -> str:
        return f"{self.source}:{self.line} -> {self.target}"


def module_files(root: Path = SOURCE) -> dict[str, Path]:
    """Map every module name under ``root/headopt`` to its file."""
    modules = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _resolve_relative(module: str, is_package: bool, level: int, name: str | None) -> str:
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join(base + ([name] if name else []))


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> Iterator[ImportEdge]:
    """Every headopt module that ``module`` imports, one edge per statement and target.

    ``from headopt.a import b`` names ``headopt.a.b`` when that is a module, else
    ``headopt.a``; ``import headopt.a.b`` names ``headopt.a.b``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = (
                _resolve_relative(module, is_package, node.level, node.module)
                if node.level
                else node.module or ""
            )
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                targets.append(submodule if submodule in modules else base)
        for target in dict.fromkeys(targets):
            if target.split(".")[0] != PACKAGE:
                continue
            while target not in modules and "." in target:
                target = target.rsplit(".", 1)[0]
            if target != module:
                yield ImportEdge(module, target, node.lineno)


def import_graph(root: Path = SOURCE) -> dict[str, list[ImportEdge]]:
    """The import edges of every headopt module (sorted by line)."""
    modules = module_files(root)
    return {
        name: sorted(imports_of(name, path, modules), key=lambda e: (e.line, e.target))
        for name, path in modules.items()
    }


def room(module: str) -> str | None:
    """The room (layer member) of ``module``; ``None`` for ``headopt`` itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def upward_imports(graph: dict[str, list[ImportEdge]]) -> list[ImportEdge]:
    """Edges from a lower layer into a higher one (or into an unlisted room)."""
    bad = []
    for edges in graph.values():
        for edge in edges:
            source, target = room(edge.source), room(edge.target)
            if target is None:
                continue  # headopt/__init__.py: the version string, below every layer
            if source is None or RANK.get(target, len(LAYERS)) > RANK.get(source, -1):
                bad.append(edge)
    return bad


def unlisted_rooms(graph: dict[str, list[ImportEdge]]) -> list[str]:
    """Rooms present in the source but absent from ``LAYERS``."""
    return sorted({r for m in graph if (r := room(m)) is not None and r not in RANK})


def import_cycles(graph: dict[str, list[ImportEdge]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []
    counter = 0

    def visit(start: str) -> None:  # iterative, so deep graphs cannot hit the recursion limit
        nonlocal counter
        work = [(start, iter(e.target for e in graph[start]))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, successors = work[-1]
            for nxt in successors:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(e.target for e in graph[nxt])))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        components.append(sorted(component))

    for name in graph:
        if name not in index:
            visit(name)
    return sorted(components)


def cycle_edges(graph: dict[str, list[ImportEdge]], component: list[str]) -> list[ImportEdge]:
    """The import statements that keep ``component`` strongly connected."""
    members = set(component)
    return [e for m in component for e in graph[m] if e.target in members]


def report(graph: dict[str, list[ImportEdge]]) -> list[str]:
    """Human-readable lines, one per problem (empty when the graph is clean)."""
    lines = [f"room not in LAYERS: {r}" for r in unlisted_rooms(graph)]
    for component in import_cycles(graph):
        lines.append("import cycle: " + ", ".join(component))
        lines.extend(f"    {edge}" for edge in cycle_edges(graph, component))
    lines.extend(f"upward import: {edge}" for edge in upward_imports(graph))
    return lines


# -- the checker's own behaviour, on small synthetic packages ------------------------


def _write_package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / PACKAGE / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def test_finds_a_cycle_hidden_in_a_function(tmp_path: Path) -> None:
    _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "opt/__init__.py": "",
            "opt/a.py": "from headopt.opt import b\n",
            "opt/b.py": "def f():\n    from headopt.opt.a import thing\n",
        },
    )
    graph = import_graph(tmp_path)
    assert import_cycles(graph) == [["headopt.opt.a", "headopt.opt.b"]]
    assert [str(e) for e in cycle_edges(graph, ["headopt.opt.a", "headopt.opt.b"])] == [
        "headopt.opt.a:1 -> headopt.opt.b",
        "headopt.opt.b:2 -> headopt.opt.a",
    ]


def test_finds_upward_relative_and_type_checking_imports(tmp_path: Path) -> None:
    _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "laws/__init__.py": "",
            "laws/x.py": "from ..sim import run\n",
            "sim/__init__.py": "def run():\n    pass\n",
            "opt/__init__.py": "",
            "opt/api.py": (
                "from typing import TYPE_CHECKING\n"
                "if TYPE_CHECKING:\n    from headopt.study.kinds import common\n"
                "from headopt.laws import x\n"
            ),
            "study/__init__.py": "",
            "study/kinds/__init__.py": "",
            "study/kinds/common.py": "import headopt.opt.api\nimport headopt.laws.x\n",
        },
    )
    graph = import_graph(tmp_path)
    # opt.api -> study.kinds.common (type hints only) -> opt.api is still a cycle
    assert import_cycles(graph) == [["headopt.opt.api", "headopt.study.kinds.common"]]
    assert [str(e) for e in upward_imports(graph)] == [
        "headopt.laws.x:1 -> headopt.sim",
        "headopt.opt.api:3 -> headopt.study.kinds.common",
    ]
    assert unlisted_rooms(graph) == []


def test_a_clean_package_passes(tmp_path: Path) -> None:
    _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "laws/__init__.py": "from headopt.laws.feeding import f\n",
            "laws/feeding.py": "import numpy\nfrom headopt.laws import backend\n",
            "laws/backend.py": "",
            "sim/__init__.py": "from headopt.laws.feeding import f\nimport headopt\n",
            "widgets/__init__.py": "",
        },
    )
    graph = import_graph(tmp_path)
    assert graph["headopt.laws.feeding"] == [
        ImportEdge("headopt.laws.feeding", "headopt.laws.backend", 2)]
    assert import_cycles(graph) == [] and upward_imports(graph) == []
    assert unlisted_rooms(graph) == ["widgets"]


# -- the real package ------------------------------------------------------------------


@pytest.fixture(scope="module")
def graph() -> dict[str, list[ImportEdge]]:
    return import_graph()


def test_every_room_has_a_layer(graph: dict[str, list[ImportEdge]]) -> None:
    assert unlisted_rooms(graph) == []


def test_no_import_cycle(graph: dict[str, list[ImportEdge]]) -> None:
    problems = [
        f"{', '.join(c)}: " + "; ".join(str(e) for e in cycle_edges(graph, c))
        for c in import_cycles(graph)
    ]
    assert problems == []


def test_no_upward_import(graph: dict[str, list[ImportEdge]]) -> None:
    assert [str(e) for e in upward_imports(graph)] == []


if __name__ == "__main__":
    found = report(import_graph())
    print("\n".join(found) if found else "import graph clean: no cycle, no upward import")
    sys.exit(1 if found else 0)
