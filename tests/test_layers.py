"""The layers of app/ and the directions they may import in (CONVENTIONS.md, "Layers"), read
from the source: the reductions know no other layer; the API's response shapes
(``app.calculations.*_schemas``) are made from the reductions' records and reach only the
HTTP shapes (``api.py``, ``schemas.py``); reads never import the HTML side; and the domains'
writes and reads import only the domains below them."""

from __future__ import annotations

import ast
import importlib
from collections.abc import Iterator, Mapping

from pydantic import BaseModel

from app.schemas import InputSchema
from tests.test_import_graph import _graph, _modules

DOMAIN_ORDER: tuple[tuple[str, ...], ...] = (
    ("auth", "audit"),
    ("laboratory", "setup", "customers", "specifications", "instruments"),
    ("signing", "cameras"),
    ("sessions",),
    ("certificates",),
    ("horizon", "recalls", "dashboard"),
)
"""The domains, lowest first (CONVENTIONS.md): a domain's writes and reads import only the
domains of earlier tiers; within a tier only auth and audit use each other (who acted, and
the trail that says so)."""

RANK = {domain: tier for tier, domains in enumerate(DOMAIN_ORDER) for domain in domains}
MUTUAL = {frozenset({"auth", "audit"})}

KNOWN_UPWARD = {
    # A camera is not edited while one of its sessions waits for review (the certificate is
    # made from the camera record the reviewer saw): the camera's write asks the sessions.
    ("app.cameras.service", "app.sessions.models"),
    ("app.cameras.service", "app.sessions.schemas"),
}
"""Imports against the domain order, each with its reason. Nothing may join them."""


