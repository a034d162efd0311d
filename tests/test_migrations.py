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
    upgrade(empty_url, "0013_fiducial_distance_u")
    assert ("USGS, ±30″", 30.0) in _specifications(empty_url)
    upgrade(empty_url)
    assert _specifications(empty_url) == [
        ("MIL-C-1365A, ±1′", 60.0),
        ("NBS (Gardner 1938), ±30″", 30.0),
    ]
    downgrade(empty_url, "0013_fiducial_distance_u")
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
