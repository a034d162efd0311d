"""Stateless reductions: the numbers only, nothing stored."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Request

from app.auth.dependencies import csrf_guard, optional_principal
from app.auth.principal import Principal
from app.calculations.fiducial_schemas import FiducialReductionRequest, FiducialReductionResponse
from app.calculations.fiducial_service import reduce_request
from app.deps import read_only
from app.errors import NotAuthenticated

router = APIRouter(prefix="/api/v1/reductions", tags=["reductions"])


def reduction_access(
    request: Request,
    principal: Annotated[Principal | None, Depends(optional_principal)],
    _csrf: Annotated[None, Depends(csrf_guard)],
) -> None:
    """Any signed-in person or token; anyone at all when the lab opens the reductions."""
    if principal is None and not request.app.state.settings.open_reductions:
        raise NotAuthenticated("The reduction endpoints need an API token (or sign in).")


reduction_access.camcal_access = "viewer, or public when CAMCAL_OPEN_REDUCTIONS"  # type: ignore[attr-defined]


@router.post("/fiducial", dependencies=[Depends(reduction_access)])
@read_only
def reduce_fiducial(body: FiducialReductionRequest) -> FiducialReductionResponse:
    """Reduce fiducial-perpendicularity readings (superposition, right-angle master or
    comparator) and return ϑ, its expanded uncertainty and the verdict. Nothing is stored."""
    return reduce_request(body)