def _domain(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 and parts[1] in RANK else None


def _is_html_or_http(module: str) -> bool:
    """The top layer: routes and pages (``api.py``, ``pages.py``, ``pages/``, ``*_api``,
    ``*_pages``), which may compose the reads of every domain."""
    parts = module.split(".")[2:]
    return any(p in ("api", "pages") or p.endswith(("_api", "_pages")) for p in parts)


def _is_http_shape(module: str) -> bool:
    """Where the API's shapes may be named: the routes (``api``, ``*_api``) and the
    domains' shapes on the way in and out (``schemas``, ``*_schemas``), or a module of an
    ``api/`` or ``schemas/`` sub-package."""
    parts = module.split(".")[1:]
    return any(p in ("api", "schemas") or p.endswith(("_api", "_schemas")) for p in parts)


def _is_pages(module: str) -> bool:
    parts = module.split(".")[2:]
    return any(p == "pages" or p.endswith("_pages") for p in parts)


def domain_order_offences(graph: Mapping[str, set[str]]) -> list[str]:
    offences = []
    for module, targets in graph.items():
        source = _domain(module)
        if source is None or _is_html_or_http(module):
            continue
        for target in targets:
            imported = _domain(target)
            if imported is None or imported == source:
                continue
            if frozenset({source, imported}) in MUTUAL or (module, target) in KNOWN_UPWARD:
                continue
            if RANK[imported] >= RANK[source]:
                offences.append(f"{module} imports {target}")
    return sorted(offences)


def reads_importing_pages(graph: Mapping[str, set[str]]) -> list[str]:
    return sorted(
        f"{module} imports {target}"
        for module, targets in graph.items()
        if ".queries" in module or module.endswith(".queries")
        for target in targets
        if _is_pages(target)
    )


def _imported_names(module: str, path_text: str) -> Iterator[tuple[str, str]]:
    """(module, name) of every ``from X import name`` at any depth of the module."""
    for node in ast.walk(ast.parse(path_text)):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                yield node.module, alias.name


def _response_shapes(schemas_module: str) -> set[str]:
    """The pydantic models of a ``*_schemas`` module that are not input shapes: what the
    API answers."""
    loaded = importlib.import_module(schemas_module)
    return {
        name
        for name, value in vars(loaded).items()
        if isinstance(value, type)
        and issubclass(value, BaseModel)
        and not issubclass(value, InputSchema)
        and value.__module__ == schemas_module
    }


def response_shape_offences(sources: Mapping[str, str]) -> list[str]:
    """Modules outside app.calculations and the HTTP shapes that name a response shape."""
    shapes: dict[str, set[str]] = {}
    offences = []
    for module, text in sources.items():
        if module.startswith("app.calculations") or _is_http_shape(module):
            continue
        for imported, name in _imported_names(module, text):
            if not (imported.startswith("app.calculations.") and imported.endswith("_schemas")):
                continue
            if imported not in shapes:
                shapes[imported] = _response_shapes(imported)
            if name in shapes[imported]:
                offences.append(f"{module} imports {imported}.{name}")
    return sorted(offences)


def _sources() -> dict[str, str]:
    return {name: path.read_text() for name, path in _modules().items()}


def test_only_the_http_shapes_name_the_apis_response_shapes() -> None:
    assert response_shape_offences(_sources()) == []


def test_the_response_shape_rule_can_fail() -> None:
    text = "from app.calculations.fiducial_schemas import FiducialReductionResponse, NearFar\n"
    assert response_shape_offences({"app.certificates.content": text}) == [
        "app.certificates.content imports "
        "app.calculations.fiducial_schemas.FiducialReductionResponse"
    ]
    # An input shape is what a write takes, like any XCreate; a route may name the answer.
    assert response_shape_offences({"app.sessions.api": text}) == []
    assert response_shape_offences({"app.sessions.pages.preview": text}) != []


def test_reads_never_import_the_html_side() -> None:
    assert reads_importing_pages(_graph()) == []


def test_the_reads_rule_can_fail() -> None:
    graph = {"app.sessions.queries.views": {"app.sessions.pages.forms", "app.sessions.models"}}
    assert reads_importing_pages(graph) == [
        "app.sessions.queries.views imports app.sessions.pages.forms"
    ]


def test_the_domains_import_only_the_domains_below_them() -> None:
    assert domain_order_offences(_graph()) == []


def test_the_domain_order_rule_can_fail() -> None:
    graph = {
        "app.sessions.queries.records": {"app.certificates.models", "app.cameras.models"},
        "app.signing.dcc": {"app.certificates.service"},
        "app.sessions.pages.result_view": {"app.certificates.queries.issued"},
        "app.auth.service": {"app.audit.models"},
    }
    assert domain_order_offences(graph) == [
        "app.sessions.queries.records imports app.certificates.models",
        "app.signing.dcc imports app.certificates.service",
    ]


def calculations_importing_domains(graph: Mapping[str, set[str]]) -> list[str]:
    """The stateless reductions lean on the reductions only: no domain below them (their
    routes authenticate as every route does)."""
    return sorted(
        f"{module} imports {target}"
        for module, targets in graph.items()
        if module.startswith("app.calculations.") and not _is_html_or_http(module)
        for target in targets
        if _domain(target) is not None
    )


def reductions_importing_the_app(graph: Mapping[str, set[str]]) -> list[str]:
    return sorted(
        f"{module} imports {target}"
        for module, targets in graph.items()
        if module.startswith("app.reductions")
        for target in targets
        if not target.startswith("app.reductions")
    )


def test_the_calculations_and_the_reductions_lean_on_no_domain() -> None:
    graph = _graph()
    assert calculations_importing_domains(graph) == []
    assert reductions_importing_the_app(graph) == []


def test_the_leaning_rules_can_fail() -> None:
    graph = {
        "app.calculations.fiducial_service": {"app.sessions.models", "app.errors"},
        "app.calculations.api": {"app.auth.dependencies"},
        "app.reductions.fiducial_record": {"app.errors", "app.reductions.fiducial"},
    }
    assert calculations_importing_domains(graph) == [
        "app.calculations.fiducial_service imports app.sessions.models"
    ]
    assert reductions_importing_the_app(graph) == [
        "app.reductions.fiducial_record imports app.errors"
    ]


def test_every_domain_has_its_place_in_the_order() -> None:
    packages = {
        name.split(".")[1]
        for name in _modules()
        if name.count(".") >= 2 and (name.endswith(".models") or name.endswith(".service"))
    }
    placed = set(RANK) | {"calculations", "idempotency", "validation", "methods"}
    assert packages - placed == set()
