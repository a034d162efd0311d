"""A flight's result sets: choosing a set, and saying what has changed since a set was
made. Readers see published sets only: a set being reduced again is staged unpublished
(app.horizon.service.reducer). Each set records what it was reduced with: each horizon camera's
revision and mount calibration, the algorithm version, who, when and why.
"""

from __future__ import annotations

from sqlalchemy import func, or_, select
from sqlalchemy.orm import Session

from app.errors import NotFound
from app.horizon.models.cameras import HorizonCamera, HorizonCameraRevision
from app.horizon.models.flights import HorizonReduction, HorizonReductionCamera
from app.horizon.queries.flights import get_flight
from app.reductions import horizon


def get_result_set(db: Session, flight_id: int, sequence: int | None) -> HorizonReduction | None:
    """Result set ``sequence`` of the flight, or the newest with None (None if it has
    none); a set the flight does not have is a 404."""
    query = select(HorizonReduction).where(
        HorizonReduction.flight_id == flight_id, HorizonReduction.published
    )
    if sequence is None:
        return db.scalar(query.order_by(HorizonReduction.sequence.desc()).limit(1))
    found = db.scalar(query.where(HorizonReduction.sequence == sequence))
    if found is None:
        raise NotFound(f"Flight {flight_id} has no result set {sequence}.")
    return found


def list_result_sets(db: Session, flight_id: int) -> list[HorizonReduction]:
    """The flight's result sets, newest first."""
    get_flight(db, flight_id)
    query = select(HorizonReduction).where(
        HorizonReduction.flight_id == flight_id, HorizonReduction.published
    )
    return list(db.scalars(query.order_by(HorizonReduction.sequence.desc())))


def newest_sequence(db: Session, flight_id: int) -> int | None:
    query = select(func.max(HorizonReduction.sequence))
    return db.scalar(
        query.where(HorizonReduction.flight_id == flight_id, HorizonReduction.published)
    )


def _used_differs(used: HorizonReductionCamera, now: HorizonCamera, with_u: bool) -> bool:
    """Whether what the reduction takes of the camera has changed (a retirement or a
    corrected serial number or note changes no result)."""
    return (
        used.label,
        used.focal_length_mm,
        used.azimuth_deg,
        used.elevation_deg,
        used.roll_deg,
    ) != (
        now.label,
        now.focal_length_mm,
        now.mount_azimuth_deg,
        now.mount_elevation_deg,
        now.mount_roll_deg,
    ) or (
        # Sets before the budget kept no uncertainties: only a change of value counts.
        with_u
        and (used.azimuth_u_arcsec, used.elevation_u_arcsec, used.roll_u_arcsec)
        != (now.mount_azimuth_u_arcsec, now.mount_elevation_u_arcsec, now.mount_roll_u_arcsec)
    )


def _focal_u_used(db: Session, reduction: HorizonReduction) -> dict[int, float | None]:
    """Each camera's u(focal length) in the revision the set used: the set's own camera
    rows do not keep it, the revision it names does."""
    named = [
        (c.horizon_camera_id, c.camera_revision)
        for c in reduction.cameras
        if c.camera_revision is not None
    ]
    if not named:
        return {}
    rows = db.execute(
        select(
            HorizonCameraRevision.horizon_camera_id, HorizonCameraRevision.focal_length_u_mm
        ).where(
            or_(
                *(
                    (HorizonCameraRevision.horizon_camera_id == i)
                    & (HorizonCameraRevision.revision == r)
                    for i, r in named
                )
            )
        )
    )
    return {i: u for i, u in rows}


def changed_since(db: Session, reduction: HorizonReduction) -> list[str]:
    """What is in force now that the set was not reduced with: a newer mount calibration,
    a corrected camera, a newer algorithm (empty when nothing has changed)."""
    ids = [c.horizon_camera_id for c in reduction.cameras]
    now = {c.id: c for c in db.scalars(select(HorizonCamera).where(HorizonCamera.id.in_(ids)))}
    focal_u = _focal_u_used(db, reduction)
    out: list[str] = []
    for used in reduction.cameras:
        camera = now[used.horizon_camera_id]
        if camera.mount_calibration_id not in (None, used.mount_calibration_id):
            then = (
                f"calibration {used.mount_calibration_id}"
                if used.mount_calibration_id is not None
                else "the entered mount"
            )
            out.append(
                f"{used.label}: mount calibration {camera.mount_calibration_id} is newer "
                f"than this set's ({then})"
            )
        elif _used_differs(used, camera, reduction.coverage_factor is not None) or (
            used.camera_revision is not None
            and focal_u.get(used.horizon_camera_id) != camera.focal_length_u_mm
        ):
            out.append(
                f"{used.label}: corrected since (now revision {camera.revision}, this set "
                f"used {used.camera_revision or 'the values before revisions'})"
            )
    if reduction.algorithm_version != horizon.ALGORITHM_VERSION:
        out.append(
            f"the reduction is now {horizon.ALGORITHM_VERSION} "
            f"(this set: {reduction.algorithm_version})"
        )
    return out
