from __future__ import annotations

from fastapi import status

from app.auth.dependencies import Technician, Viewer
from app.customers import service
from app.customers.schemas import CustomerCreate, CustomerPage, CustomerRead, CustomerUpdate
from app.deps import Db
from app.pagination import Limit, Offset, PathId, SearchText
from app.routing import api_router

router = api_router(prefix="/api/v1/customers", tags=["customers"])


@router.post("", status_code=status.HTTP_201_CREATED)
def create_customer(data: CustomerCreate, db: Db, actor: Technician) -> CustomerRead:
    return CustomerRead.model_validate(service.create_customer(db, actor, data))


@router.get("")
def list_customers(
    db: Db, _: Viewer, q: SearchText | None = None, limit: Limit = 50, offset: Offset = 0
) -> CustomerPage:
    rows = service.list_customers(db, q=q, limit=limit + 1, offset=offset)
    return CustomerPage.of(rows, limit, offset, CustomerRead.model_validate)


@router.get("/{customer_id}")
def get_customer(customer_id: PathId, db: Db, _: Viewer) -> CustomerRead:
    return CustomerRead.model_validate(service.get_customer(db, customer_id))


@router.patch("/{customer_id}")
def update_customer(
    customer_id: PathId, data: CustomerUpdate, db: Db, actor: Technician
) -> CustomerRead:
    return CustomerRead.model_validate(service.update_customer(db, actor, customer_id, data))
