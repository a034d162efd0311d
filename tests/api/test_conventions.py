"""CONVENTIONS.md's permission table is the OpenAPI document's, row for row."""

from __future__ import annotations

import re
from pathlib import Path

from app.main import ACCESS_KEY
from tests.api.conftest import Lab

CONVENTIONS = Path(__file__).resolve().parents[2] / "CONVENTIONS.md"
ROW = re.compile(r"^\| (GET|POST|PATCH|PUT|DELETE) \| `([^`]+)` \| (.+) \|$")


def documented() -> set[tuple[str, str, str]]:
    text = CONVENTIONS.read_text()
    table = text.split("<!-- permission-table:start -->")[1].split("<!-- permission-table:end -->")[0]
    rows = set()
    for line in table.splitlines():
        match = ROW.match(line.strip())
        if match:
            rows.add((match.group(1), match.group(2), match.group(3)))
    return rows


def test_permission_table_matches_the_app(sqlite_lab: Lab) -> None:
    spec = sqlite_lab.client.get("/openapi.json").json()
    actual = {
        (method.upper(), path, operation[ACCESS_KEY])
        for path, methods in spec["paths"].items()
        for method, operation in methods.items()
    }
    table = "\n".join(f"| {m} | `{p}` | {a} |" for m, p, a in sorted(actual, key=lambda r: (r[1], r[0])))
    assert documented() == actual, "update CONVENTIONS.md's permission table:\n" + table
