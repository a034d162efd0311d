from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.records import create_audited, get_or_404, update_audited
from app.specifications.models import Specification
from app.specifications.schemas import SpecificationCreate, SpecificationUpdate


def create_specification(db: Session, actor: Principal, data: SpecificationCreate) -> Specification:
    return create_audited(
        db,
        actor,
        Specification(**data.model_dump()),
        "specification",
        conflict=f"A specification named {data.name!r} already exists.",
    )


def get_specification(db: Session, specification_id: int) -> Specification:
    return get_or_404(db, Specification, specification_id, "specification")


def list_specifications(
    db: Session, *, include_inactive: bool, limit: int, offset: int
) -> list[Specification]:
    query = select(Specification).order_by(Specification.name)
    if not include_inactive:
        query = query.where(Specification.active.is_(True))
    return list(db.scalars(query.limit(limit).offset(offset)))


def update_specification(
    db: Session, actor: Principal, specification_id: int, data: SpecificationUpdate
) -> Specification:
    # Results keep the tolerance and rule they were judged by, so editing a
    # specification never changes a stored verdict.
    return update_audited(
        db,
        actor,
        get_specification(db, specification_id),
        data.model_dump(exclude_unset=True),
        "specification",
        conflict="Another specification has that name.",
    )
