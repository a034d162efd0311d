"""Horizon cameras and their mount calibrations, flights with exposures, points and
results, import jobs; triggers that make the measurements and results append-only.

A branch from 0001 beside 0002 (certificates); ``upgrade heads`` takes both.

Revision ID: 0003
Revises: 0002
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

MOUNT_FK = "fk_horizon_camera_mount_calibration_id_horizon_mount_calibration"

# Measurements and what was computed from them are never changed in place: a new
# calibration or reduction is a new row. camcal_append_only() comes from 0001.
APPEND_ONLY = (
    "horizon_mount_calibration",
    "horizon_mount_exposure",
    "horizon_mount_point",
    "horizon_flight",
    "horizon_exposure",
    "horizon_point",
    "horizon_reduction",
    "horizon_reduction_camera",
    "horizon_result",
    "horizon_camera_result",
    "horizon_result_warning",
)


def _create_append_only_triggers() -> None:
    postgres = op.get_bind().dialect.name == "postgresql"
    for table in APPEND_ONLY:
        if postgres:
            op.execute(
                f"CREATE TRIGGER {table}_append_only BEFORE UPDATE OR DELETE ON {table} "
                "FOR EACH ROW EXECUTE FUNCTION camcal_append_only()"
            )
        else:
            for verb in ("UPDATE", "DELETE"):
                op.execute(
                    f"CREATE TRIGGER {table}_no_{verb.lower()} BEFORE {verb} ON {table} "
                    f"BEGIN SELECT RAISE(ABORT, 'rows of {table} are append-only'); END"
                )


def _drop_append_only_triggers() -> None:
    postgres = op.get_bind().dialect.name == "postgresql"
    for table in APPEND_ONLY:
        if postgres:
            op.execute(f"DROP TRIGGER IF EXISTS {table}_append_only ON {table}")
        else:
            for verb in ("update", "delete"):
                op.execute(f"DROP TRIGGER IF EXISTS {table}_no_{verb}")


def upgrade() -> None:
    op.create_table(
        "horizon_camera",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("camera_id", sa.Integer(), nullable=False),
        sa.Column("label", sa.String(length=40), nullable=False),
        sa.Column("serial", sa.String(length=100), nullable=True),
        sa.Column("focal_length_mm", sa.Float(), nullable=False),
        sa.Column("mount_azimuth_deg", sa.Float(), nullable=False),
        sa.Column("mount_elevation_deg", sa.Float(), nullable=False),
        sa.Column("mount_roll_deg", sa.Float(), nullable=False),
        sa.Column("mount_azimuth_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_elevation_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_roll_u_arcsec", sa.Float(), nullable=True),
        sa.Column("mount_determined_on", sa.Date(), nullable=True),
        sa.Column("mount_calibration_id", sa.Integer(), nullable=True),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["camera_id"], ["camera_body.id"], name=op.f("fk_horizon_camera_camera_id_camera_body")
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_camera")),
        sa.UniqueConstraint("camera_id", "label", name=op.f("uq_horizon_camera_camera_id_label")),
    )
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_horizon_camera_camera_id"), ["camera_id"], unique=False
        )

    op.create_table(
        "horizon_flight",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("camera_id", sa.Integer(), nullable=False),
        sa.Column("label", sa.String(length=100), nullable=False),
        sa.Column("flown_on", sa.Date(), nullable=False),
        sa.Column("film_orientation", sa.String(length=20), nullable=False),
        sa.Column("altitude_unit", sa.String(length=2), nullable=False),
        sa.Column("exposure_count", sa.Integer(), nullable=False),
        sa.Column("source_filename", sa.String(length=255), nullable=False),
        sa.Column("source_sha256", sa.String(length=64), nullable=False),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["camera_id"], ["camera_body.id"], name=op.f("fk_horizon_flight_camera_id_camera_body")
        ),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_flight_created_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_flight")),
    )
    with op.batch_alter_table("horizon_flight", schema=None) as batch_op:
        batch_op.create_index(
            "ix_horizon_flight_camera_flown", ["camera_id", "flown_on"], unique=False
        )

    op.create_table(
        "horizon_exposure",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("frame_id", sa.String(length=40), nullable=False),
        sa.Column("source_line", sa.Integer(), nullable=False),
        sa.Column("altitude", sa.Float(), nullable=True),
        sa.Column("heading_deg", sa.Float(), nullable=True),
        sa.Column("asp_kappa_deg", sa.Float(), nullable=True),
        sa.ForeignKeyConstraint(
            ["flight_id"],
            ["horizon_flight.id"],
            name=op.f("fk_horizon_exposure_flight_id_horizon_flight"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_exposure")),
        sa.UniqueConstraint(
            "flight_id", "frame_id", name=op.f("uq_horizon_exposure_flight_id_frame_id")
        ),
        sa.UniqueConstraint(
            "flight_id", "sequence", name=op.f("uq_horizon_exposure_flight_id_sequence")
        ),
    )
    op.create_table(
        "horizon_import_job",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("camera_id", sa.Integer(), nullable=False),
        sa.Column("requested_by_id", sa.Integer(), nullable=False),
        sa.Column("filename", sa.String(length=255), nullable=False),
        sa.Column("size_bytes", sa.Integer(), nullable=False),
        sa.Column("sha256", sa.String(length=64), nullable=False),
        sa.Column("label", sa.String(length=100), nullable=False),
        sa.Column("flown_on", sa.Date(), nullable=False),
        sa.Column("film_orientation", sa.String(length=20), nullable=False),
        sa.Column("point_u_mm", sa.Float(), nullable=False),
        sa.Column("estimate_dip", sa.Boolean(), nullable=False),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("status", sa.String(length=20), nullable=False),
        sa.Column("phase", sa.String(length=20), nullable=False),
        sa.Column("rows_total", sa.Integer(), nullable=True),
        sa.Column("rows_done", sa.Integer(), nullable=False),
        sa.Column("errors", sa.JSON(), nullable=True),
        sa.Column("error_count", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=True),
        sa.Column("worker", sa.String(length=100), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("started_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("heartbeat_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("lease_expires_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("finished_at", sa.DateTime(timezone=True), nullable=True),
        sa.ForeignKeyConstraint(
            ["camera_id"],
            ["camera_body.id"],
            name=op.f("fk_horizon_import_job_camera_id_camera_body"),
        ),
        sa.ForeignKeyConstraint(
            ["flight_id"],
            ["horizon_flight.id"],
            name=op.f("fk_horizon_import_job_flight_id_horizon_flight"),
        ),
        sa.ForeignKeyConstraint(
            ["requested_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_import_job_requested_by_id_user_account"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_import_job")),
    )
    with op.batch_alter_table("horizon_import_job", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_horizon_import_job_camera_id"), ["camera_id"], unique=False
        )
        batch_op.create_index(
            "ix_horizon_import_job_status_lease", ["status", "lease_expires_at"], unique=False
        )

    op.create_table(
        "horizon_mount_calibration",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("horizon_camera_id", sa.Integer(), nullable=False),
        sa.Column("calibrated_on", sa.Date(), nullable=False),
        sa.Column("method", sa.String(length=20), nullable=False),
        sa.Column("film_orientation", sa.String(length=20), nullable=False),
        sa.Column("focal_length_mm", sa.Float(), nullable=False),
        sa.Column("azimuth_deg", sa.Float(), nullable=False),
        sa.Column("elevation_deg", sa.Float(), nullable=False),
        sa.Column("roll_deg", sa.Float(), nullable=False),
        sa.Column("azimuth_u_arcsec", sa.Float(), nullable=True),
        sa.Column("elevation_u_arcsec", sa.Float(), nullable=True),
        sa.Column("roll_u_arcsec", sa.Float(), nullable=True),
        sa.Column("residual_rms_arcsec", sa.Float(), nullable=False),
        sa.Column("spread_deg", sa.Float(), nullable=False),
        sa.Column("warnings", sa.JSON(), nullable=False),
        sa.Column("algorithm_version", sa.String(length=40), nullable=False),
        sa.Column("inputs_sha256", sa.String(length=64), nullable=False),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_mount_calibration_created_by_id_user_account"),
        ),
        sa.ForeignKeyConstraint(
            ["horizon_camera_id"],
            ["horizon_camera.id"],
            name=op.f("fk_horizon_mount_calibration_horizon_camera_id_horizon_camera"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_mount_calibration")),
    )
    with op.batch_alter_table("horizon_mount_calibration", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_horizon_mount_calibration_horizon_camera_id"),
            ["horizon_camera_id"],
            unique=False,
        )
    # The camera names the calibration its mount came from, and the calibration its
    # camera: the second of the two constraints can only be added once both tables exist.
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.create_foreign_key(
            op.f(MOUNT_FK), "horizon_mount_calibration", ["mount_calibration_id"], ["id"]
        )

    op.create_table(
        "horizon_reduction",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("algorithm_version", sa.String(length=40), nullable=False),
        sa.Column("inputs_sha256", sa.String(length=64), nullable=False),
        sa.Column("point_u_mm", sa.Float(), nullable=False),
        sa.Column("estimate_dip", sa.Boolean(), nullable=False),
        sa.Column("thresholds", sa.JSON(), nullable=False),
        sa.Column("created_by_id", sa.Integer(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["user_account.id"],
            name=op.f("fk_horizon_reduction_created_by_id_user_account"),
        ),
        sa.ForeignKeyConstraint(
            ["flight_id"],
            ["horizon_flight.id"],
            name=op.f("fk_horizon_reduction_flight_id_horizon_flight"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_reduction")),
        sa.UniqueConstraint(
            "flight_id", "sequence", name=op.f("uq_horizon_reduction_flight_id_sequence")
        ),
    )
    op.create_table(
        "horizon_mount_exposure",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("calibration_id", sa.Integer(), nullable=False),
        sa.Column("sequence", sa.Integer(), nullable=False),
        sa.Column("frame_id", sa.String(length=40), nullable=False),
        sa.Column("altitude_ft", sa.Float(), nullable=True),
        sa.Column("altitude_m", sa.Float(), nullable=True),
        sa.Column("roll_deg", sa.Float(), nullable=True),
        sa.Column("pitch_deg", sa.Float(), nullable=True),
        sa.Column("vertical_x", sa.Float(), nullable=False),
        sa.Column("vertical_y", sa.Float(), nullable=False),
        sa.Column("vertical_z", sa.Float(), nullable=False),
        sa.Column("up_x", sa.Float(), nullable=False),
        sa.Column("up_y", sa.Float(), nullable=False),
        sa.Column("up_z", sa.Float(), nullable=False),
        sa.Column("residual_arcsec", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["calibration_id"],
            ["horizon_mount_calibration.id"],
            name=op.f("fk_horizon_mount_exposure_calibration_id_horizon_mount_calibration"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_mount_exposure")),
        sa.UniqueConstraint(
            "calibration_id",
            "sequence",
            name=op.f("uq_horizon_mount_exposure_calibration_id_sequence"),
        ),
    )
    op.create_table(
        "horizon_point",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("exposure_id", sa.Integer(), nullable=False),
        sa.Column("horizon_camera_id", sa.Integer(), nullable=False),
        sa.Column("point_index", sa.Integer(), nullable=False),
        sa.Column("x_mm", sa.Float(), nullable=False),
        sa.Column("y_mm", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["exposure_id"],
            ["horizon_exposure.id"],
            name=op.f("fk_horizon_point_exposure_id_horizon_exposure"),
        ),
        sa.ForeignKeyConstraint(
            ["horizon_camera_id"],
            ["horizon_camera.id"],
            name=op.f("fk_horizon_point_horizon_camera_id_horizon_camera"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_point")),
        sa.UniqueConstraint(
            "exposure_id",
            "horizon_camera_id",
            "point_index",
            name=op.f("uq_horizon_point_exposure_id_horizon_camera_id_point_index"),
        ),
    )
    op.create_table(
        "horizon_reduction_camera",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("reduction_id", sa.Integer(), nullable=False),
        sa.Column("horizon_camera_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("label", sa.String(length=40), nullable=False),
        sa.Column("focal_length_mm", sa.Float(), nullable=False),
        sa.Column("azimuth_deg", sa.Float(), nullable=False),
        sa.Column("elevation_deg", sa.Float(), nullable=False),
        sa.Column("roll_deg", sa.Float(), nullable=False),
        sa.Column("mount_calibration_id", sa.Integer(), nullable=True),
        sa.ForeignKeyConstraint(
            ["horizon_camera_id"],
            ["horizon_camera.id"],
            name=op.f("fk_horizon_reduction_camera_horizon_camera_id_horizon_camera"),
        ),
        sa.ForeignKeyConstraint(
            ["mount_calibration_id"],
            ["horizon_mount_calibration.id"],
            name=op.f("fk_horizon_reduction_camera_mount_calibration_id_horizon_mount_calibration"),
        ),
        sa.ForeignKeyConstraint(
            ["reduction_id"],
            ["horizon_reduction.id"],
            name=op.f("fk_horizon_reduction_camera_reduction_id_horizon_reduction"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_reduction_camera")),
        sa.UniqueConstraint(
            "reduction_id",
            "horizon_camera_id",
            name=op.f("uq_horizon_reduction_camera_reduction_id_horizon_camera_id"),
        ),
    )
    op.create_table(
        "horizon_result",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("reduction_id", sa.Integer(), nullable=False),
        sa.Column("exposure_id", sa.Integer(), nullable=False),
        sa.Column("roll_deg", sa.Float(), nullable=True),
        sa.Column("pitch_deg", sa.Float(), nullable=True),
        sa.Column("tilt_deg", sa.Float(), nullable=True),
        sa.Column("vertical_x", sa.Float(), nullable=True),
        sa.Column("vertical_y", sa.Float(), nullable=True),
        sa.Column("vertical_z", sa.Float(), nullable=True),
        sa.Column("roll_u_arcsec", sa.Float(), nullable=True),
        sa.Column("pitch_u_arcsec", sa.Float(), nullable=True),
        sa.Column("asp_omega_deg", sa.Float(), nullable=True),
        sa.Column("asp_phi_deg", sa.Float(), nullable=True),
        sa.Column("asp_kappa_deg", sa.Float(), nullable=True),
        sa.Column("disagreement_deg", sa.Float(), nullable=True),
        sa.Column("residual_rms_arcsec", sa.Float(), nullable=True),
        sa.Column("dip_arcsec", sa.Float(), nullable=True),
        sa.Column("dip_u_arcsec", sa.Float(), nullable=True),
        sa.Column("dip_estimated", sa.Boolean(), nullable=False),
        sa.Column("n_points", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["exposure_id"],
            ["horizon_exposure.id"],
            name=op.f("fk_horizon_result_exposure_id_horizon_exposure"),
        ),
        sa.ForeignKeyConstraint(
            ["reduction_id"],
            ["horizon_reduction.id"],
            name=op.f("fk_horizon_result_reduction_id_horizon_reduction"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_result")),
        sa.UniqueConstraint(
            "reduction_id", "exposure_id", name=op.f("uq_horizon_result_reduction_id_exposure_id")
        ),
    )
    with op.batch_alter_table("horizon_result", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_horizon_result_exposure_id"), ["exposure_id"], unique=False
        )

    op.create_table(
        "horizon_camera_result",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("result_id", sa.Integer(), nullable=False),
        sa.Column("reduction_camera_id", sa.Integer(), nullable=False),
        sa.Column("n_points", sa.Integer(), nullable=False),
        sa.Column("omega_exact_deg", sa.Float(), nullable=True),
        sa.Column("kappa_exact_deg", sa.Float(), nullable=True),
        sa.Column("omega_paper_deg", sa.Float(), nullable=True),
        sa.Column("kappa_paper_deg", sa.Float(), nullable=True),
        sa.Column("roll_deg", sa.Float(), nullable=True),
        sa.Column("pitch_deg", sa.Float(), nullable=True),
        sa.Column("residual_rms_arcsec", sa.Float(), nullable=True),
        sa.Column("up_x", sa.Float(), nullable=True),
        sa.Column("up_y", sa.Float(), nullable=True),
        sa.Column("up_z", sa.Float(), nullable=True),
        sa.ForeignKeyConstraint(
            ["reduction_camera_id"],
            ["horizon_reduction_camera.id"],
            name=op.f("fk_horizon_camera_result_reduction_camera_id_horizon_reduction_camera"),
        ),
        sa.ForeignKeyConstraint(
            ["result_id"],
            ["horizon_result.id"],
            name=op.f("fk_horizon_camera_result_result_id_horizon_result"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_camera_result")),
        sa.UniqueConstraint(
            "result_id",
            "reduction_camera_id",
            name=op.f("uq_horizon_camera_result_result_id_reduction_camera_id"),
        ),
    )
    op.create_table(
        "horizon_mount_point",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("exposure_id", sa.Integer(), nullable=False),
        sa.Column("point_index", sa.Integer(), nullable=False),
        sa.Column("x_mm", sa.Float(), nullable=False),
        sa.Column("y_mm", sa.Float(), nullable=False),
        sa.ForeignKeyConstraint(
            ["exposure_id"],
            ["horizon_mount_exposure.id"],
            name=op.f("fk_horizon_mount_point_exposure_id_horizon_mount_exposure"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_mount_point")),
        sa.UniqueConstraint(
            "exposure_id",
            "point_index",
            name=op.f("uq_horizon_mount_point_exposure_id_point_index"),
        ),
    )
    op.create_table(
        "horizon_result_warning",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("result_id", sa.Integer(), nullable=False),
        sa.Column("code", sa.String(length=40), nullable=False),
        sa.Column("camera_label", sa.String(length=40), nullable=True),
        sa.Column("message", sa.Text(), nullable=False),
        sa.ForeignKeyConstraint(
            ["result_id"],
            ["horizon_result.id"],
            name=op.f("fk_horizon_result_warning_result_id_horizon_result"),
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_horizon_result_warning")),
    )
    with op.batch_alter_table("horizon_result_warning", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_horizon_result_warning_result_id"), ["result_id"], unique=False
        )

    _create_append_only_triggers()


def downgrade() -> None:
    _drop_append_only_triggers()
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.drop_constraint(op.f(MOUNT_FK), type_="foreignkey")
    with op.batch_alter_table("horizon_result_warning", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_horizon_result_warning_result_id"))

    op.drop_table("horizon_result_warning")
    op.drop_table("horizon_mount_point")
    op.drop_table("horizon_camera_result")
    with op.batch_alter_table("horizon_result", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_horizon_result_exposure_id"))

    op.drop_table("horizon_result")
    op.drop_table("horizon_reduction_camera")
    op.drop_table("horizon_point")
    op.drop_table("horizon_mount_exposure")
    op.drop_table("horizon_reduction")
    with op.batch_alter_table("horizon_mount_calibration", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_horizon_mount_calibration_horizon_camera_id"))

    op.drop_table("horizon_mount_calibration")
    with op.batch_alter_table("horizon_import_job", schema=None) as batch_op:
        batch_op.drop_index("ix_horizon_import_job_status_lease")
        batch_op.drop_index(batch_op.f("ix_horizon_import_job_camera_id"))

    op.drop_table("horizon_import_job")
    op.drop_table("horizon_exposure")
    with op.batch_alter_table("horizon_flight", schema=None) as batch_op:
        batch_op.drop_index("ix_horizon_flight_camera_flown")

    op.drop_table("horizon_flight")
    with op.batch_alter_table("horizon_camera", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_horizon_camera_camera_id"))

    op.drop_table("horizon_camera")
