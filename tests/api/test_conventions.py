"""CONVENTIONS.md's permission table is the app's, row for row: every API operation and
every browser page, with the role it needs."""

from __future__ import annotations

from pathlib import Path

from app.main import create_app

CONVENTIONS = Path(__file__).resolve().parents[2] / "CONVENTIONS.md"
START, END = "<!-- permission-table:start -->", "<!-- permission-table:end -->"


def permission_table() -> str:
    rules = sorted(create_app().state.access_rules, key=lambda r: (r.path, r.method))
    lines = ["| method | path | who | kind |", "|---|---|---|---|"]
    lines += [
        f"| {r.method} | `{r.path}` | {r.access} | {'API' if r.in_openapi else 'page'} |"
        for r in rules
    ]
    return "\n".join(lines)


def documented() -> str:
    return CONVENTIONS.read_text().split(START)[1].split(END)[0].strip()


def test_permission_table_matches_the_app() -> None:
    table = permission_table()
    assert documented() == table, "update CONVENTIONS.md's permission table to:\n" + table


if __name__ == "__main__":
    text = CONVENTIONS.read_text()
    head, rest = text.split(START)
    CONVENTIONS.write_text(
        head + START + "\n" + permission_table() + "\n" + END + rest.split(END)[1]
    )
    print("CONVENTIONS.md's permission table rewritten from the app")
