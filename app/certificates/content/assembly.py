"""Assembling a certificate's content from the records of an approved session."""

from __future__ import annotations

import base64
import datetime as dt
import secrets
from dataclasses import dataclass

from sqlalchemy.orm import Session

from app import __version__
from app.auth.models import User
from app.auth.principal import Principal
from app.cameras.models import CameraBody
from app.certificates.content.as_found import as_found_from
from app.certificates.content.document import (
    FULL_REPRODUCTION,
    METHOD_PROCEDURE,
    METHOD_TEXT,
    ONLY_THIS_ITEM,
    TRACEABILITY_STATEMENT,
    Authorisation,
    CertificateContent,
    InstrumentUsed,
    Item,
    Party,
    Person,
    Provenance,
    Recalibration,
    Supersession,
    add_months,
    conformity_from,
    results_from,
)
from app.certificates.content.fiducial import fiducial_from
from app.customers.models import Customer
from app.errors import Conflict
from app.instruments.models import Instrument, InstrumentCalibration
from app.laboratory.service import logo_of
from app.reductions.fiducial_record import read_record
from app.reductions.number_text import plain
from app.sessions.models import CalibrationSession, Result
from app.specifications.models import Specification

SOFTWARE = "camcal"
ROLE_BY_KIND = {
    "microscope": "Measuring microscope",
    "comparator": "Coordinate comparator",
    "right_angle_master": "Right-angle master",
}


@dataclass(frozen=True)
class LabIdentity:
    """The issuing laboratory as its settings stand (app.laboratory; the route passes it
    in)."""

    name: str
    address: str
    public_base_url: str
    country: str = "ZZ"
    # The admin confirmed that a loopback public base URL is meant (app.laboratory).
    loopback_confirmed: bool = False
    accreditation: str = ""

    def verify_url(self, number: str, code: str | None = None) -> str:
        """The public verify page of ``number``; with its code, the page that also shows
        what the certificate certifies."""
        url = f"{self.public_base_url.rstrip('/')}/verify/{number}"
        return f"{url}?code={code}" if code else url


def _logo_data_uri(db: Session) -> str | None:
    logo = logo_of(db)
    if logo is None:
        return None
    data, media_type = logo
    return f"data:{media_type};base64,{base64.b64encode(data).decode()}"


def _mm(value: float) -> str:
    """Plain decimals, never ``5e-05``: a certificate is read by people (0.000 05)."""
    return plain(value)


def _constant(kind: str, calibration: InstrumentCalibration) -> str | None:
    if kind == "microscope" and calibration.division_mm is not None:
        u = f", u(k) = {_mm(calibration.division_u_mm)} mm" if calibration.division_u_mm else ""
        return f"k = {_mm(calibration.division_mm)} mm per division{u}"
    if kind == "comparator" and calibration.coordinate_u_mm is not None:
        return f"u = {_mm(calibration.coordinate_u_mm)} mm per coordinate"
    if kind == "right_angle_master" and calibration.deviation_arcsec is not None:
        u_master = calibration.deviation_u_arcsec or 0.0
        return f"certified deviation {calibration.deviation_arcsec:+.1f}″, u = {u_master:.1f}″"
    return None


def _used(
    instrument: Instrument, calibration: InstrumentCalibration, performed_on: dt.date
) -> InstrumentUsed:
    # The session names the calibration in force when it was performed, so a later
    # recalibration changes nothing here. A session migrated from before the history
    # began names the calibration the instrument then had: if that does not cover the
    # measurement, the certificate would state the wrong traceability, so it refuses.
    if not calibration.calibrated_on <= performed_on <= calibration.due_on:
        raise Conflict(
            f"{instrument.name} (serial {instrument.serial}) is recorded as calibrated on "
            f"{calibration.calibrated_on.isoformat()} under {calibration.certificate_number}, "
            f"due {calibration.due_on.isoformat()}; that calibration does not cover the "
            f"measurement of {performed_on.isoformat()}, so the certificate cannot state "
            "its traceability."
        )
    return InstrumentUsed(
        role=ROLE_BY_KIND.get(instrument.kind, instrument.kind),
        name=instrument.name,
        manufacturer=instrument.manufacturer,
        serial=instrument.serial,
        certificate_number=calibration.certificate_number,
        calibrated_on=calibration.calibrated_on,
        due_on=calibration.due_on,
        constant=_constant(instrument.kind, calibration),
    )


def instruments_used(db: Session, session: CalibrationSession) -> list[InstrumentUsed]:
    """The instruments of the session with the calibrations it names."""
    pairs = [(session.instrument_id, session.instrument_calibration_id)]
    if session.master_id is not None and session.master_calibration_id is not None:
        pairs.append((session.master_id, session.master_calibration_id))
    used = []
    for instrument_id, calibration_id in pairs:
        instrument = db.get(Instrument, instrument_id)
        calibration = db.get(InstrumentCalibration, calibration_id)
        assert instrument is not None and calibration is not None, "foreign keys"
        used.append(_used(instrument, calibration, session.performed_on))
    return used


