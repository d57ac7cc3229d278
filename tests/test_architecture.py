"""The house, measured: the import graph of ``dvs_rg/`` has no circle, no module imports
another's private names, each layer package imports only the ones below it in
:data:`LAYERS` (the order ``docs/ARCHITECTURE.md`` draws), nothing imports an entry module,
and modules stay short (issues 22 and 36)."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dvs_rg"
MOST_LINES = 400
#: The layer packages, lowest first: each imports only itself and the ones before it.
#: ``models`` and ``objectives`` share a level above ``config`` but import ``core`` only.
LAYERS = ("core", "scenario", "sim", "config", "models", "objectives", "envs", "algorithms",
          "rollout", "training", "evaluation", "studies")  # fmt: skip
#: Packages that never import torch (they load in a second, before a run starts).
NO_TORCH = ("core", "scenario", "sim", "config")
#: Packages that import no layer but ``core`` (networks and losses know no SUMO, no config).
ONLY_CORE = ("models", "objectives")
#: The most modules the package root may hold: ``__init__`` and the thin entry modules.
MOST_AT_ROOT = 12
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


def layer(module: str) -> str | None:
    """The layer package of ``module``; None for an entry module (a root module or a
    package's ``__main__``), which may import anything and which nothing imports."""
    parts = module.split(".")
    if len(parts) < 2 or parts[-1] == "__main__" or (len(parts) == 2 and parts[1] not in LAYERS):
        return None
    return parts[1]


def back_up_imports() -> list[str]:
    """Every import that runs against :data:`LAYERS` (or imports an entry module)."""
    graph, _ = _graph()
    found = []
    for name, deps in sorted(graph.items()):
        here = layer(name)
        for dep in sorted(deps):
            there = layer(dep)
            if there is None and dep != "dvs_rg":
                found.append(f"{name} imports the entry module {dep}")
            elif here is None or there is None:
                continue
            elif LAYERS.index(there) > LAYERS.index(here):
                found.append(f"{name} ({here}) imports {dep} ({there}), a layer above it")
            elif here in ONLY_CORE and there not in ("core", here):
                found.append(f"{name} ({here}) imports {dep} ({there}): {here} imports only core")
    return found


def test_every_layer_imports_only_the_layers_below_it():
    assert back_up_imports() == []


def test_the_architecture_test_finds_a_planted_back_up_import(monkeypatch):
    """The check can fail: a config module that imports the training layer is reported."""
    arch = sys.modules[__name__]

    real = arch._graph

    def planted():
        graph, private = real()
        graph = {k: set(v) for k, v in graph.items()}
        graph["dvs_rg.config.seeds"].add("dvs_rg.training.logger")
        graph["dvs_rg.models.graph"].add("dvs_rg.config.seeds")
        graph["dvs_rg.core.files"].add("dvs_rg.evaluate")
        return graph, private

    monkeypatch.setattr(arch, "_graph", planted)
    found = arch.back_up_imports()
    assert any("dvs_rg.config.seeds (config) imports dvs_rg.training.logger" in f for f in found)
    assert any("models imports only core" in f for f in found)
    assert any("imports the entry module dvs_rg.evaluate" in f for f in found)


def test_the_lowest_layers_load_no_torch():
    for name, path in _modules().items():
        if layer(name) in NO_TORCH:
            tree = ast.parse(path.read_text())
            roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
            roots |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
            assert not roots & {"torch", "torchrl", "tensordict"}, f"{name} imports {roots & {'torch', 'torchrl'}}"


def test_every_module_lives_in_a_layer_and_the_root_holds_only_entry_modules():
    root = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(root) <= MOST_AT_ROOT, f"{len(root)} modules at dvs_rg/'s root: {root}"
    packages = sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())
    assert packages == sorted(LAYERS), f"packages {packages} are not the declared layers {LAYERS}"
    for path in PACKAGE.glob("*.py"):
        if path.name == "__init__.py":
            continue
        tree = ast.parse(path.read_text())
        runs = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "attr", "") == "run_module"]
        assert len(runs) == 1 and len(path.read_text().splitlines()) <= 8, f"{path.name} is not a thin entry module"
        target = runs[0].args[0].value
        assert layer(target) is not None and target in _modules(), f"{path.name} runs {target}, not a layer module"


def test_the_architecture_page_draws_the_declared_order():
    """docs/ARCHITECTURE.md's layer table lists the packages of :data:`LAYERS`, lowest first."""
    text = (ROOT / "docs/ARCHITECTURE.md").read_text()
    table = text.split("## The layers", 1)[1].split("\n\n", 2)[1]
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    drawn = [row.split("`")[1].rstrip("/") for row in rows]
    assert drawn == list(LAYERS), f"docs/ARCHITECTURE.md draws {drawn}, the test declares {LAYERS}"


def test_modules_stay_short():
    long = {}
    for name, path in _modules().items():
        lines = len(path.read_text().splitlines())
        if lines > STILL_LONG.get(name, MOST_LINES):
            long[name] = lines
    assert not long, f"modules over {MOST_LINES} lines (or longer than they were): {long}"
    for name in STILL_LONG:  # a module split below the limit leaves the list
        assert len(_modules()[name].read_text().splitlines()) > MOST_LINES, f"{name} is short now: drop it from STILL_LONG"
