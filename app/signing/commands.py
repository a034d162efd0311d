"""``camcal keys``: create, import, list, retire and export the lab's signing keys.

Done from the command line, by whoever runs camcal's account on the server (the key
directory is theirs): each operation is audited with the actor "command line", as
``create-user`` is. The key directory is ``CAMCAL_KEY_DIR``; a running service picks up
a new key at its next signature, without a restart.

The modules that do the work (the database, every model, cryptography) are imported
inside each command, as cli.py does: ``camcal`` imports this module on every start, and
``camcal reduce`` should not pay for them.
"""

from __future__ import annotations

import argparse
import datetime as dt
import getpass
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from app.config import get_settings
from app.errors import InvalidInput

if TYPE_CHECKING:
    from app.db import Database
    from app.signing.models import SigningKey


def _database(args: argparse.Namespace) -> Database:
    # At run time (see the module's docstring). The users' and tokens' tables, which an
    # audit event's foreign keys name, must be known before anything is flushed.
    import app.auth.models  # noqa: F401
    from app.db import Database

    return Database(args.database_url or get_settings().database_url)


def _describe(key: SigningKey, path: Path) -> str:
    return (
        f"Signing key {key.id} ({key.name}), {key.subject}, valid {key.not_before:%Y-%m-%d} "
        f"to {key.not_after:%Y-%m-%d}.\nPrivate key: {path} (readable by this user alone).\n"
        f"SHA-256 of the certificate: {key.certificate_sha256}"
    )


def _register(args: argparse.Namespace, make: str) -> int:
    """Run ``create`` or ``import`` in one transaction; the key file written is removed
    again if the transaction does not commit (``app.signing.service``), so no file
    outlives a failed command."""
    from app.laboratory.service import effective_laboratory
    from app.signing.service import (  # at run time: see the docstring
        DAYS_PER_YEAR,
        create_key,
        import_key,
    )

    settings = get_settings()
    database = _database(args)
    try:
        with database.transaction() as db:
            if make == "create":
                # The laboratory as it is set (its page, else the environment), since the
                # key's certificate names the organisation that signs.
                lab = effective_laboratory(db, settings)
                key, path = create_key(
                    db,
                    None,
                    name=args.name,
                    organisation=lab.name or "camcal",
                    country=lab.country or settings.lab_country,
                    key_dir=settings.key_dir,
                    valid_days=round(args.valid_years * DAYS_PER_YEAR),
                )
            else:
                key, path = import_key(
                    db,
                    None,
                    data=_read_file(args.file),
                    passphrase=_read_passphrase(args.file),
                    key_dir=settings.key_dir,
                    name=args.name,
                )
            text = _describe(key, path)
    finally:
        database.dispose()
    print(text)
    return 0


def _read_file(file: str) -> bytes:
    try:
        return Path(file).read_bytes()
    except OSError as exc:
        raise InvalidInput.on(
            "file", "readable", f"{file} cannot be read ({exc.strerror})."
        ) from exc


def _read_passphrase(file: str) -> str:
    if sys.stdin.isatty():
        return getpass.getpass(f"Passphrase of {file}: ")
    return sys.stdin.readline().rstrip("\n")


def cmd_keys_create(args: argparse.Namespace) -> int:
    return _register(args, "create")


def cmd_keys_import(args: argparse.Namespace) -> int:
    return _register(args, "import")


def cmd_keys_list(args: argparse.Namespace) -> int:
    # At run time: see the module's docstring.
    from app.signing.keyfiles import KeyRing
    from app.signing.queries import list_keys, signing_key_at, state_text

    ring = KeyRing(get_settings().key_dir)
    now = dt.datetime.now(dt.UTC)
    database = _database(args)
    try:
        with database.transaction(write=False) as db:
            keys = list_keys(db)
            signing = signing_key_at(db, now)
            lines = []
            for key in keys:
                loaded = ring.key_for(key.public_key_sha256)
                file = (
                    str(loaded.path)
                    if loaded
                    else f"none: {ring.why_missing(key.public_key_sha256)}"
                )
                mark = "*" if signing is not None and key.id == signing.id else " "
                lines.append(
                    f"{mark} {key.id:>3}  {key.name}  ({key.origin}; {state_text(key, now)})\n"
                    f"       {key.subject}; valid {key.not_before:%Y-%m-%d} to "
                    f"{key.not_after:%Y-%m-%d}\n"
                    f"       key file {file}\n"
                    f"       SHA-256 of the certificate {key.certificate_sha256}"
                )
    finally:
        database.dispose()
    if not keys:
        print("No signing keys. Make one with `camcal keys create --name NAME`.")
    else:
        print("\n".join(lines))
        print("(* signs now)" if signing else "No key is current: nothing can be signed.")
    snapshot = ring.snapshot
    if snapshot.problem:
        print(f"warning: {snapshot.problem}", file=sys.stderr)
    for refused in snapshot.refused:
        print(f"warning: refused {refused.reason}", file=sys.stderr)
    return 0


def cmd_keys_retire(args: argparse.Namespace) -> int:
    # At run time: see the module's docstring.
    from app.signing.keyfiles import key_file_name
    from app.signing.service import retire_key

    database = _database(args)
    try:
        with database.transaction() as db:
            key = retire_key(db, None, args.id, args.reason or "")
            text = (
                f"Signing key {key.id} ({key.name}) is retired: it signs nothing more, and "
                "what it signed still verifies. Its key file "
                f"{get_settings().key_dir / key_file_name(key.public_key_sha256)} may now be "
                "deleted."
            )
    finally:
        database.dispose()
    print(text)
    return 0


def cmd_keys_export(args: argparse.Namespace) -> int:
    from app.signing.queries import get_key  # at run time: see the module's docstring

    database = _database(args)
    try:
        with database.transaction(write=False) as db:
            key = get_key(db, args.id)
            pem = key.certificate_pem + key.chain_pem
    finally:
        database.dispose()
    sys.stdout.write(pem)
    return 0


def add_key_commands(keys: argparse.ArgumentParser) -> None:
    """The ``keys`` sub-commands, under the parser ``camcal keys`` that cli.py made."""
    sub = keys.add_subparsers(dest="keys_command", required=True)

    create = sub.add_parser("create", help="make a key pair and a self-signed certificate")
    create.add_argument("--name", required=True, help="the certificate's common name")
    create.add_argument("--valid-years", dest="valid_years", type=float, default=5.0)
    create.set_defaults(func=cmd_keys_create)

    imported = sub.add_parser(
        "import", help="take a key and certificate chain from PKCS#12 (passphrase from stdin)"
    )
    imported.add_argument("file", help="the .p12 or .pfx file")
    imported.add_argument("--name", help="defaults to the certificate's common name")
    imported.set_defaults(func=cmd_keys_import)

    listing = sub.add_parser("list", help="every key, its state and its key file")
    listing.set_defaults(func=cmd_keys_list)

    retire = sub.add_parser("retire", help="take a key out of service for good")
    retire.add_argument("id", type=int)
    retire.add_argument("--reason", help="why, for the record")
    retire.set_defaults(func=cmd_keys_retire)

    export = sub.add_parser("export", help="print a key's certificate (and chain) as PEM")
    export.add_argument("id", type=int)
    export.set_defaults(func=cmd_keys_export)
