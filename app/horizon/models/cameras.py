"""Horizon cameras with their revisions, and their mount calibrations with the
exposures and points each was solved from.

Calibrations, their exposures and points are append-only (database triggers, migration
0003): a new calibration is a new row, and the old one stays readable. A horizon
camera's current mount is the one row here that changes; it names the calibration it
came from.
"""

from __future__ import annotations

import datetime as dt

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
