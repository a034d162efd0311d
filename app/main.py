"""create_app(): routers, static files, error handlers and the lifespan."""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any

from anyio import to_thread
from fastapi import APIRouter, FastAPI
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel
from sqlalchemy import text

from app import __version__
from app.api_docs import router as api_docs_pages
from app.audit.api import router as audit_router
from app.auth.api import router as auth_router
from app.auth.dependencies import Public, access_of
from app.auth.pages import router as auth_pages
from app.auth.people_pages import link_router as password_link_pages
from app.auth.people_pages import router as people_pages
from app.auth.secrets import load_signing_secret
from app.body_limits import BodyLimitMiddleware
from app.calculations.api import router as reductions_router
from app.cameras.api import router as cameras_router
from app.cameras.pages import router as camera_pages
from app.certificates.api import reviews_router, verify_router
from app.certificates.api import router as certificates_router
from app.certificates.pages.certificates import router as certificate_pages
from app.certificates.pages.reviews import router as review_pages
from app.config import Settings, get_settings
from app.customers.api import router as customers_router
from app.customers.pages import router as customer_pages
from app.dashboard.pages import router as dashboard_pages
from app.db import Database
from app.deps import Db
from app.horizon.api.records import router as horizon_router
from app.horizon.api.reductions import router as horizon_reductions_router
from app.horizon.api.reviews import router as horizon_review_router
from app.horizon.pages.cameras import router as horizon_camera_pages
from app.horizon.pages.flights import router as horizon_flight_pages
from app.horizon.pages.imports import router as horizon_import_pages
from app.horizon.pages.reductions import router as horizon_reduction_pages
from app.horizon.pages.reviews import router as horizon_review_pages
from app.horizon.service.staging import Sweeper
from app.idempotency.middleware import install_idempotency
from app.instruments.api import router as instruments_router
from app.instruments.pages import router as instrument_pages
from app.laboratory.api import router as laboratory_router
from app.laboratory.pages import router as laboratory_pages
from app.methods.pages import router as method_pages
from app.openapi import install_openapi
from app.problems import install_error_handlers, unexpected_error_response
from app.recalls.api import router as recalls_router
from app.recalls.pages import router as recall_pages
from app.request_ids import RequestIdMiddleware
from app.route_facts import ACCESS_KEY
from app.routing import api_router
from app.security_headers import SecurityHeadersMiddleware
from app.sessions.api import router as sessions_router
from app.sessions.pages.sessions import router as session_pages
from app.sessions.pages.sets import router as set_pages
from app.setup.pages import router as setup_pages
from app.signing.keyfiles import KeyRing
from app.signing.pages import router as signing_key_pages
from app.specifications.api import router as specifications_router
from app.specifications.pages import router as specification_pages
from app.web import STATIC_DIR


class Health(BaseModel):
    status: str
    version: str
    database: str


health_router = api_router(tags=["health"])


@health_router.get("/health", dependencies=[Public])
def health(db: Db) -> Health:
    db.execute(text("SELECT 1"))
    return Health(status="ok", version=__version__, database=db.get_bind().dialect.name)


def _access(dependant: Dependant) -> list[str]:
    found = [a for a in (access_of(d.call) for d in dependant.dependencies) if a]
    for sub in dependant.dependencies:
        found += _access(sub)
    return found


@dataclass(frozen=True)
class AccessRule:
    method: str
    path: str
    access: str
    in_openapi: bool
    # The route's function: tests read what it calls (tests/api/test_browser_equivalents.py).
    endpoint: Callable[..., Any] | None = field(default=None, compare=False, repr=False)


def declare_access(router: APIRouter) -> list[AccessRule]:
    """Write each route's access rule into the OpenAPI document, and refuse to start with
    a route that declares none: no route can be open by accident. Returns the rules, pages
    included, for the permission table."""
    rules = []
    for route in router.routes:
        if not isinstance(route, APIRoute):
            continue
        access = _access(route.dependant)
        if not access:
            raise RuntimeError(f"route {route.path} declares no access rule")
        extra: dict[str, Any] = dict(route.openapi_extra or {})
        extra[ACCESS_KEY] = access[0]
        route.openapi_extra = extra
        path = (
            router.prefix + route.path if not route.path.startswith(router.prefix) else route.path
        )
        rules += [
            AccessRule(method, path, access[0], route.include_in_schema, route.endpoint)
            for method in sorted(route.methods or ())
        ]
    return rules


def create_app(settings: Settings | None = None, *, key_ring: KeyRing | None = None) -> FastAPI:
    """The app; ``key_ring`` is the lab's signing keys if already read (by default the
    lifespan reads ``settings.key_dir``; tests share one ring, as parsing a key is slow)."""
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        to_thread.current_default_thread_limiter().total_tokens = settings.worker_threads
        database = Database(settings.database_url)
        app.state.database = database
        app.state.signing_secret = load_signing_secret(database)
        # Read once per process (parsing an RSA key costs about a second, off the loop);
        # the ring reads the directory again when the key that should sign is missing.
        app.state.key_ring = key_ring or await to_thread.run_sync(KeyRing, settings.key_dir)
        sweeper = Sweeper(database, settings.import_sweep_s)
        sweeper.start()
        try:
            yield
        finally:
            sweeper.stop()
            database.dispose()

    app = FastAPI(
        title="camcal",
        version=__version__,
        summary="Calibration records, reductions and certificates for aerial mapping cameras.",
        lifespan=lifespan,
        # /docs and /redoc are app.api_docs's, with their scripts served by camcal itself.
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    access_rules: list[AccessRule] = []
    app.state.access_rules = access_rules
    install_idempotency(app)
    install_error_handlers(app)
    app.add_middleware(BodyLimitMiddleware, default_limit=settings.max_body_bytes)
    # Outermost last: every answer, a 500 included, gets its request id and the headers.
    app.add_middleware(RequestIdMiddleware, unexpected=unexpected_error_response)
    app.add_middleware(SecurityHeadersMiddleware, hsts=settings.secure_cookies)
    for router in (
        health_router,
        auth_router,
        audit_router,
        customers_router,
        cameras_router,
        instruments_router,
        specifications_router,
        sessions_router,
        reductions_router,
        horizon_reductions_router,
        horizon_router,
        horizon_review_router,
        reviews_router,
        certificates_router,
        verify_router,
        laboratory_router,
        recalls_router,
        auth_pages,
        people_pages,
        password_link_pages,
        dashboard_pages,
        camera_pages,
        customer_pages,
        instrument_pages,
        specification_pages,
        session_pages,
        set_pages,
        certificate_pages,
        horizon_review_pages,
        horizon_reduction_pages,
        review_pages,
        horizon_camera_pages,
        horizon_import_pages,
        horizon_flight_pages,
        api_docs_pages,
        laboratory_pages,
        setup_pages,
        signing_key_pages,
        recall_pages,
        method_pages,
    ):
        access_rules += declare_access(router)
        app.include_router(router)
    install_openapi(app)
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    return app
