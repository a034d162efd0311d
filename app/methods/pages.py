"""The method documents in the browser, for anyone signed in.

Not public: camcal's public pages are the few listed in CONVENTIONS.md (sign-in,
certificate verification, the API's description), and the method documents name the
lab's procedure and camcal's internals. A customer or an assessor who asks gets them
from the lab, or an account of their own (the viewer role).
"""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import HTMLResponse
from markupsafe import Markup

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Viewer
from app.deps import Db
from app.methods.documents import document, names
from app.routing import api_router
from app.schemas import IdentifierText
from app.web import render

router = api_router(prefix="/methods", include_in_schema=False)


@router.get("")
def method_index(request: Request, db: Db, actor: Viewer) -> HTMLResponse:
    documents = [(name, document(name).title) for name in names()]
    return render(request, "methods/index.html", {"documents": documents}, principal=actor)


@router.get("/{name}")
def method_document(request: Request, db: Db, actor: Viewer, name: IdentifierText) -> HTMLResponse:
    doc = document(name)
    return render(
        request,
        "methods/document.html",
        {
            "name": name,
            "title": doc.title,
            "body": Markup(doc.html),  # rendered from camcal's own files, escaped
            "contents": [h for h in doc.headings if h.level == 2],
        },
        principal=actor,
    )
