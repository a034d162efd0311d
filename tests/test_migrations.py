"""The one migration tree upgrades, downgrades and upgrades again on both databases, and
leaves exactly the schema the models describe."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import create_engine, inspect, text

from app.migrate import downgrade, upgrade
from app.models import Base
from tests.conftest import PostgresServer


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def empty_url(request: pytest.FixtureRequest, tmp_path: object) -> Iterator[str]:
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path}/empty.db"
        return
    server: PostgresServer = request.getfixturevalue("postgres")
    name = f"{server.prefix}_migrations"
    url = server.create(name)
    yield url
    server.drop(name)
    server.made.remove(name)


def _tables(url: str) -> set[str]:
    engine = create_engine(url)
    try:
        return set(inspect(engine).get_table_names()) - {"alembic_version"}
    finally:
        engine.dispose()


def test_upgrade_downgrade_upgrade(empty_url: str) -> None:
    upgrade(empty_url)
    assert _tables(empty_url) == set(Base.metadata.tables)
    engine = create_engine(empty_url)
    with engine.connect() as connection:
        diff = compare_metadata(MigrationContext.configure(connection), Base.metadata)
        seeded = connection.execute(text("SELECT name FROM specification ORDER BY name")).all()
    engine.dispose()
    assert diff == [], f"models and migrations disagree: {diff}"
    assert [row[0] for row in seeded] == ["MIL-C-1365A, ±1′", "NBS (Gardner 1938), ±30″"]

    downgrade(empty_url, "base")
    assert _tables(empty_url) == set()
    upgrade(empty_url)
    assert _tables(empty_url) == set(Base.metadata.tables)


BEFORE_HISTORY = "0012_verification_code"
NOW = "2026-01-05 10:00:00+00:00"
OLD_ROWS = [
    "INSERT INTO user_account (id, email, name, role, password_hash, active, created_at, "
    "password_changed_at) VALUES (1, 't@lab.test', 'T', 'technician', 'x', :true, :now, :now)",
    "INSERT INTO camera_body (id, make, model, serial, format_width_mm, format_height_mm, "
    "fiducial_layout, fiducial_distance_mm, notes, created_at, updated_at) VALUES "
    "(1, 'Wild', 'RC8', 'RC8-1', 230, 230, 'side', 226, '', :now, :now)",
    "INSERT INTO instrument (id, kind, name, serial, certificate_number, calibrated_on, due_on, "
    "division_mm, division_u_mm, reading_u_div, active, created_at, updated_at) VALUES "
    "(1, 'microscope', 'M1', 'M1', 'CAL-M1', '2025-06-01', '2026-06-01', 0.0454, 0.00005, "
    "0.05, :true, :now, :now)",
    "INSERT INTO instrument (id, kind, name, serial, certificate_number, calibrated_on, due_on, "
    "deviation_arcsec, deviation_u_arcsec, active, created_at, updated_at) VALUES "
    "(2, 'right_angle_master', 'Master', 'RA1', 'CAL-RA1', '2025-02-01', '2027-02-01', 2.0, "
    "0.3, :true, :now, :now)",
    "INSERT INTO calibration_session (id, camera_id, method, instrument_id, master_id, "
    "specification_id, performed_on, recalibration_requested, notes, status, performed_by_id, "
    "created_at, updated_at) VALUES (1, 1, 'right_angle_master', 1, 2, "
    "(SELECT min(id) FROM specification), '2026-01-04', :false, '', 'submitted', 1, :now, :now)",
]


def test_calibration_history_begins_with_each_instruments_calibration(empty_url: str) -> None:
    """Migration 0016 carries every instrument's calibration over as its first record and
    has every session name it; a microscope is taken as erect."""
    upgrade(empty_url, BEFORE_HISTORY)
    engine = create_engine(empty_url)
    try:
        with engine.begin() as connection:
            for statement in OLD_ROWS:
                connection.execute(text(statement), {"true": True, "false": False, "now": NOW})
        upgrade(empty_url)
        with engine.connect() as connection:
            calibrations = connection.execute(
                text(
                    "SELECT id, instrument_id, certificate_number, calibrated_on, due_on, "
                    "division_mm, division_u_mm, reading_u_div, deviation_arcsec, replaces_id "
                    "FROM instrument_calibration ORDER BY instrument_id"
                )
            ).all()
            session = connection.execute(
                text(
                    "SELECT instrument_calibration_id, master_calibration_id "
                    "FROM calibration_session WHERE id = 1"
                )
            ).one()
            orientation = connection.execute(
                text("SELECT image_orientation FROM instrument WHERE id = 1")
            ).scalar()
    finally:
        engine.dispose()
    microscope, master = calibrations
    assert microscope[1:] == (
        1,
        "CAL-M1",
        microscope.calibrated_on,
        microscope.due_on,
        0.0454,
        0.00005,
        0.05,
        None,
        None,
    )
    assert str(microscope.calibrated_on)[:10] == "2025-06-01"
    assert str(microscope.due_on)[:10] == "2026-06-01"
    assert (master.certificate_number, master.deviation_arcsec) == ("CAL-RA1", 2.0)
    assert tuple(session) == (microscope.id, master.id)
    assert orientation == "erect"
    # Down and up again keeps working with the rows in place.
    downgrade(empty_url, BEFORE_HISTORY)
    upgrade(empty_url)


def _specifications(url: str) -> list[tuple[str, float]]:
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            rows = connection.execute(
                text("SELECT name, tolerance_arcsec FROM specification ORDER BY name")
            ).all()
    finally:
        engine.dispose()
    return [(row[0], row[1]) for row in rows]


def test_the_misnamed_30_arcsec_seed_is_renamed_unless_edited(empty_url: str) -> None:
    upgrade(empty_url, "0018_fiducial_distance_u")
    assert ("USGS, ±30″", 30.0) in _specifications(empty_url)
    upgrade(empty_url)
    assert _specifications(empty_url) == [
        ("MIL-C-1365A, ±1′", 60.0),
        ("NBS (Gardner 1938), ±30″", 30.0),
    ]
    downgrade(empty_url, "0018_fiducial_distance_u")
    assert ("USGS, ±30″", 30.0) in _specifications(empty_url)
    # An admin's edit of the seeded row (its description, say) is the lab's own: kept.
    engine = create_engine(empty_url)
    with engine.begin() as connection:
        connection.execute(
            text(
                "UPDATE specification SET description = 'Our customer asks 30″.', "
                "updated_at = CURRENT_TIMESTAMP WHERE name = 'USGS, ±30″'"
            )
        )
    engine.dispose()
    upgrade(empty_url)
    assert ("USGS, ±30″", 30.0) in _specifications(empty_url)
