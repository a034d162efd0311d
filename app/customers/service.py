from __future__ import annotations

from sqlalchemy import or_, select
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


def find_customer(db: Session, customer_id: int) -> Customer | None:
    return db.get(Customer, customer_id)


def list_customers(
    db: Session, *, q: str | None, limit: int, offset: int, active_only: bool = False
) -> list[Customer]:
    """Customers by name; ``q`` searches the name, the contact's name and e-mail."""
    query = select(Customer).order_by(Customer.name)
    if q:
        pattern = f"%{q}%"
        query = query.where(
            or_(
                Customer.name.ilike(pattern),
                Customer.contact_name.ilike(pattern),
                Customer.contact_email.ilike(pattern),
            )
        )
    if active_only:
        query = query.where(Customer.active.is_(True))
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