def _customer(db: Session, camera: CameraBody, lab: LabIdentity) -> Party:
    """The customer on the certificate (ISO/IEC 17025 §7.8.2.1 e): the camera's owner, or
    the laboratory itself for a camera of its own."""
    customer = db.get(Customer, camera.customer_id) if camera.customer_id else None
    if customer is None:
        return Party(name=lab.name, address=lab.address, country=lab.country, email=None)
    return Party(name=customer.name, address=customer.address, email=customer.contact_email)


def _item(camera: CameraBody) -> Item:
    return Item(
        description=f"Aerial mapping camera {camera.make} {camera.model}",
        make=camera.make,
        model=camera.model,
        serial=camera.serial,
        lens_make=camera.lens_make,
        lens_model=camera.lens_model,
        lens_serial=camera.lens_serial,
        calibrated_focal_length_mm=camera.calibrated_focal_length_mm,
        format_width_mm=camera.format_width_mm,
        format_height_mm=camera.format_height_mm,
        fiducial_layout=camera.fiducial_layout,
        fiducial_distance_mm=camera.fiducial_distance_mm,
    )


def _plates(session: CalibrationSession) -> list[str]:
    plates = []
    if session.negative_plate_id:
        plates.append(f"negative (flash) plate {session.negative_plate_id}")
    if session.positive_plate_id:
        plates.append(f"positive (contact) plate {session.positive_plate_id}")
    return plates


def _recalibration(session: CalibrationSession) -> Recalibration | None:
    # ISO/IEC 17025 §7.8.4.3: a recalibration date only when agreed with the customer.
    months = session.recalibration_interval_months
    if not session.recalibration_requested or not months:
        return None
    return Recalibration(interval_months=months, due_on=add_months(session.performed_on, months))


# Without 0/O and 1/I/L, so that a code read off paper is typed right.
CODE_ALPHABET = "23456789ABCDEFGHJKMNPQRSTUVWXYZ"
CODE_LENGTH = 12


def new_verification_code() -> str:
    """A random code (about 59 bits) for the certificate's public verify link."""
    return "".join(secrets.choice(CODE_ALPHABET) for _ in range(CODE_LENGTH))


def build_content(
    db: Session,
    *,
    session: CalibrationSession,
    result: Result,
    authorizer: Principal,
    lab: LabIdentity,
    number: str,
    base_number: str,
    revision: int,
    issued_at: dt.datetime,
    instruments: list[InstrumentUsed],
    supersedes: Supersession | None,
) -> CertificateContent:
    code = new_verification_code()
    camera = db.get(CameraBody, session.camera_id)
    spec = db.get(Specification, session.specification_id)
    performer = db.get(User, session.performed_by_id)
    assert camera is not None and spec is not None and performer is not None
    detail = read_record(result.detail)
    return CertificateContent(
        number=number,
        base_number=base_number,
        revision=revision,
        lab=Party(
            name=lab.name,
            address=lab.address,
            country=lab.country,
            accreditation=lab.accreditation or None,
        ),
        lab_logo=_logo_data_uri(db),
        customer=_customer(db, camera, lab),
        item=_item(camera),
        method=session.method,
        method_text=METHOD_TEXT[session.method],
        procedure_text=METHOD_PROCEDURE[session.method],
        plates=_plates(session),
        received_on=session.received_on or camera.received_on,
        calibrated_on=session.performed_on,
        issued_on=issued_at.astimezone(dt.UTC).date(),
        issued_at=issued_at,
        temperature_c=session.temperature_c,
        humidity_pct=session.humidity_pct,
        instruments=instruments,
        results=results_from(
            detail,
            theta_rad=result.theta_rad,
            expanded_uncertainty_rad=result.expanded_uncertainty_rad,
        ),
        conformity=conformity_from(detail, spec.name, spec.description),
        recalibration=_recalibration(session),
        performed_by=Person(user_id=performer.id, name=performer.name, email=performer.email),
        authorized_by=Person(
            user_id=authorizer.user_id, name=authorizer.name, email=authorizer.email
        ),
        authorisation=Authorisation(
            name=authorizer.name, role=authorizer.role.value, approved_at=issued_at
        ),
        supersedes=supersedes,
        verify_url=lab.verify_url(number, code),
        verification_code=code,
        provenance=Provenance(
            session_reference=session.reference,
            result_id=result.id,
            result_sequence=result.sequence,
            algorithm_version=result.algorithm_version,
            inputs_sha256=result.inputs_sha256,
            software=SOFTWARE,
            software_version=__version__,
        ),
        statements=[ONLY_THIS_ITEM, FULL_REPRODUCTION, TRACEABILITY_STATEMENT],
        fiducial=fiducial_from(detail, camera.fiducial_numbering),
        as_found=as_found_from(detail, spec.name, spec.description, camera.fiducial_numbering),
    )
