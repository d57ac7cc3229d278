"""The house, measured: the import graph of ``dvs_rg/`` has no circle, no module imports
another's private names, the layers below never import the ones above, and modules stay
short (issue 22)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dvs_rg"
MOST_LINES = 400
#: Modules allowed over MOST_LINES, with the length each may not exceed (none now).
STILL_LONG: dict[str, int] = {}


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        found[name.removesuffix(".__init__")] = path
    return found


def _imports(path: Path, modules: dict[str, Path]) -> tuple[set[str], list[tuple[str, str]]]:
    """The package modules ``path`` imports (anywhere in it) and the private names it takes."""
    deps, private = set(), []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "dvs_rg":
            deps.add(node.module)
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    private.append((node.module, alias.name))
                if f"{node.module}.{alias.name}" in modules:
                    deps.add(f"{node.module}.{alias.name}")
        elif isinstance(node, ast.Import):
            deps |= {a.name for a in node.names if a.name.split(".")[0] == "dvs_rg"}
    return {d for d in deps if d in modules}, private


def _graph() -> tuple[dict[str, set[str]], dict[str, list]]:
    modules = _modules()
    graph, private = {}, {}
    for name, path in modules.items():
        deps, taken = _imports(path, modules)
        graph[name] = deps - {name, "dvs_rg"}  # the package's __init__ holds no code of its own
        if taken:
            private[name] = taken
    return graph, private


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return path[path.index(w):] + [w]
            if w not in state and (found := visit(w)):
                return found
        path.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def test_the_import_graph_has_no_circle():
    graph, _ = _graph()
    assert _cycle(graph) is None, f"an import circle: {' -> '.join(_cycle(graph))}"


def test_no_module_imports_another_modules_private_names():
    _, private = _graph()
    assert not private, f"private names imported across modules: {private}"


def test_the_lower_layers_never_import_the_upper_ones():
    graph, _ = _graph()
    lower = {"dvs_rg.sim": ("torch", "torchrl", "tensordict"), "dvs_rg.scenario": ("torch", "torchrl")}
    upper = ("dvs_rg.train", "dvs_rg.evaluate", "dvs_rg.headroom", "dvs_rg.replay", "dvs_rg.report", "dvs_rg.tune")
    for name, deps in graph.items():
        if name.startswith(("dvs_rg.sim", "dvs_rg.scenario", "dvs_rg.models", "dvs_rg.objectives", "dvs_rg.envs")):
            assert not deps & set(upper), f"{name} imports {deps & set(upper)}"
    for prefix, banned in lower.items():
        for name, path in _modules().items():
            if name.startswith(prefix):
                tree = ast.parse(path.read_text())
                roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
                roots |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
                assert not roots & set(banned), f"{name} imports {roots & set(banned)}"
    for name in graph:
        if name.startswith("dvs_rg.models") or name.startswith("dvs_rg.objectives"):
            assert not any(d.startswith("dvs_rg.sim") for d in graph[name]), f"{name} imports SUMO's layer"


def test_modules_stay_short():
    long = {}
    for name, path in _modules().items():
        lines = len(path.read_text().splitlines())
        if lines > STILL_LONG.get(name, MOST_LINES):
            long[name] = lines
    assert not long, f"modules over {MOST_LINES} lines (or longer than they were): {long}"
    for name in STILL_LONG:  # a module split below the limit leaves the list
        assert len(_modules()[name].read_text().splitlines()) > MOST_LINES, f"{name} is short now: drop it from STILL_LONG"
