"""Security headers on every answer: a Content-Security-Policy with no inline script and
no third-party origin, no MIME sniffing, no referrer off the site, no caching of
signed-in pages and API answers, and HSTS when the cookies are HTTPS-only.

Pure ASGI (not BaseHTTPMiddleware): it only adds headers to the response's start
message, and never touches a body.
"""

from __future__ import annotations

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

_POLICY = (
    "default-src 'self'; script-src 'self'; {style}; img-src 'self' data:; "
    "object-src 'none'; base-uri 'self'; form-action 'self'; frame-ancestors 'none'"
)
CONTENT_SECURITY_POLICY = _POLICY.format(style="style-src 'self'")
# Swagger UI and ReDoc write their styles inline (style elements and attributes); their
# scripts stay 'self'. Only these two pages get the looser style rule.
API_DOCS_POLICY = _POLICY.format(style="style-src 'self' 'unsafe-inline'")
API_DOCS_PATHS = frozenset({"/docs", "/redoc"})
STATIC_PREFIX = "/static/"
HSTS = "max-age=31536000; includeSubDomains"


def policy_for(path: str) -> str:
    return API_DOCS_POLICY if path in API_DOCS_PATHS else CONTENT_SECURITY_POLICY


class SecurityHeadersMiddleware:
    def __init__(self, app: ASGIApp, *, hsts: bool) -> None:
        self.app = app
        self.hsts = hsts

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path: str = scope.get("path", "")

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                headers.setdefault("Content-Security-Policy", policy_for(path))
                headers.setdefault("X-Content-Type-Options", "nosniff")
                headers.setdefault("Referrer-Policy", "same-origin")
                headers.setdefault("X-Frame-Options", "DENY")
                # Static assets are the same for everyone and may be cached; a route that
                # sets its own rule (an issued certificate, immutable) keeps it.
                if not path.startswith(STATIC_PREFIX):
                    headers.setdefault("Cache-Control", "no-store")
                if self.hsts:
                    headers.setdefault("Strict-Transport-Security", HSTS)
            await send(message)

        await self.app(scope, receive, with_headers)
