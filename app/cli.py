"""The ``camcal`` command: serve, migrate, users and tokens, offline reductions, validation.

Each command imports what it needs inside its own function, on purpose: a command starts
a new interpreter, and ``camcal migrate`` or ``camcal create-user`` should not pay for the
web stack, the PDF renderer and the signing libraries that ``camcal serve`` loads.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from sqlalchemy import make_url

from app.backup import BackupError
from app.config import get_settings, proxy_list
from app.errors import DomainError, field_path
from app.signing.commands import add_key_commands

# How long a server worker process may take to answer its supervisor (see cmd_serve).
WORKER_STARTUP_S = 60


def _database_url(args: argparse.Namespace) -> str:
    url: str = args.database_url or get_settings().database_url
    return url


def cmd_migrate(args: argparse.Namespace) -> int:
    from app.migrate import downgrade, upgrade

    url = _database_url(args)
    # The prestart of a deployment logs this line: never with the database password.
    shown = make_url(url).render_as_string(hide_password=True)
    if args.downgrade:
        downgrade(url, args.downgrade)
        print(f"Downgraded {shown} to {args.downgrade}.")
    else:
        upgrade(url)
        print(f"Migrated {shown} to the latest schema.")
    return 0


def _setup_token(url: str) -> str | None:
    """A fresh one-time setup link's token while no user exists, else None."""
    from app.db import Database
    from app.setup.service import issue_setup_token

    database = Database(url)
    try:
        with database.transaction() as db:
            return issue_setup_token(db)
    finally:
        database.dispose()


def first_start_message(host: str, port: int, token: str) -> str:
    shown = f"[{host}]" if ":" in host else host
    if host in ("0.0.0.0", "::"):
        shown = "127.0.0.1"
    return (
        "camcal has no users yet. Open this one-time link (valid for an hour, once) in a "
        "browser to create the first admin and set up the laboratory:\n"
        f"    http://{shown}:{port}/setup/{token}\n"
        "Or make the admin in another terminal with\n"
        "    camcal create-user you@example.org --role admin --name 'Your Name'\n"
        "(it reads the password from standard input), then sign in at "
        f"http://{shown}:{port}/login"
    )


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app.migrate import upgrade

    url = _database_url(args)
    upgrade(url)
    token = _setup_token(url)
    if token is not None:
        print(first_start_message(args.host, args.port, token), flush=True)
    trusted_proxies = args.forwarded_allow_ips
    if trusted_proxies is None:
        trusted_proxies = get_settings().trusted_proxies
    uvicorn.run(
        "app.main:create_app",
        factory=True,
        host=args.host,
        port=args.port,
        workers=args.workers,
        log_level="info",
        # With no trusted proxy, uvicorn reads no forwarded header at all.
        proxy_headers=bool(trusted_proxies),
        forwarded_allow_ips=trusted_proxies or None,
        # A new worker process imports this command's module before it can answer the
        # supervisor's ping; on a busy two-core host that took longer than uvicorn's 5 s,
        # and every worker was killed as dead and restarted, for ever.
        timeout_worker_healthcheck=WORKER_STARTUP_S,
    )
    return 0


def _read_password(prompt: str) -> str:
    if sys.stdin.isatty():
        import getpass

        first = getpass.getpass(prompt)
        if getpass.getpass("Again: ") != first:
            raise SystemExit("The two passwords differ.")
        return first
    return sys.stdin.readline().rstrip("\n")


def _with_db(args: argparse.Namespace) -> Any:
    from app.db import Database

    return Database(_database_url(args))


def cmd_create_user(args: argparse.Namespace) -> int:
    from pydantic import SecretStr

    from app.auth.roles import Role
    from app.auth.schemas import UserCreate
    from app.auth.service import create_user

    password = _read_password("Password (at least 12 characters): ")
    data = UserCreate(
        email=args.email,
        name=args.name or args.email.split("@")[0],
        role=Role(args.role),
        password=SecretStr(password),
    )
    database = _with_db(args)
    with database.transaction() as db:
        user = create_user(db, None, data)
        print(f"Created {user.email} ({user.role}), id {user.id}.")
    database.dispose()
    return 0


