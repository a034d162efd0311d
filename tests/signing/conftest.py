"""Keys for the signing tests: one self-signed lab key and one CA-issued key, each made
once per run (an RSA-3072 key takes a while to make and to load), and the API tests'
running app (``lab``)."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

import pytest
from cryptography import x509
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.asymmetric import rsa
from cryptography.x509.oid import NameOID

from app.signing.credentials import Credentials, make_self_signed
from app.signing.signer import LabSigner
from tests.api.conftest import lab, sqlite_lab

__all__ = ["lab", "sqlite_lab"]

NOW = dt.datetime.now(dt.UTC)


@dataclass(frozen=True)
class CaIssued:
    ca: x509.Certificate
    credentials: Credentials


def _name(common_name: str) -> x509.Name:
    return x509.Name(
        [
            x509.NameAttribute(NameOID.COMMON_NAME, common_name),
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "Aerial Camera Calibration Lab"),
        ]
    )


def ca_issued_credentials(
    *, bits: int = 2048, valid_from: dt.datetime | None = None, valid_days: int = 365
) -> CaIssued:
    """A CA and a signing certificate it issued, as a lab with a CA gets them."""
    ca_key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    ca_name = _name("Test Calibration CA")
    ca = (
        x509.CertificateBuilder()
        .subject_name(ca_name)
        .issuer_name(ca_name)
        .public_key(ca_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(NOW - dt.timedelta(days=100))
        .not_valid_after(NOW + dt.timedelta(days=3650))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=False,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=True,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .sign(ca_key, hashes.SHA256())
    )
    key = rsa.generate_private_key(public_exponent=65537, key_size=bits)
    start = valid_from or NOW - dt.timedelta(hours=1)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(_name("Lab document signing (CA-issued)"))
        .issuer_name(ca_name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(start + dt.timedelta(days=valid_days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .sign(ca_key, hashes.SHA256())
    )
    return CaIssued(ca=ca, credentials=Credentials(key, certificate, (ca,)))


@pytest.fixture(scope="session")
def lab_credentials() -> Credentials:
    return make_self_signed(
        "Aerial Camera Calibration Lab signing key",
        "Aerial Camera Calibration Lab",
        "DE",
        valid_from=NOW - dt.timedelta(minutes=5),
        valid_days=365,
    )


@pytest.fixture(scope="session")
def signer(lab_credentials: Credentials) -> LabSigner:
    return LabSigner(
        key_id=1,
        name="Aerial Camera Calibration Lab signing key",
        private_key=lab_credentials.private_key,
        certificate=lab_credentials.certificate,
    )


@pytest.fixture(scope="session")
def ca_issued() -> CaIssued:
    return ca_issued_credentials()
