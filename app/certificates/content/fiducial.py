"""What a certificate states about the fiducial marks beyond ϑ (fiducial-calibration.md):
each mark's coordinates with U and the maker's number, the distances between opposite
marks, ϑ of each pair of lines, the fiducial centre's offset from the principal point,
and a verdict per criterion. Built from the stored reduction; None for results without
the fiducial calibration (reading sets of the microscope methods, or stored before it)."""

from __future__ import annotations

from collections.abc import Mapping

from pydantic import BaseModel

from app.reductions.angles import format_arcsec
from app.reductions.fiducial_record import CriterionRecord, FiducialRecord

PAIR_TEXT = {"midside": "midside marks (N–S, W–E)", "corner": "corner marks (NW–SE, SW–NE)"}
CRITERION_TEXT = {
    "midside_theta": "ϑ of the midside marks",
    "corner_theta": "ϑ of the corner marks",
    "centre_offset_radial": "Offset of the fiducial centre from the principal point",
}
VERDICT_WORD = {
    "pass": "conforms",
    "fail": "does not conform",
    "conditional_pass": "conforms (conditional: within U of the limit)",
    "conditional_fail": "does not conform (conditional: within U of the limit)",
}


class FiducialMark(BaseModel):
    name: str
    number: int | None
    x_mm: float
    y_mm: float
    expanded_u_x_mm: float
    expanded_u_y_mm: float


class FiducialDistance(BaseModel):
    name: str
    distance_mm: float
    expanded_u_mm: float | None


class PairTheta(BaseModel):
    pair: str
    pair_text: str
    theta_arcsec: float
    theta_text: str
    expanded_uncertainty_arcsec: float


NOT_STATED = "principal point not stated: offset from the fiducial centre to (0, 0)"


class CentreOffsetLine(BaseModel):
    principal_point_mm: tuple[float, float]
    principal_point_stated: bool = False
    principal_point_u_mm: float | None = None
    principal_point_source: str | None = None
    fiducial_centre_mm: tuple[float, float] | None
    corner_centre_mm: tuple[float, float] | None
    offset_um: tuple[float, float]
    radial_um: float
    expanded_u_um: float

    @property
    def principal_point_text(self) -> str:
        """How the certificate names the point the offset is from, and where it came from;
        plainly "not stated" when the camera had none (the offset is then to (0, 0))."""
        if not self.principal_point_stated:
            return NOT_STATED
        x, y = self.principal_point_mm
        u = self.principal_point_u_mm or 0.0
        source = self.principal_point_source or "source not recorded"
        return (
            f"calibrated principal point x_p = {_mm(x)} mm, y_p = {_mm(y)} mm "
            f"(standard uncertainty {u:.4f} mm per coordinate; from {source})"
        )


def _mm(value: float) -> str:
    text = f"{value:+.4f}"
    return "0.0000" if float(text) == 0 else text.replace("-", "−")


class CriterionLine(BaseModel):
    name: str
    text: str
    value: float
    value_text: str
    expanded_uncertainty: float
    tolerance: float
    tolerance_text: str
    unit: str
    verdict: str
    verdict_text: str


class FiducialCalibration(BaseModel):
    marks: list[FiducialMark]
    distances: list[FiducialDistance]
    pairs: list[PairTheta]
    centre: CentreOffsetLine
    criteria: list[CriterionLine]
    positions: list[int]


def _criterion(c: CriterionRecord) -> CriterionLine:
    if c.unit == "arcsec":
        value_text = f"{format_arcsec(c.value, 1)} ± {c.expanded_uncertainty:.1f}″"
        tolerance_text = f"|ϑ| ≤ {c.tolerance:.1f}″"
    else:
        value_text = f"{c.value:.1f} µm ± {c.expanded_uncertainty:.1f} µm"
        tolerance_text = f"≤ {c.tolerance:.1f} µm"
    return CriterionLine(
        name=c.name,
        text=CRITERION_TEXT.get(c.name, c.name),
        value=c.value,
        value_text=value_text,
        expanded_uncertainty=c.expanded_uncertainty,
        tolerance=c.tolerance,
        tolerance_text=tolerance_text,
        unit=c.unit,
        verdict=c.verdict.value,
        verdict_text=VERDICT_WORD[c.verdict.value],
    )


def fiducial_from(
    detail: FiducialRecord, numbering: Mapping[str, str] | None
) -> FiducialCalibration | None:
    """The fiducial section, or None when the result carries no fiducial calibration."""
    if detail.criteria is None or detail.marks is None or detail.centre_offset_um is None:
        return None
    number_of = {name: int(number) for number, name in (numbering or {}).items()}
    expanded = detail.distances_expanded_u_mm or {}
    # theta_arcsec is the midside pair's, or the corner pair's for a camera without midside
    # marks (whose fiducial_centre_mm is null).
    stated = "midside" if detail.fiducial_centre_mm is not None else "corner"
    pairs = [
        PairTheta(
            pair=stated,
            pair_text=PAIR_TEXT[stated],
            theta_arcsec=detail.theta_arcsec,
            theta_text=format_arcsec(detail.theta_arcsec, 1),
            expanded_uncertainty_arcsec=detail.expanded_uncertainty_arcsec,
        )
    ]
    if detail.corner_theta_arcsec is not None and stated == "midside":
        pairs.append(
            PairTheta(
                pair="corner",
                pair_text=PAIR_TEXT["corner"],
                theta_arcsec=detail.corner_theta_arcsec,
                theta_text=format_arcsec(detail.corner_theta_arcsec, 1),
                expanded_uncertainty_arcsec=detail.corner_expanded_uncertainty_arcsec or 0.0,
            )
        )
    return FiducialCalibration(
        marks=[
            FiducialMark(
                name=m.name,
                number=number_of.get(m.name),
                x_mm=m.x_mm,
                y_mm=m.y_mm,
                expanded_u_x_mm=m.expanded_u_x_mm,
                expanded_u_y_mm=m.expanded_u_y_mm,
            )
            for m in detail.marks
        ],
        distances=[
            FiducialDistance(name=name, distance_mm=value, expanded_u_mm=expanded.get(name))
            for name, value in (detail.distances_mm or {}).items()
        ],
        pairs=pairs,
        centre=CentreOffsetLine(
            principal_point_mm=detail.principal_point_mm or (0.0, 0.0),
            # Results stored before a camera could state one said nothing: not stated.
            principal_point_stated=bool(detail.principal_point_stated),
            principal_point_u_mm=detail.principal_point_u_mm,
            principal_point_source=detail.principal_point_source,
            fiducial_centre_mm=detail.fiducial_centre_mm,
            corner_centre_mm=detail.corner_centre_mm,
            offset_um=detail.centre_offset_um,
            radial_um=detail.centre_offset_radial_um or 0.0,
            expanded_u_um=detail.centre_offset_expanded_u_um or 0.0,
        ),
        criteria=[_criterion(c) for c in detail.criteria],
        positions=[s.position_deg for s in detail.coordinate_sets or []],
    )
