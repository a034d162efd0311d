"""The laboratory's identity: its settings as stored, the environment's defaults under
them, and what issuing a certificate still needs."""

from __future__ import annotations

import hashlib
import ipaddress
import re
from dataclasses import dataclass
from typing import Protocol
from urllib.parse import urlsplit

from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.config import Settings
from app.errors import Conflict, InvalidInput
from app.laboratory.models import THE_LABORATORY, Laboratory
from app.laboratory.schemas import SETTINGS_FIELDS, LaboratoryRead, LaboratoryUpdate
from app.records import flush_or_conflict

DEFAULT_COUNTRY = "ZZ"
MAX_LOGO_BYTES = 256 * 1024
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# An SVG is a document: it may run scripts or fetch other files when rendered. Only a
# self-contained drawing is accepted (references within the file, "#id", are fine).
UNSAFE_SVG = re.compile(
    r"<script|<foreignobject|<!entity|<!doctype|\bon[a-z]+\s*=|javascript:"
    r"|(?:href|src)\s*=\s*[\"']?\s*(?!#)[^\s\"'>]"
)
LABELS = {
    "name": "Laboratory name",
    "address": "Postal address",
    "country": "Country",
    "public_base_url": "Public base URL",
    "accreditation_body": "Accreditation body",
    "accreditation_number": "Accreditation number",
    "loopback_confirmed": "Serving from this machine only",
}


def _defaults(settings: Settings) -> dict[str, str]:
    return {
        "name": settings.lab_name,
        "address": settings.lab_address,
        "country": "" if settings.lab_country == DEFAULT_COUNTRY else settings.lab_country,
        "public_base_url": settings.public_base_url.rstrip("/"),
        "accreditation_body": settings.lab_accreditation_body,
        "accreditation_number": settings.lab_accreditation_number,
    }


def stored_laboratory(db: Session) -> Laboratory | None:
    return db.get(Laboratory, THE_LABORATORY)


def effective_laboratory(db: Session, settings: Settings) -> LaboratoryRead:
    row = stored_laboratory(db)
    defaults = _defaults(settings)
    values: dict[str, str] = {}
    sources: dict[str, str] = {}
    for name in SETTINGS_FIELDS:
        own = getattr(row, name) if row is not None else None
        if own:
            values[name], sources[name] = own, "laboratory"
        elif defaults[name]:
            values[name], sources[name] = defaults[name], "environment"
        else:
            values[name], sources[name] = "", "unset"
    lab = LaboratoryRead(
        **values,
        loopback_confirmed=bool(row and row.loopback_confirmed),
        has_logo=bool(row and row.logo_sha256),
        sources=sources,
        missing_for_issuing=[],
        updated_at=row.updated_at if row else None,
    )
    lab.missing_for_issuing = [m.setting for m in missing_for_issuing(lab)]
    return lab


class IssuingIdentity(Protocol):
    @property
    def name(self) -> str: ...
    @property
    def address(self) -> str: ...
    @property
    def public_base_url(self) -> str: ...
    @property
    def loopback_confirmed(self) -> bool: ...


@dataclass(frozen=True)
class MissingSetting:
    setting: str
    message: str


def is_loopback_url(url: str) -> bool:
    host = (urlsplit(url).hostname or "").rstrip(".").lower()
    if host == "localhost" or host.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def missing_for_issuing(lab: IssuingIdentity) -> list[MissingSetting]:
    """What a certificate issued now would lack: it would name no laboratory, or point
    its verification to nowhere, or to a machine no customer can reach."""
    missing = [
        MissingSetting(name, f"{LABELS[name]} is not set.")
        for name in ("name", "address", "public_base_url")
        if not getattr(lab, name).strip()
    ]
    if lab.public_base_url and is_loopback_url(lab.public_base_url) and not lab.loopback_confirmed:
        missing.append(
            MissingSetting(
                "loopback_confirmed",
                f"The public base URL {lab.public_base_url} is this machine (loopback): "
                "customers cannot reach it. Set the address they can reach, or confirm that "
                "this lab serves certificates from this machine only.",
            )
        )
    return missing