def cmd_set_password(args: argparse.Namespace) -> int:
    from app.auth.service import set_password

    password = _read_password("New password (at least 12 characters): ")
    database = _with_db(args)
    with database.transaction() as db:
        user = set_password(db, args.email, password)
        print(f"Password of {user.email} changed; their browser sessions were ended.")
    database.dispose()
    return 0


def cmd_create_token(args: argparse.Namespace) -> int:
    from app.auth.roles import Role
    from app.auth.service import create_token_for

    database = _with_db(args)
    with database.transaction() as db:
        token, raw = create_token_for(
            db, args.email, args.name, Role(args.role) if args.role else None
        )
        print(raw)
        print(f"(token {token.id}, role {token.role}: shown once, keep it safe)", file=sys.stderr)
    database.dispose()
    return 0


def _csv_request(path: Path, args: argparse.Namespace) -> dict[str, Any]:
    sets: list[dict[str, Any]] = []
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            readings: dict[str, Any] = {}
            for mark in ("N", "W", "S", "E"):
                near, far = row.get(f"{mark}_near"), row.get(f"{mark}_far")
                if near and far:
                    readings[mark] = {"near": float(near), "far": float(far)}
                else:
                    readings[mark] = float(row[mark])
            sets.append(
                {
                    "orientation": row["orientation"],
                    "unit": row.get("unit") or "div",
                    "readings": readings,
                }
            )
    body: dict[str, Any] = {"method": args.method, "sets": sets}
    for key in (
        "s_mm",
        "s_ac_mm",
        "s_bd_mm",
        "division_mm",
        "reading_u_div",
        "tolerance_arcsec",
        "decision_rule",
    ):
        value = getattr(args, key)
        if value is not None:
            body[key] = value
    return body


