"""Nothing in app/ uses a private name (``_something``) of another library: such a name
may change or vanish in any release without notice, and the lock would not warn us.

Read from the source (ast): ``from x._y import …``, ``import x._y``, ``from x import
_y``, and ``m._y`` or ``getattr(m, "_y")`` where ``m`` is a name bound by importing
another library (a module or anything taken from it). Dunder names (``__version__``) are
public by convention and allowed; camcal's own private names are its own business.

One exception, by name: lxml's element type is ``etree._Element``. lxml documents it as
the class of every element (its API reference, and the type stubs, name it so) and offers
no public alias, so annotating a parsed element means naming it."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "app"


# (module alias, attribute): documented public API that happens to start with "_".
ALLOWED = {("etree", "_Element")}


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _foreign(module: str | None, level: int) -> bool:
    return level == 0 and module is not None and module.split(".")[0] != "app"


def private_uses(source: str, filename: str = "<source>") -> Iterator[str]:
    """Each use of another library's private name in ``source``, as ``line: text``."""
    tree = ast.parse(source, filename=filename)
    foreign_names: set[str] = set()
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "app":
                    continue
                if any(_private(part) for part in alias.name.split(".")):
                    found.append((node.lineno, f"import {alias.name}"))
                foreign_names.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom) and _foreign(node.module, node.level):
            assert node.module is not None
            if any(_private(part) for part in node.module.split(".")):
                found.append((node.lineno, f"from {node.module} import …"))
            for alias in node.names:
                if _private(alias.name):
                    found.append((node.lineno, f"from {node.module} import {alias.name}"))
                foreign_names.add(alias.asname or alias.name)
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and _private(node.attr)
            and isinstance(node.value, ast.Name)
            and node.value.id in foreign_names
            and (node.value.id, node.attr) not in ALLOWED
        ):
            found.append((node.lineno, f"{node.value.id}.{node.attr}"))
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in {"getattr", "hasattr", "setattr", "delattr"}
            and len(node.args) >= 2
            and isinstance(node.args[0], ast.Name)
            and node.args[0].id in foreign_names
            and isinstance(node.args[1], ast.Constant)
            and isinstance(node.args[1].value, str)
            and _private(node.args[1].value)
        ):
            found.append(
                (node.lineno, f'{node.func.id}({node.args[0].id}, "{node.args[1].value}")')
            )
    for line, text in sorted(found):
        yield f"{line}: {text}"


def test_app_uses_no_private_name_of_another_library() -> None:
    offences = [
        f"{path.relative_to(ROOT)}:{use}"
        for path in sorted(APP.rglob("*.py"))
        for use in private_uses(path.read_text(), str(path))
    ]
    assert offences == []


def test_the_check_sees_each_form() -> None:
    source = """
import pydyf
import weasyprint as wp
import sqlalchemy.orm._private
from fastapi import _hidden
from starlette._utils import thing
from sqlalchemy import Table
from app.records import _own_helper
pydyf._to_bytes(1)
wp._secret
Table._columns
getattr(pydyf, "_to_bytes", None)
pydyf.__version__
_own_helper._x
"""
    assert list(private_uses(source)) == [
        "4: import sqlalchemy.orm._private",
        "5: from fastapi import _hidden",
        "6: from starlette._utils import …",
        "9: pydyf._to_bytes",
        "10: wp._secret",
        "11: Table._columns",
        '12: getattr(pydyf, "_to_bytes")',
    ]