class LaboratoryIncomplete(Conflict):
    slug = "laboratory-incomplete"
    title = "The laboratory's settings are incomplete"


def require_ready_for_issuing(lab: IssuingIdentity) -> None:
    """Refuses (409, naming the settings) to issue while the laboratory is incomplete."""
    missing = missing_for_issuing(lab)
    if missing:
        raise LaboratoryIncomplete(
            "No certificate can be issued until the laboratory's settings are complete: "
            + " ".join(m.message for m in missing)
            + " An admin sets them on the Laboratory page (/laboratory).",
            extensions={"missing": [m.setting for m in missing]},
        )


def _stored_values(row: Laboratory) -> dict[str, object]:
    return {
        **{name: getattr(row, name) for name in SETTINGS_FIELDS},
        "loopback_confirmed": row.loopback_confirmed,
        "logo_sha256": row.logo_sha256,
        "logo_media_type": row.logo_media_type,
    }


def _the_row(db: Session) -> tuple[Laboratory, dict[str, object] | None]:
    row = db.get(Laboratory, THE_LABORATORY, with_for_update=True)
    if row is None:
        row = Laboratory(id=THE_LABORATORY, loopback_confirmed=False)
        db.add(row)
        return row, None
    return row, _stored_values(row)


def _audit(
    db: Session, actor: Principal, row: Laboratory, before: dict[str, object] | None
) -> None:
    flush_or_conflict(db, "Someone else saved the laboratory's settings at the same moment.")
    after = _stored_values(row)
    if before is None:
        record_event(db, actor, "create", "laboratory", row.id, after=after)
        return
    diff = {k: v for k, v in after.items() if before.get(k) != v}
    if diff:
        record_event(
            db,
            actor,
            "update",
            "laboratory",
            row.id,
            before={k: before.get(k) for k in diff},
            after=diff,
        )


def update_laboratory(db: Session, actor: Principal, data: LaboratoryUpdate) -> Laboratory:
    """Replace the stored settings; a blank one falls back to the environment's default.
    The logo is kept (it is set and removed on its own)."""
    row, before = _the_row(db)
    for name in SETTINGS_FIELDS:
        value = getattr(data, name)
        setattr(row, name, value.strip() if value and value.strip() else None)
    row.loopback_confirmed = data.loopback_confirmed
    _audit(db, actor, row, before)
    return row


def logo_media_type(data: bytes) -> str:
    """The logo's media type, from its content (never from the name or the client's
    word): a PNG, or an SVG without scripts or external references."""
    if len(data) > MAX_LOGO_BYTES:
        raise InvalidInput.on(
            "logo", "max_size", f"is {len(data)} bytes; at most {MAX_LOGO_BYTES} are accepted"
        )
    if data.startswith(PNG_SIGNATURE):
        return "image/png"
    text = data.decode("utf-8", errors="replace").lower()
    if re.search(r"<svg[\s>]", text):
        unsafe = UNSAFE_SVG.search(text)
        if unsafe:
            raise InvalidInput.on(
                "logo",
                "unsafe_svg",
                f"the SVG contains {unsafe[0]!r}: scripts, event handlers, entities and "
                "references to other files are not accepted",
            )
        return "image/svg+xml"
    raise InvalidInput.on("logo", "image_type", "must be a PNG or SVG image")


def set_logo(db: Session, actor: Principal, data: bytes | None) -> Laboratory:
    """Set the logo printed on certificates, or remove it with ``None``."""
    media_type = logo_media_type(data) if data is not None else None
    row, before = _the_row(db)
    row.logo = data
    row.logo_media_type = media_type
    row.logo_sha256 = hashlib.sha256(data).hexdigest() if data is not None else None
    _audit(db, actor, row, before)
    return row


def logo_of(db: Session) -> tuple[bytes, str] | None:
    row = stored_laboratory(db)
    if row is None or row.logo is None or row.logo_media_type is None:
        return None
    return bytes(row.logo), row.logo_media_type
