"""What a route declares about itself, read by the edge (body limits, idempotency) and by
the OpenAPI document. Depends on nothing of camcal's, so that every layer may use it."""

from __future__ import annotations

from typing import Any

from fastapi.routing import APIRoute

# Where create_app() writes each route's access rule (app.main.declare_access).
ACCESS_KEY = "x-camcal-access"


def access_rule_of(route: APIRoute) -> str:
    return str((route.openapi_extra or {}).get(ACCESS_KEY, "public"))


def is_read_only(endpoint: Any) -> bool:
    """Set by ``app.deps.read_only``: an unsafe-method route that writes nothing."""
    return bool(getattr(endpoint, "camcal_read_only", False))


def keeps_idempotency_keys(route: object) -> bool:
    """Whether a POST to ``route`` honours ``Idempotency-Key``: a signed-in write. A public
    or read-only POST changes nothing a retry could repeat, so the key is not read there
    (nor the body hashed for it)."""
    return (
        isinstance(route, APIRoute)
        and "POST" in (route.methods or ())
        and access_rule_of(route) != "public"
        and not is_read_only(route.endpoint)
    )
