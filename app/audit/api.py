from __future__ import annotations

from app.audit import service
from app.audit.schemas import AuditEventPage, AuditEventRead
from app.auth.dependencies import Viewer
from app.auth.roles import Role
from app.deps import Db
from app.pagination import Limit, Offset, SearchText
from app.routing import api_router

router = api_router(prefix="/api/v1/audit-events", tags=["audit"])

# Accounts, tokens and sign-in attempts (with the e-mail addresses tried) are the
# admin's business; every other record's history is open to anyone who may read it.
ADMIN_ONLY_TYPES = ("user", "api_token", "login")


@router.get("")
def list_audit_events(
    db: Db,
    actor: Viewer,
    entity_type: SearchText | None = None,
    entity_id: SearchText | None = None,
    action: SearchText | None = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> AuditEventPage:
    """The audit trail, newest first, filtered by record (entity_type and entity_id)."""
    hidden = () if actor.role == Role.ADMIN else ADMIN_ONLY_TYPES
    rows = service.list_events(
        db,
        entity_type=entity_type,
        entity_id=entity_id,
        action=action,
        hidden_types=hidden,
        limit=limit + 1,
        offset=offset,
    )
    return AuditEventPage.of(rows, limit, offset, AuditEventRead.model_validate)
