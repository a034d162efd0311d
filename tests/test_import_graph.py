"""The shape of the code's imports: no cycle among camcal's modules (imports at module
level, read from the source), and the layers that must not know HTTP do not import it."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "app"
HTTP_AND_PAGES = ("fastapi", "starlette", "jinja2", "jinja2_fragments")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in APP.rglob("*.py")}


def _top_level_imports(path: Path, module: str) -> Iterator[str]:
    """What ``module`` imports when it is imported: statements at module level, and in
    its classes, but not inside functions (those run later, if ever)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    stack: list[ast.AST] = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                prefix = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{prefix}.{base}" if base else prefix
            yield base
            yield from (f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.ClassDef | ast.If | ast.Try | ast.With):
            # TYPE_CHECKING blocks are not run: left out.
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            stack.extend(ast.iter_child_nodes(node))


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        # A module's own packages are left out: importing a sibling through them runs
        # their __init__ first, which Python allows while they are being initialised.
        targets = {
            t
            for t in _top_level_imports(path, name)
            if t in modules and t != name and not name.startswith(t + ".")
        }
        graph[name] = targets
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph[node]):
            if state.get(target) == 1:
                return [*path[path.index(target) :], target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_import_graph_of_app_has_no_cycle() -> None:
    cycle = _cycle(_graph())
    assert cycle is None, " -> ".join(cycle or [])


def test_the_cycle_check_can_fail() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_reductions_errors_and_services_do_not_import_http() -> None:
    offenders = []
    for name, path in _modules().items():
        # A service that outgrew one file is a package: its modules are services too.
        pure = (
            name.startswith("app.reductions")
            or name == "app.errors"
            or name.endswith(".service")
            or ".service." in name
        )
        if not pure:
            continue
        for target in _top_level_imports(path, name):
            if target.split(".")[0] in HTTP_AND_PAGES:
                offenders.append(f"{name} imports {target}")
    assert offenders == []
