"""Records a benchmark (or a load test) needs: a technician with a token, a camera body, a
microscope in calibration, and the seeded specification."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from sqlalchemy import select

from app.auth.models import User
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate
from app.auth.service import create_token
from app.cameras.models import CameraBody
from app.db import Database
from app.instruments.calibrations import first_calibration
from app.instruments.models import Instrument
from app.models import Base  # noqa: F401  (every model mapped before the first flush)
from app.specifications.models import Specification


@dataclass(frozen=True)
class Seeded:
    token: str
    user_id: int
    camera_id: int
    instrument_id: int
    specification_id: int


def seed_lab(database_url: str, password_hash: str, *, serial: str = "RC10-LOAD") -> Seeded:
    database = Database(database_url)
    today = dt.date.today()
    try:
        with database.transaction() as db:
            user = User(
                email=f"tech-{serial.lower()}@lab.test",
                name="Load Technician",
                role=Role.TECHNICIAN.value,
                password_hash=password_hash,
                active=True,
            )
            camera = CameraBody(
                make="Wild",
                model="RC10",
                serial=serial,
                format_width_mm=230.0,
                format_height_mm=230.0,
                fiducial_layout="side",
                fiducial_distance_mm=226.0,
            )
            microscope = Instrument(
                kind="microscope",
                name=f"Microscope {serial}",
                serial=serial,
                certificate_number="C-1",
                calibrated_on=today - dt.timedelta(days=10),
                due_on=today + dt.timedelta(days=300),
                division_mm=0.0454,
                division_u_mm=0.00005,
                reading_u_div=0.05,
            )
            db.add_all([user, camera, microscope])
            db.flush()
            db.add(first_calibration(microscope))
            owner = Principal(user.id, user.email, user.name, Role.TECHNICIAN, "cli")
            _, raw = create_token(db, owner, TokenCreate(name="load"))
            spec_id = db.scalar(select(Specification.id).order_by(Specification.id))
            assert spec_id is not None
            return Seeded(raw, user.id, camera.id, microscope.id, spec_id)
    finally:
        database.dispose()


def add_user(database_url: str, role: Role, password_hash: str, email: str) -> str:
    """Another person with a token of their own (a reviewer, say); returns the token."""
    database = Database(database_url)
    try:
        with database.transaction() as db:
            user = User(
                email=email, name=email.split("@")[0].title(), role=role.value,
                password_hash=password_hash, active=True,
            )  # fmt: skip
            db.add(user)
            db.flush()
            _, raw = create_token(
                db, Principal(user.id, user.email, user.name, role, "cli"), TokenCreate(name="load")
            )
            return raw
    finally:
        database.dispose()
