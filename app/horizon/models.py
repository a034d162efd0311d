"""Horizon cameras, their mount calibrations, flights with their exposures and results,
and the import jobs that bring flights in.

Measured numbers are columns or child rows, never blobs. Calibrations, exposures, points
and results are append-only (database triggers, migration 0003): a new calibration or a
new reduction is a new row, and the old one stays readable. A horizon camera's current
mount is the one row here that changes; it names the calibration it came from.
"""

from __future__ import annotations

import datetime as dt
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    ForeignKey,
    Index,
    String,
    Text,
    UniqueConstraint,
    text,
    true,
)
from sqlalchemy.orm import Mapped, mapped_column, relationship

from app.db import Base, utcnow


class HorizonCamera(Base):
    """A horizon camera fitted to a camera body, with its current mount (α, ω, κ).

    The row holds the camera as it is now; every state it has had is a
    HorizonCameraRevision (``revision`` names the current one). A label is unique among
    the body's cameras in service: a retired camera's label may be given to a new one.
    """

    __tablename__ = "horizon_camera"
    __table_args__ = (
        Index(
            "uq_horizon_camera_active_label",
            "camera_id",
            "label",
            unique=True,
            sqlite_where=text("retired_at IS NULL"),
            postgresql_where=text("retired_at IS NULL"),
        ),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"), index=True)
    label: Mapped[str] = mapped_column(String(40))
    serial: Mapped[str | None] = mapped_column(String(100))
    focal_length_mm: Mapped[float] = mapped_column(Float)
    # The standard uncertainty of the focal length (None: not stated), for the budget.
    focal_length_u_mm: Mapped[float | None] = mapped_column(Float)
    mount_azimuth_deg: Mapped[float] = mapped_column(Float)
    mount_elevation_deg: Mapped[float] = mapped_column(Float)
    mount_roll_deg: Mapped[float] = mapped_column(Float)
    mount_azimuth_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_elevation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_roll_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_determined_on: Mapped[dt.date | None]
    # None: the mount was entered (nominal, or from elsewhere), not calibrated here.
    # use_alter: the calibration also names its camera, so the two tables refer to each
    # other and this constraint is added once both exist.
    mount_calibration_id: Mapped[int | None] = mapped_column(
        ForeignKey("horizon_mount_calibration.id", use_alter=True)
    )
    notes: Mapped[str] = mapped_column(Text, default="")
    revision: Mapped[int] = mapped_column(default=1, server_default="1")
    # Retired: kept for the flights that used it, offered for no new import.
    retired_at: Mapped[dt.datetime | None]
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow, onupdate=utcnow)


