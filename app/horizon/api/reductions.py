"""POST /api/v1/reductions/horizon: the stateless horizon reduction, nothing stored.

The body is taken raw: a flight of thousands of exposures is parsed, validated, reduced
and serialised in one worker-thread hop, so that none of it runs on the event loop.
Small bodies stay on the loop, where they cost less than the hop.
"""

from __future__ import annotations

from typing import Any

from fastapi import Depends, Request, Response
from starlette.concurrency import run_in_threadpool

from app.body_limits import accepts_upload
from app.calculations.api import reduction_access
from app.calculations.horizon_schemas import HorizonReductionRequest, HorizonReductionResponse
from app.calculations.horizon_service import reduce_json
from app.deps import read_only
from app.errors import InvalidInput
from app.routing import api_router

router = api_router(prefix="/api/v1/reductions", tags=["reductions"])

# About 60 exposures of two cameras: below this, a thread hop costs more than the work.
INLINE_BYTES = 16 * 1024
# A million exposures of two cameras with two points each is about 120 MB of JSON.
MAX_BODY_BYTES = 256 * 1024 * 1024


def _inlined(schema: dict[str, Any]) -> dict[str, Any]:
    """The model's JSON schema with its ``$defs`` substituted in place: the OpenAPI
    document has no ``#/$defs`` for the references to point into."""
    definitions: dict[str, Any] = schema.pop("$defs", {})

    def resolve(node: Any) -> Any:
        if isinstance(node, dict):
            reference = node.get("$ref")
            if isinstance(reference, str) and reference.startswith("#/$defs/"):
                return resolve(definitions[reference.removeprefix("#/$defs/")])
            return {key: resolve(value) for key, value in node.items()}
        if isinstance(node, list):
            return [resolve(item) for item in node]
        return node

    resolved: dict[str, Any] = resolve(schema)
    return resolved


REQUEST_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "application/json": {"schema": _inlined(HorizonReductionRequest.model_json_schema())}
        },
    }
}


async def _body(request: Request) -> bytes:
    """The body, refused as soon as it grows past the limit (not after buffering it all)."""
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY_BYTES:
            raise InvalidInput.on("body", "max_size", f"at most {MAX_BODY_BYTES} bytes")
        chunks.append(chunk)
    return b"".join(chunks)


@router.post(
    "/horizon",
    dependencies=[Depends(reduction_access)],
    response_model=HorizonReductionResponse,
    openapi_extra=REQUEST_BODY,
)
@read_only  # nothing stored: an Idempotency-Key is not kept, a retry is computed again
@accepts_upload(MAX_BODY_BYTES)
async def reduce_horizon(request: Request) -> Response:
    """Pitch, roll and the vertical of the mapping camera for one or many exposures from
    their horizon-camera film points; per camera the exact and the paper's ω*, κ*; ASP ω,
    φ where a heading or ASP κ is given. Nothing is stored."""
    body = await _body(request)
    if len(body) > INLINE_BYTES:
        content = await run_in_threadpool(reduce_json, body)
    else:
        content = reduce_json(body)
    return Response(content, media_type="application/json")
