from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.customers.models import Customer
from app.customers.schemas import CustomerCreate, CustomerUpdate
from app.records import create_audited, get_or_404, update_audited


def create_customer(db: Session, actor: Principal, data: CustomerCreate) -> Customer:
    return create_audited(
        db,
        actor,
        Customer(**data.model_dump()),
        "customer",
        conflict=f"A customer named {data.name!r} already exists.",
    )


def get_customer(db: Session, customer_id: int) -> Customer:
    return get_or_404(db, Customer, customer_id, "customer")


def list_customers(db: Session, *, q: str | None, limit: int, offset: int) -> list[Customer]:
    query = select(Customer).order_by(Customer.name)
    if q:
        query = query.where(Customer.name.ilike(f"%{q}%"))
    return list(db.scalars(query.limit(limit).offset(offset)))


def update_customer(
    db: Session, actor: Principal, customer_id: int, data: CustomerUpdate
) -> Customer:
    customer = get_customer(db, customer_id)
    return update_audited(
        db,
        actor,
        customer,
        data.model_dump(exclude_unset=True),
        "customer",
        conflict="Another customer already has that name.",
    )