class HorizonCameraRevision(Base):
    """One state of a horizon camera, with who made it and why (append-only).

    Revision 1 is the camera as registered; each correction, mount calibration and the
    retirement adds one. A reduction names the revision it used.
    """

    __tablename__ = "horizon_camera_revision"
    __table_args__ = (UniqueConstraint("horizon_camera_id", "revision"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    horizon_camera_id: Mapped[int] = mapped_column(ForeignKey("horizon_camera.id"))
    revision: Mapped[int]
    label: Mapped[str] = mapped_column(String(40))
    serial: Mapped[str | None] = mapped_column(String(100))
    focal_length_mm: Mapped[float] = mapped_column(Float)
    # The standard uncertainty of the focal length (None: not stated), for the budget.
    focal_length_u_mm: Mapped[float | None] = mapped_column(Float)
    mount_azimuth_deg: Mapped[float] = mapped_column(Float)
    mount_elevation_deg: Mapped[float] = mapped_column(Float)
    mount_roll_deg: Mapped[float] = mapped_column(Float)
    mount_azimuth_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_elevation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_roll_u_arcsec: Mapped[float | None] = mapped_column(Float)
    mount_determined_on: Mapped[dt.date | None]
    mount_calibration_id: Mapped[int | None] = mapped_column(
        ForeignKey("horizon_mount_calibration.id")
    )
    notes: Mapped[str] = mapped_column(Text, default="")
    retired: Mapped[bool] = mapped_column(Boolean, default=False)
    reason: Mapped[str] = mapped_column(Text)
    # None only for the revisions made from the cameras that existed before revisions.
    created_by_id: Mapped[int | None] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


class HorizonMountCalibration(Base):
    """A mount (α, ω, κ) solved from exposures of known mapping-camera vertical."""

    __tablename__ = "horizon_mount_calibration"

    id: Mapped[int] = mapped_column(primary_key=True)
    horizon_camera_id: Mapped[int] = mapped_column(ForeignKey("horizon_camera.id"), index=True)
    calibrated_on: Mapped[dt.date]
    # "stand": a levelled test stand; "triangulation": attitudes of an aerial triangulation.
    method: Mapped[str] = mapped_column(String(20))
    film_orientation: Mapped[str] = mapped_column(String(20))
    focal_length_mm: Mapped[float] = mapped_column(Float)
    azimuth_deg: Mapped[float] = mapped_column(Float)
    elevation_deg: Mapped[float] = mapped_column(Float)
    roll_deg: Mapped[float] = mapped_column(Float)
    azimuth_u_arcsec: Mapped[float | None] = mapped_column(Float)
    elevation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_arcsec: Mapped[float | None] = mapped_column(Float)
    residual_rms_arcsec: Mapped[float] = mapped_column(Float)
    spread_deg: Mapped[float] = mapped_column(Float)
    warnings: Mapped[list[str]] = mapped_column(JSON)
    algorithm_version: Mapped[str] = mapped_column(String(40))
    inputs_sha256: Mapped[str] = mapped_column(String(64))
    notes: Mapped[str] = mapped_column(Text, default="")
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    exposures: Mapped[list[HorizonMountExposure]] = relationship(
        order_by="HorizonMountExposure.sequence", lazy="selectin", cascade="all"
    )


class HorizonMountExposure(Base):
    """One exposure of a mount calibration: the vertical given, the up vector the horizon
    gave, and how far the solved mount leaves them apart."""

    __tablename__ = "horizon_mount_exposure"
    __table_args__ = (UniqueConstraint("calibration_id", "sequence"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    calibration_id: Mapped[int] = mapped_column(ForeignKey("horizon_mount_calibration.id"))
    sequence: Mapped[int]
    frame_id: Mapped[str] = mapped_column(String(40))
    altitude_ft: Mapped[float | None] = mapped_column(Float)
    altitude_m: Mapped[float | None] = mapped_column(Float)
    # Given as roll and pitch, or as a vertical vector; the vertical used is always kept.
    roll_deg: Mapped[float | None] = mapped_column(Float)
    pitch_deg: Mapped[float | None] = mapped_column(Float)
    vertical_x: Mapped[float] = mapped_column(Float)
    vertical_y: Mapped[float] = mapped_column(Float)
    vertical_z: Mapped[float] = mapped_column(Float)
    up_x: Mapped[float] = mapped_column(Float)
    up_y: Mapped[float] = mapped_column(Float)
    up_z: Mapped[float] = mapped_column(Float)
    residual_arcsec: Mapped[float] = mapped_column(Float)

    points: Mapped[list[HorizonMountPoint]] = relationship(
        order_by="HorizonMountPoint.point_index", lazy="selectin", cascade="all"
    )


class HorizonMountPoint(Base):
    __tablename__ = "horizon_mount_point"
    __table_args__ = (UniqueConstraint("exposure_id", "point_index"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    exposure_id: Mapped[int] = mapped_column(ForeignKey("horizon_mount_exposure.id"))
    point_index: Mapped[int]
    x_mm: Mapped[float] = mapped_column(Float)
    y_mm: Mapped[float] = mapped_column(Float)


class HorizonFlight(Base):
    """A flight of one camera body, imported from one CSV file."""

    __tablename__ = "horizon_flight"
    __table_args__ = (
        Index("ix_horizon_flight_camera_flown", "camera_id", "flown_on"),
        # An import looks here for the same file imported before (migration 0005).
        Index("ix_horizon_flight_camera_source_sha256", "camera_id", "source_sha256"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"))
    label: Mapped[str] = mapped_column(String(100))
    flown_on: Mapped[dt.date]
    film_orientation: Mapped[str] = mapped_column(String(20))
    altitude_unit: Mapped[str] = mapped_column(String(2))
    exposure_count: Mapped[int]
    source_filename: Mapped[str] = mapped_column(String(255))
    source_sha256: Mapped[str] = mapped_column(String(64))
    notes: Mapped[str] = mapped_column(Text, default="")
    # The file's columns kept as each exposure's metadata (time, strip, photo …).
    extra_columns: Mapped[list[str] | None] = mapped_column(JSON)
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    # False while an import stages it in many short transactions: no reader sees it, and
    # its rows may still be deleted (migration 0013). Publishing is one short transaction.
    published: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())

    @property
    def reference(self) -> str:
        return f"HF-{self.id:06d}"


class HorizonExposure(Base):
    """One exposure of a flight as read from its file (altitude in the flight's unit)."""

    __tablename__ = "horizon_exposure"
    __table_args__ = (
        UniqueConstraint("flight_id", "sequence"),
        UniqueConstraint("flight_id", "frame_id"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int] = mapped_column(ForeignKey("horizon_flight.id"))
    sequence: Mapped[int]
    frame_id: Mapped[str] = mapped_column(String(40))
    source_line: Mapped[int]
    altitude: Mapped[float | None] = mapped_column(Float)
    heading_deg: Mapped[float | None] = mapped_column(Float)
    asp_kappa_deg: Mapped[float | None] = mapped_column(Float)
    # The flying height's standard uncertainty, in the flight's altitude unit.
    altitude_u: Mapped[float | None] = mapped_column(Float)
    # The file's other columns (time, strip, photo number …) as read: {name: text}.
    extra: Mapped[dict[str, str] | None] = mapped_column(JSON)


class HorizonPoint(Base):
    """One horizon point measured on one horizon camera's film, as read (film frame of the
    flight's film orientation)."""

    __tablename__ = "horizon_point"
    __table_args__ = (UniqueConstraint("exposure_id", "horizon_camera_id", "point_index"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    exposure_id: Mapped[int] = mapped_column(ForeignKey("horizon_exposure.id"))
    horizon_camera_id: Mapped[int] = mapped_column(ForeignKey("horizon_camera.id"))
    point_index: Mapped[int]
    x_mm: Mapped[float] = mapped_column(Float)
    y_mm: Mapped[float] = mapped_column(Float)


class HorizonReduction(Base):
    """One reduction of a flight: the algorithm, its settings and the mounts it used."""

    __tablename__ = "horizon_reduction"
    __table_args__ = (UniqueConstraint("flight_id", "sequence"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int] = mapped_column(ForeignKey("horizon_flight.id"))
    sequence: Mapped[int]
    algorithm_version: Mapped[str] = mapped_column(String(40))
    inputs_sha256: Mapped[str] = mapped_column(String(64))
    point_u_mm: Mapped[float] = mapped_column(Float)
    estimate_dip: Mapped[bool] = mapped_column(Boolean)
    thresholds: Mapped[dict[str, Any]]
    # The refraction coefficient's standard uncertainty (None: not stated), the k of the
    # expanded uncertainties, and the inputs whose uncertainty was not stated.
    refraction_k_u: Mapped[float | None] = mapped_column(Float)
    coverage_factor: Mapped[float | None] = mapped_column(Float)
    not_stated: Mapped[list[str] | None] = mapped_column(JSON)
    # Why the flight was reduced again; None for the reduction made by its import.
    reason: Mapped[str | None] = mapped_column(Text)
    created_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    cameras: Mapped[list[HorizonReductionCamera]] = relationship(
        order_by="HorizonReductionCamera.position", lazy="selectin"
    )


class HorizonReductionCamera(Base):
    """A horizon camera as a reduction used it: its mount then, whatever it is now."""

    __tablename__ = "horizon_reduction_camera"
    __table_args__ = (UniqueConstraint("reduction_id", "horizon_camera_id"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    reduction_id: Mapped[int] = mapped_column(ForeignKey("horizon_reduction.id"))
    horizon_camera_id: Mapped[int] = mapped_column(ForeignKey("horizon_camera.id"))
    position: Mapped[int]
    label: Mapped[str] = mapped_column(String(40))
    focal_length_mm: Mapped[float] = mapped_column(Float)
    azimuth_deg: Mapped[float] = mapped_column(Float)
    elevation_deg: Mapped[float] = mapped_column(Float)
    roll_deg: Mapped[float] = mapped_column(Float)
    # The standard uncertainties used (None: not stated).
    azimuth_u_arcsec: Mapped[float | None] = mapped_column(Float)
    elevation_u_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_arcsec: Mapped[float | None] = mapped_column(Float)
    focal_length_u_mm: Mapped[float | None] = mapped_column(Float)
    mount_calibration_id: Mapped[int | None] = mapped_column(
        ForeignKey("horizon_mount_calibration.id")
    )
    # The HorizonCameraRevision these values are (with horizon_camera_id); None for
    # reductions made before cameras had revisions.
    camera_revision: Mapped[int | None]


class HorizonResult(Base):
    """The attitude of the mapping camera at one exposure (NULL where not computed)."""

    __tablename__ = "horizon_result"
    __table_args__ = (UniqueConstraint("reduction_id", "exposure_id"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    reduction_id: Mapped[int] = mapped_column(ForeignKey("horizon_reduction.id"))
    exposure_id: Mapped[int] = mapped_column(ForeignKey("horizon_exposure.id"), index=True)
    roll_deg: Mapped[float | None] = mapped_column(Float)
    pitch_deg: Mapped[float | None] = mapped_column(Float)
    tilt_deg: Mapped[float | None] = mapped_column(Float)
    vertical_x: Mapped[float | None] = mapped_column(Float)
    vertical_y: Mapped[float | None] = mapped_column(Float)
    vertical_z: Mapped[float | None] = mapped_column(Float)
    roll_u_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_arcsec: Mapped[float | None] = mapped_column(Float)
    asp_omega_deg: Mapped[float | None] = mapped_column(Float)
    asp_phi_deg: Mapped[float | None] = mapped_column(Float)
    asp_kappa_deg: Mapped[float | None] = mapped_column(Float)
    disagreement_deg: Mapped[float | None] = mapped_column(Float)
    residual_rms_arcsec: Mapped[float | None] = mapped_column(Float)
    dip_arcsec: Mapped[float | None] = mapped_column(Float)
    dip_u_arcsec: Mapped[float | None] = mapped_column(Float)
    dip_estimated: Mapped[bool] = mapped_column(Boolean)
    n_points: Mapped[int]
    # The uncertainty budget: each source's contribution (NULL: not stated).
    roll_u_film_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_film_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_mount_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_mount_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_focal_length_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_focal_length_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_height_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_height_arcsec: Mapped[float | None] = mapped_column(Float)
    roll_u_refraction_arcsec: Mapped[float | None] = mapped_column(Float)
    pitch_u_refraction_arcsec: Mapped[float | None] = mapped_column(Float)


class HorizonCameraResult(Base):
    """One horizon camera's own figures at one exposure."""

    __tablename__ = "horizon_camera_result"
    __table_args__ = (UniqueConstraint("result_id", "reduction_camera_id"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    result_id: Mapped[int] = mapped_column(ForeignKey("horizon_result.id"))
    reduction_camera_id: Mapped[int] = mapped_column(ForeignKey("horizon_reduction_camera.id"))
    n_points: Mapped[int]
    omega_exact_deg: Mapped[float | None] = mapped_column(Float)
    kappa_exact_deg: Mapped[float | None] = mapped_column(Float)
    omega_paper_deg: Mapped[float | None] = mapped_column(Float)
    kappa_paper_deg: Mapped[float | None] = mapped_column(Float)
    roll_deg: Mapped[float | None] = mapped_column(Float)
    pitch_deg: Mapped[float | None] = mapped_column(Float)
    residual_rms_arcsec: Mapped[float | None] = mapped_column(Float)
    # The up direction in H: with attitudes from a triangulation, what calibrates a mount.
    up_x: Mapped[float | None] = mapped_column(Float)
    up_y: Mapped[float | None] = mapped_column(Float)
    up_z: Mapped[float | None] = mapped_column(Float)
    # The largest χ² of its own roll and pitch against another camera's.
    consistency_chi2: Mapped[float | None] = mapped_column(Float)


class HorizonResultWarning(Base):
    __tablename__ = "horizon_result_warning"

    id: Mapped[int] = mapped_column(primary_key=True)
    result_id: Mapped[int] = mapped_column(ForeignKey("horizon_result.id"), index=True)
    code: Mapped[str] = mapped_column(String(40))
    camera_label: Mapped[str | None] = mapped_column(String(40))
    message: Mapped[str] = mapped_column(Text)


class HorizonImportJob(Base):
    """The progress of one flight import, readable by every worker process.

    A worker holds a lease on a running job and renews it while it works; a job whose
    lease has run out is reported interrupted, whatever its ``status`` says: the process
    that ran it is gone (killed, restarted) and will never finish it.
    """

    __tablename__ = "horizon_import_job"
    __table_args__ = (Index("ix_horizon_import_job_status_lease", "status", "lease_expires_at"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    camera_id: Mapped[int] = mapped_column(ForeignKey("camera_body.id"), index=True)
    requested_by_id: Mapped[int] = mapped_column(ForeignKey("user_account.id"))
    filename: Mapped[str] = mapped_column(String(255))
    size_bytes: Mapped[int]
    sha256: Mapped[str] = mapped_column(String(64))
    label: Mapped[str] = mapped_column(String(100))
    flown_on: Mapped[dt.date]
    film_orientation: Mapped[str] = mapped_column(String(20))
    point_u_mm: Mapped[float] = mapped_column(Float)
    estimate_dip: Mapped[bool] = mapped_column(Boolean)
    refraction_k_u: Mapped[float | None] = mapped_column(Float)
    notes: Mapped[str] = mapped_column(Text, default="")
    # queued → running → succeeded | failed; interrupted when its lease ran out.
    status: Mapped[str] = mapped_column(String(20), default="queued")
    phase: Mapped[str] = mapped_column(String(20), default="queued")
    rows_total: Mapped[int | None]
    rows_done: Mapped[int] = mapped_column(default=0)
    errors: Mapped[list[dict[str, Any]] | None] = mapped_column(JSON)
    error_count: Mapped[int] = mapped_column(default=0)
    flight_id: Mapped[int | None] = mapped_column(ForeignKey("horizon_flight.id"))
    # The unpublished flight it is writing, until it is published or discarded. No foreign
    # key: a failed import's staged flight is deleted while the job row stays.
    staged_flight_id: Mapped[int | None]
    # host:pid of the process that holds the lease, for whoever wonders where it runs.
    worker: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    started_at: Mapped[dt.datetime | None]
    heartbeat_at: Mapped[dt.datetime | None]
    lease_expires_at: Mapped[dt.datetime]
    finished_at: Mapped[dt.datetime | None]
