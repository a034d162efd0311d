"""A lab does all of its work in the browser: every write of the REST API has a page that
does the same for a person of the same role, through the same use case, or a stated
reason why it is for programs only (tests/api/browser_equivalents.py)."""

from __future__ import annotations

import importlib
import inspect
import types
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from app.main import AccessRule, create_app
from tests.api.browser_equivalents import EQUIVALENTS, MACHINE_ONLY

WRITES = {"POST", "PUT", "PATCH", "DELETE"}


@pytest.fixture(scope="module")
def rules() -> dict[tuple[str, str], AccessRule]:
    return {(r.method, r.path): r for r in create_app().state.access_rules}


def api_writes(rules: dict[tuple[str, str], AccessRule]) -> set[tuple[str, str]]:
    return {
        key
        for key, rule in rules.items()
        if rule.in_openapi and rule.method in WRITES and rule.path.startswith("/api/v1/")
    }


def _codes(code: types.CodeType) -> Iterator[types.CodeType]:
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _codes(const)


def _named(function: Callable[..., Any]) -> Iterator[Callable[..., Any]]:
    """The functions of app.* that ``function`` names: by their own name, or as an
    attribute of a module of app.* it names (``service.update_camera``)."""
    function = inspect.unwrap(function)
    scope = getattr(function, "__globals__", {})
    for code in _codes(function.__code__):
        for name in code.co_names:
            found = scope.get(name)
            if isinstance(found, types.ModuleType) and found.__name__.startswith("app."):
                for attribute in code.co_names:
                    candidate = getattr(found, attribute, None)
                    if isinstance(candidate, types.FunctionType):
                        yield candidate
            elif isinstance(found, types.FunctionType):
                yield found


def reaches(start: Callable[..., Any], target: Callable[..., Any]) -> bool:
    """Whether ``start`` calls ``target``, itself or through functions of app.*."""
    seen: set[Callable[..., Any]] = set()
    todo = [inspect.unwrap(start)]
    while todo:
        function = todo.pop()
        if function is target:
            return True
        if function in seen or not function.__module__.startswith("app."):
            continue
        seen.add(function)
        todo += _named(function)
    return False


def use_case(dotted: str) -> Callable[..., Any]:
    module, name = dotted.split(":")
    found = getattr(importlib.import_module(module), name)
    assert callable(found), dotted
    return found  # type: ignore[no-any-return]


def test_every_api_write_has_a_browser_equivalent_or_a_reason(
    rules: dict[tuple[str, str], AccessRule],
) -> None:
    writes = api_writes(rules)
    neither = sorted(writes - EQUIVALENTS.keys() - MACHINE_ONLY.keys())
    assert not neither, (
        "API writes with no page that does the same and no reason to be for programs "
        f"only: {neither}; add the page, then the row in tests/api/browser_equivalents.py"
    )
    assert not EQUIVALENTS.keys() & MACHINE_ONLY.keys()
    stale = sorted((EQUIVALENTS.keys() | MACHINE_ONLY.keys()) - writes)
    assert not stale, f"rows for API writes the app does not have: {stale}"
    assert all(len(reason) > 40 for reason in MACHINE_ONLY.values())


@pytest.mark.parametrize("api", sorted(EQUIVALENTS), ids=" ".join)
def test_the_page_does_it_for_the_same_role_through_the_same_use_case(
    rules: dict[tuple[str, str], AccessRule], api: tuple[str, str]
) -> None:
    equivalent = EQUIVALENTS[api]
    page = rules.get(equivalent.page)
    assert page is not None and not page.in_openapi, f"no page route {equivalent.page}"
    assert page.access == (equivalent.page_access or rules[api].access), (
        f"{equivalent.page} asks for {page.access}, the API for {rules[api].access}"
    )
    if equivalent.page_access or equivalent.page_service:
        assert len(equivalent.why) > 40, "a page that differs says why"
    service = use_case(equivalent.service)
    assert reaches(rules[api].endpoint, service), f"{api} does not call {equivalent.service}"  # type: ignore[arg-type]
    page_service = use_case(equivalent.page_service or equivalent.service)
    assert reaches(page.endpoint, page_service), (  # type: ignore[arg-type]
        f"{equivalent.page} does not call {equivalent.page_service or equivalent.service}"
    )


def test_the_walk_can_tell_a_page_that_calls_another_use_case(
    rules: dict[tuple[str, str], AccessRule],
) -> None:
    """The reachability the test above relies on says no where it should."""
    create = rules[("POST", "/cameras")].endpoint
    assert create is not None
    assert reaches(create, use_case("app.cameras.service:create_camera"))
    assert not reaches(create, use_case("app.cameras.service:update_camera"))
    assert not reaches(create, use_case("app.customers.service:create_customer"))
