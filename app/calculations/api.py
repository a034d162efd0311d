"""Stateless reductions: the numbers only, nothing stored."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request
from starlette.concurrency import run_in_threadpool

from app.auth.dependencies import authenticate_on_loop, csrf_guard
from app.calculations.fiducial_schemas import FiducialReductionRequest, FiducialReductionResponse
from app.calculations.fiducial_service import reduce_request
from app.deps import read_only
from app.errors import NotAuthenticated
from app.routing import api_router

router = api_router(prefix="/api/v1/reductions", tags=["reductions"])


# A request of up to this many sets is reduced on the event loop: it takes about 0.2 ms,
# less than the hop to a worker thread costs. Larger ones go to a thread.
INLINE_SETS = 16


async def reduction_access(request: Request, _csrf: Annotated[None, Depends(csrf_guard)]) -> None:
    """Any signed-in person or token; anyone at all when the lab opens the reductions.

    It authenticates on the event loop: these routes write nothing and need no
    transaction, so a small request is answered without a hop to a worker thread.
    """
    principal = await authenticate_on_loop(request)
    if principal is None and not request.app.state.settings.open_reductions:
        raise NotAuthenticated("The reduction endpoints need an API token (or sign in).")


reduction_access.camcal_access = "viewer, or public when CAMCAL_OPEN_REDUCTIONS"  # type: ignore[attr-defined]


# ``read_only``: a calculation writes nothing, so an Idempotency-Key is not kept here; a
# retry is computed again (tests/api/test_idempotency.py).
@router.post("/fiducial", dependencies=[Depends(reduction_access)])
@read_only
async def reduce_fiducial(body: FiducialReductionRequest) -> FiducialReductionResponse:
    """Reduce fiducial-perpendicularity readings (superposition, right-angle master or
    comparator) and return ϑ, its expanded uncertainty and the verdict. Nothing is stored."""
    if len(body.sets) > INLINE_SETS:
        return await run_in_threadpool(reduce_request, body)
    return reduce_request(body)
