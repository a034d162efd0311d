"""A certificate's content built from the paper's worked example, for tests of the forms
that need no database."""

from __future__ import annotations

import datetime as dt
from typing import Any

from app.calculations.fiducial_schemas import PAPER_REQUEST, FiducialReductionRequest
from app.calculations.fiducial_service import reduce_request
from app.certificates.content.document import (
    FULL_REPRODUCTION,
    METHOD_PROCEDURE,
    METHOD_TEXT,
    ONLY_THIS_ITEM,
    TRACEABILITY_STATEMENT,
    CertificateContent,
    InstrumentUsed,
    Item,
    Party,
    Person,
    Provenance,
    Recalibration,
    Supersession,
    conformity_from,
    results_from,
)
from app.reductions.angles import ARCSEC_PER_RAD

ISSUED_AT = dt.datetime(2026, 3, 14, 9, 30, tzinfo=dt.UTC)


def sample_content(
    *,
    request: dict[str, Any] | None = None,
    amendment: bool = False,
    recalibration: bool = False,
    number: str = "CAMCAL-2026-0007",
) -> CertificateContent:
    detail = reduce_request(FiducialReductionRequest.model_validate(request or PAPER_REQUEST))
    revision = 1 if amendment else 0
    full_number = f"{number}-R1" if amendment else number
    return CertificateContent(
        number=full_number,
        base_number=number,
        revision=revision,
        lab=Party(name="Aerial Camera Calibration Lab", address="1 Survey Road, Reston"),
        customer=Party(name="Mapping Co.", address="5 Photo Lane", email="ops@mapping.test"),
        item=Item(
            description="Aerial mapping camera Wild RC8",
            make="Wild",
            model="RC8",
            serial="RC8-1001",
            lens_make="Wild",
            lens_model="Aviogon",
            lens_serial="AV-77",
            calibrated_focal_length_mm=152.37,
            format_width_mm=230.0,
            format_height_mm=230.0,
            fiducial_layout="side",
            fiducial_distance_mm=226.0,
        ),
        method="superposition",
        method_text=METHOD_TEXT["superposition"],
        procedure_text=METHOD_PROCEDURE["superposition"],
        plates=["negative NEG-1", "positive POS-1"],
        received_on=dt.date(2026, 3, 2),
        calibrated_on=dt.date(2026, 3, 10),
        issued_on=ISSUED_AT.date(),
        issued_at=ISSUED_AT,
        temperature_c=20.5,
        humidity_pct=45.0,
        instruments=[
            InstrumentUsed(
                role="Microscope",
                name="Measuring microscope M1",
                manufacturer="Zeiss",
                serial="M1",
                certificate_number="CAL-M1-2026",
                calibrated_on=dt.date(2025, 12, 1),
                due_on=dt.date(2026, 12, 1),
                constant="k = 0.0454 mm per division",
            )
        ],
        results=results_from(
            detail,
            theta_rad=detail.theta_rad,
            expanded_uncertainty_rad=detail.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        ),
        conformity=conformity_from(detail, "MIL-C-1365A, ±1′", "One minute of arc."),
        recalibration=Recalibration(interval_months=24, due_on=dt.date(2028, 3, 10))
        if recalibration
        else None,
        performed_by=Person(user_id=2, name="Tess Technician", email="tess@lab.test"),
        authorized_by=Person(user_id=3, name="Rita Reviewer", email="rita@lab.test"),
        supersedes=Supersession(
            number=number,
            issued_on=dt.date(2026, 3, 12),
            pdf_sha256="0" * 64,
            reason="Customer address corrected.",
        )
        if amendment
        else None,
        verify_url=f"http://127.0.0.1:8000/verify/{full_number}",
        provenance=Provenance(
            session_reference="CS-000001",
            result_id=1,
            result_sequence=1,
            algorithm_version=detail.algorithm_version,
            inputs_sha256="a" * 64,
            software="camcal",
            software_version="0.1.0",
        ),
        statements=[ONLY_THIS_ITEM, FULL_REPRODUCTION, TRACEABILITY_STATEMENT],
    )
