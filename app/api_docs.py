"""The API's own documentation pages, /docs (Swagger UI) and /redoc (ReDoc), served with
no network: their scripts and styles are vendored under static/vendor/, and each page is
started by a static script, not an inline one, so that it runs under a
Content-Security-Policy of ``script-src 'self'``. Public, as the OpenAPI document is."""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import HTMLResponse

from app.auth.dependencies import Public
from app.routing import api_router
from app.web import render

router = api_router(include_in_schema=False)


def _openapi_url(request: Request) -> str:
    root_path: str = request.scope.get("root_path", "")
    openapi_url: str = request.app.openapi_url or "/openapi.json"
    return root_path + openapi_url


@router.get("/docs", dependencies=[Public])
async def swagger_ui(request: Request) -> HTMLResponse:
    return render(request, "api_docs/swagger.html", {"openapi_url": _openapi_url(request)})


@router.get("/redoc", dependencies=[Public])
async def redoc(request: Request) -> HTMLResponse:
    return render(request, "api_docs/redoc.html", {"openapi_url": _openapi_url(request)})
