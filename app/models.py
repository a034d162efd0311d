"""Every ORM model, imported once so that the metadata is complete (Alembic, tests)."""

from app.audit.models import AuditEvent
from app.auth.models import ApiToken, InstanceSecret, LoginAttempt, User, WebSession
from app.cameras.models import CameraBody
from app.certificates.models import (
    Certificate,
    CertificateCounter,
    CertificateStatusChange,
    SessionCorrection,
    SessionReview,
)
from app.customers.models import Customer
from app.db import Base
from app.horizon.models.cameras import (
    HorizonCamera,
    HorizonCameraRevision,
    HorizonMountCalibration,
    HorizonMountExposure,
    HorizonMountPoint,
)
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
    HorizonReductionCamera,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.models.imports import HorizonImportJob
from app.horizon.models.reduction_jobs import HorizonReductionJob
from app.horizon.models.reviews import HorizonFlightReport, HorizonMountAcceptance
from app.idempotency.models import IdempotencyRecord
from app.instruments.models import Instrument, InstrumentCalibration, InstrumentCalibrationFile
from app.laboratory.models import Laboratory
from app.sessions.models import CalibrationSession, Reading, ReadingSet, Result
from app.setup.models import SetupToken
from app.signing.models import SigningKey, SigningKeyRetirement
from app.specifications.models import Specification

__all__ = [
    "ApiToken",
    "AuditEvent",
    "Base",
    "CalibrationSession",
    "CameraBody",
    "Certificate",
    "CertificateCounter",
    "CertificateStatusChange",
    "Customer",
    "HorizonCamera",
    "HorizonCameraResult",
    "HorizonCameraRevision",
    "HorizonExposure",
    "HorizonFlight",
    "HorizonFlightReport",
    "HorizonImportJob",
    "HorizonMountAcceptance",
    "HorizonMountCalibration",
    "HorizonMountExposure",
    "HorizonMountPoint",
    "HorizonPoint",
    "HorizonReduction",
    "HorizonReductionCamera",
    "HorizonReductionJob",
    "HorizonResult",
    "HorizonResultWarning",
    "IdempotencyRecord",
    "InstanceSecret",
    "Instrument",
    "InstrumentCalibration",
    "InstrumentCalibrationFile",
    "Laboratory",
    "LoginAttempt",
    "Reading",
    "ReadingSet",
    "Result",
    "SessionCorrection",
    "SessionReview",
    "SetupToken",
    "SigningKey",
    "SigningKeyRetirement",
    "Specification",
    "User",
    "WebSession",
]