def cmd_reduce(args: argparse.Namespace) -> int:
    from app.calculations.fiducial_schemas import FiducialReductionRequest
    from app.calculations.fiducial_service import reduce_request

    path = Path(args.file)
    try:
        if path.suffix.lower() == ".json":
            body = json.loads(path.read_text())
        else:
            body = _csv_request(path, args)
        response = reduce_request(FiducialReductionRequest.model_validate(body))
    except ValidationError as exc:
        for error in exc.errors():
            print(f"error: {field_path(error['loc'])}: {error['msg']}", file=sys.stderr)
        return 2
    except DomainError as exc:
        for field_error in exc.errors or ():
            print(f"error: {field_error.field}: {field_error.message}", file=sys.stderr)
        if not exc.errors:
            print(f"error: {exc.detail}", file=sys.stderr)
        return 2
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: cannot read {path}: {exc}", file=sys.stderr)
        return 2
    if args.format == "json":
        print(response.model_dump_json(indent=2))
        return 0
    print(f"{'set':<8}{'orientation':<13}{'role':<11}{'ϑ (″)':>9}{'U (″)':>9}{'ε (′)':>9}")
    for s in sorted([*response.controls, *response.sets], key=lambda s: s.index):
        offset = "" if s.rotation_offset_arcmin is None else f"{s.rotation_offset_arcmin:.1f}"
        role = "control" if s.is_control else "measuring"
        print(
            f"{s.label:<8}{s.orientation.value:<13}{role:<11}{s.theta_arcsec:>9.1f}"
            f"{s.expanded_uncertainty_arcsec:>9.1f}{offset:>9}"
        )
    print()
    print(f"ϑ = {response.theta_arcsec:+.1f}″  ({response.theta_rad * 1e6:+.1f} µrad)")
    print(f"first quadrant N–O–W = {response.first_quadrant_dms}")
    print(f"U = {response.expanded_uncertainty_arcsec:.1f}″ (k = {response.coverage_factor:g})")
    print(
        f"verdict: {response.verdict.value} against ±{response.tolerance_arcsec:g}″ "
        f"({response.decision_rule.value} acceptance)"
    )
    for warning in response.warnings:
        print(f"warning [{warning.code}]: {warning.message}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from app.validation.report import format_report, run_validation

    report = run_validation()
    text = format_report(report)
    if args.output:
        Path(args.output).write_text(text)
        print(f"Validation report written to {args.output}.")
    else:
        print(text)
    return 0 if report.passed else 1


def cmd_backup(args: argparse.Namespace) -> int:
    from app.backup import backup

    backup(_database_url(args), Path(args.destination))
    print(f"Backed up to {args.destination}.")
    return 0


def cmd_restore(args: argparse.Namespace) -> int:
    from app.backup import restore

    if not args.yes:
        print(
            "restore replaces the database's content: stop camcal, then add --yes.", file=sys.stderr
        )
        return 2
    restore(_database_url(args), Path(args.source))
    print(f"Restored from {args.source}.")
    return 0


def _trusted_proxies(value: str) -> str:
    try:
        return proxy_list(value)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="camcal", description=__doc__)
    parser.add_argument("--database-url", help="overrides CAMCAL_DATABASE_URL")
    sub = parser.add_subparsers(dest="command", required=True)

    serve = sub.add_parser("serve", help="migrate, then serve the web app and the API")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--workers", type=int, default=1)
    serve.add_argument(
        "--forwarded-allow-ips",
        type=_trusted_proxies,
        metavar="ADDRESSES",
        help="the reverse proxies (comma-separated addresses or networks) whose "
        "X-Forwarded-For and X-Forwarded-Proto are believed; default CAMCAL_TRUSTED_PROXIES, "
        "which is none",
    )
    serve.set_defaults(func=cmd_serve)

    migrate = sub.add_parser("migrate", help="bring the database schema up to date")
    migrate.add_argument("--downgrade", metavar="REVISION", help="go down to REVISION instead")
    migrate.set_defaults(func=cmd_migrate)

    user = sub.add_parser("create-user", help="add a user; the password is read from stdin")
    user.add_argument("email")
    user.add_argument(
        "--role", required=True, choices=["viewer", "technician", "reviewer", "admin"]
    )
    user.add_argument("--name")
    user.set_defaults(func=cmd_create_user)

    password = sub.add_parser("set-password", help="reset a user's password (read from stdin)")
    password.add_argument("email")
    password.set_defaults(func=cmd_set_password)

    token = sub.add_parser("create-token", help="make an API token for a user and print it")
    token.add_argument("email")
    token.add_argument("--name", required=True)
    token.add_argument("--role", choices=["viewer", "technician", "reviewer", "admin"])
    token.set_defaults(func=cmd_create_token)

    reduce = sub.add_parser("reduce", help="reduce readings from a file, offline")
    reduce_sub = reduce.add_subparsers(dest="reduction", required=True)
    fid = reduce_sub.add_parser("fiducial", help="fiducial perpendicularity from CSV or JSON")
    fid.add_argument("file", help="a JSON request body, or a CSV of reading sets")
    fid.add_argument("--format", choices=["table", "json"], default="table")
    fid.add_argument(
        "--method", default="superposition", choices=["superposition", "right_angle_master"]
    )
    fid.add_argument("--s-mm", dest="s_mm", type=float)
    fid.add_argument("--s-ac-mm", dest="s_ac_mm", type=float)
    fid.add_argument("--s-bd-mm", dest="s_bd_mm", type=float)
    fid.add_argument("--division-mm", dest="division_mm", type=float)
    fid.add_argument("--reading-u-div", dest="reading_u_div", type=float)
    fid.add_argument("--tolerance-arcsec", dest="tolerance_arcsec", type=float)
    fid.add_argument("--decision-rule", dest="decision_rule", choices=["simple", "guard_band"])
    fid.set_defaults(func=cmd_reduce)

    backup = sub.add_parser("backup", help="a consistent copy of the database, while in use")
    backup.add_argument("destination")
    backup.set_defaults(func=cmd_backup)

    restore = sub.add_parser("restore", help="replace the database's content with a backup")
    restore.add_argument("source")
    restore.add_argument("--yes", action="store_true", help="confirm the replacement")
    restore.set_defaults(func=cmd_restore)

    validate = sub.add_parser("validate", help="run the reference cases; print the report")
    validate.add_argument("--output", help="write the report to this file")
    validate.set_defaults(func=cmd_validate)

    add_key_commands(sub.add_parser("keys", help="the lab's signing keys (create, import, …)"))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except ValidationError as exc:
        for error in exc.errors():
            print(f"error: {field_path(error['loc'])}: {error['msg']}", file=sys.stderr)
        return 2
    except DomainError as exc:
        print(f"error: {exc.detail}", file=sys.stderr)
        return 2
    except (BackupError, subprocess.CalledProcessError) as exc:
        detail = getattr(exc, "stderr", None) or str(exc)
        print(f"error: {detail}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":
    raise SystemExit(main())
