from __future__ import annotations

import datetime as dt
from typing import Any

from app.schemas import PageMeta, ReadSchema


class AuditEventRead(ReadSchema):
    id: int
    at: dt.datetime
    actor_user_id: int | None
    actor_token_id: int | None
    actor_label: str
    action: str
    entity_type: str
    entity_id: str
    address: str | None
    before: dict[str, Any] | None
    after: dict[str, Any] | None


class AuditEventPage(PageMeta):
    items: list[AuditEventRead]
