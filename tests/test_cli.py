"""The camcal command, run as a user runs it: a real process on a real SQLite file."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from app.calculations.fiducial_schemas import PAPER_REQUEST

CAMCAL = [sys.executable, "-m", "app.cli"]
# Each run is a new interpreter importing camcal (seconds of CPU): left out of test-quick.
pytestmark = pytest.mark.slow


def _run(args: list[str], db: Path, stdin: str = "") -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "CAMCAL_DATABASE_URL": f"sqlite:///{db}"}
    return subprocess.run(
        [*CAMCAL, *args], input=stdin, capture_output=True, text=True, env=env, timeout=120
    )


def test_users_and_tokens_from_the_command_line(tmp_path: Path) -> None:
    db = tmp_path / "cli.db"
    assert _run(["migrate"], db).returncode == 0
    short = _run(["create-user", "a@lab.local", "--role", "admin"], db, "short\n")
    assert short.returncode == 2 and "12 characters" in short.stderr
    made = _run(
        ["create-user", "a@lab.local", "--role", "admin", "--name", "A. Admin"],
        db,
        "a long enough password\n",
    )
    assert made.returncode == 0, made.stderr
    again = _run(["create-user", "a@lab.local", "--role", "admin"], db, "a long enough password\n")
    assert again.returncode == 2 and "already exists" in again.stderr
    token = _run(["create-token", "a@lab.local", "--name", "LIMS"], db)
    assert token.returncode == 0 and token.stdout.startswith("ccl_")
    assert "shown once" in token.stderr
    with sqlite3.connect(db) as connection:
        actors = dict(
            connection.execute(
                "SELECT action, actor_label FROM audit_event"
                " WHERE action IN ('create', 'token_created')"
            ).fetchall()
        )
    assert actors == {"create": "command line", "token_created": "command line"}


def test_reduce_a_json_request_and_a_csv_of_sets(tmp_path: Path) -> None:
    request = tmp_path / "paper.json"
    request.write_text(json.dumps(PAPER_REQUEST))
    table = _run(["reduce", "fiducial", str(request)], tmp_path / "unused.db")
    assert table.returncode == 0, table.stderr
    assert "ϑ = +6.2″" in table.stdout
    assert "89° 59′ 53.8″" in table.stdout
    assert "verdict: pass" in table.stdout

    sets = tmp_path / "sets.csv"
    sets.write_text(
        "orientation,unit,N,W,S,E\nN,div,15.15,14.35,7.10,7.85\nW,div,14.40,10.35,6.05,10.40\n"
    )
    csv_run = _run(
        [
            "reduce",
            "fiducial",
            str(sets),
            "--s-mm",
            "226",
            "--division-mm",
            "0.0454",
            "--format",
            "json",
        ],
        tmp_path / "unused.db",
    )
    assert csv_run.returncode == 0, csv_run.stderr
    assert round(json.loads(csv_run.stdout)["theta_arcsec"], 1) == 6.2

    broken = _run(["reduce", "fiducial", str(sets)], tmp_path / "unused.db")
    assert broken.returncode == 2
    assert "division_mm" in broken.stderr and "s_mm" in broken.stderr


def test_validate_prints_a_passing_report(tmp_path: Path) -> None:
    out = tmp_path / "validation.txt"
    run = _run(["validate", "--output", str(out)], tmp_path / "unused.db")
    assert run.returncode == 0, run.stdout + run.stderr
    report = out.read_text()
    assert "0.1.0" in report
    assert "FAIL" not in report.replace("PASS/FAIL", "")
