"""Key pairs and X.509 certificates: making the lab's self-signed one, reading a PKCS#12
file, and the fingerprints that pair a key file, a database record and a signature.

The lab's keys are RSA: camcal makes RSA-3072 keys and imports RSA keys of at least 2048
bits. Not ECDSA: ECDSA in PDF signatures is defined on top of PDF 2.0 (ISO/TS 32002), and
pyHanko declares that by marking the file as PDF 2.0, which a PDF/A-3 file (PDF 1.7) must
not be. Loading an RSA-3072 key costs about a second of CPU here (its consistency checks),
so a key is loaded once per process (``app.signing.keyfiles.KeyRing``).
"""

from __future__ import annotations

import datetime as dt
import hashlib
from dataclasses import dataclass

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec, rsa
from cryptography.hazmat.primitives.asymmetric.types import CertificatePublicKeyTypes
from cryptography.hazmat.primitives.serialization import pkcs12
from cryptography.x509.oid import NameOID

from app.errors import InvalidInput

SigningPrivateKey = rsa.RSAPrivateKey
SUPPORTED_KEYS = "an RSA key of at least 2048 bits"
MIN_RSA_BITS = 2048
NEW_KEY_BITS = 3072
# ISO 3166-1's user-assigned code, which the settings use for "not stated": left out of a
# certificate's subject rather than certified.
UNSTATED_COUNTRY = "ZZ"


@dataclass(frozen=True)
class Credentials:
    """A private key with its certificate and the rest of the certificate's chain."""

    private_key: SigningPrivateKey
    certificate: x509.Certificate
    chain: tuple[x509.Certificate, ...] = ()


def certificate_sha256(certificate: x509.Certificate) -> str:
    return hashlib.sha256(certificate.public_bytes(serialization.Encoding.DER)).hexdigest()


def public_key_sha256(public_key: CertificatePublicKeyTypes) -> str:
    der = public_key.public_bytes(
        serialization.Encoding.DER, serialization.PublicFormat.SubjectPublicKeyInfo
    )
    return hashlib.sha256(der).hexdigest()


def certificate_pem(certificate: x509.Certificate) -> str:
    return certificate.public_bytes(serialization.Encoding.PEM).decode("ascii")


def chain_pem(chain: tuple[x509.Certificate, ...]) -> str:
    return "".join(certificate_pem(c) for c in chain)


def load_certificate(pem: str) -> x509.Certificate:
    return x509.load_pem_x509_certificate(pem.encode("ascii"))


def load_chain(pem: str) -> tuple[x509.Certificate, ...]:
    return tuple(x509.load_pem_x509_certificates(pem.encode("ascii"))) if pem.strip() else ()


def private_key_pem(key: SigningPrivateKey) -> bytes:
    """PKCS#8 PEM without a passphrase: the key file's permissions protect it, and the
    service must read it unattended."""
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


def signing_key_problem(key: object) -> str | None:
    """Why this key cannot be the lab's signing key, or None."""
    if isinstance(key, rsa.RSAPrivateKey):
        if key.key_size < MIN_RSA_BITS:
            return f"an RSA key of {key.key_size} bits is too short; camcal needs {SUPPORTED_KEYS}"
        return None
    if isinstance(key, ec.EllipticCurvePrivateKey):
        return (
            f"camcal needs {SUPPORTED_KEYS}, not ECDSA: a PDF signed with ECDSA is marked as "
            "PDF 2.0 and so is no longer PDF/A-3"
        )
    return f"camcal needs {SUPPORTED_KEYS}, not a {type(key).__name__.lstrip('_')}"


def _may_sign_documents(certificate: x509.Certificate) -> bool:
    try:
        usage = certificate.extensions.get_extension_for_class(x509.KeyUsage).value
    except x509.ExtensionNotFound:
        return True
    return usage.digital_signature or usage.content_commitment


def make_self_signed(
    name: str, organisation: str, country: str, *, valid_from: dt.datetime, valid_days: int
) -> Credentials:
    """A new RSA-3072 key and a certificate for it signed by itself, for a lab without a CA.

    The subject is ``CN=name, O=organisation[, C=country]``. The certificate is its own
    root (CA, path length 0: it can certify nothing below itself but end entities), so
    that a customer can trust it in the tools that want a trust anchor, such as
    poppler's NSS database (docs/signatures.md); its key signs documents
    (digitalSignature, nonRepudiation)."""
    key = rsa.generate_private_key(public_exponent=65537, key_size=NEW_KEY_BITS)
    attributes = [
        x509.NameAttribute(NameOID.COMMON_NAME, name),
        x509.NameAttribute(NameOID.ORGANIZATION_NAME, organisation),
    ]
    if country and country != UNSTATED_COUNTRY:
        attributes.append(x509.NameAttribute(NameOID.COUNTRY_NAME, country))
    subject = x509.Name(attributes)
    start = valid_from.astimezone(dt.UTC).replace(microsecond=0)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(start + dt.timedelta(days=valid_days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                content_commitment=True,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=False,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    return Credentials(private_key=key, certificate=certificate)


def read_pkcs12(data: bytes, passphrase: str, *, now: dt.datetime) -> Credentials:
    """The key, its certificate and the chain from a PKCS#12 file, checked: the key is
    one camcal can sign with, the certificate is its own, allows signing documents and
    has not expired."""
    try:
        key, certificate, others = pkcs12.load_key_and_certificates(
            data, passphrase.encode("utf-8") if passphrase else None
        )
    except ValueError:
        raise InvalidInput.on(
            "file",
            "pkcs12",
            "The file is not a PKCS#12 file, or the passphrase is wrong.",
        ) from None
    if key is None or certificate is None:
        raise InvalidInput.on(
            "file",
            "pkcs12_content",
            "The PKCS#12 file must hold a private key and its certificate.",
        )
    problem = signing_key_problem(key)
    if problem:
        raise InvalidInput.on("file", "key_type", f"The key in the file: {problem}.")
    assert isinstance(key, SigningPrivateKey)
    if public_key_sha256(key.public_key()) != public_key_sha256(certificate.public_key()):
        raise InvalidInput.on(
            "file", "key_matches_certificate", "The certificate in the file is not the key's own."
        )
    if not _may_sign_documents(certificate):
        raise InvalidInput.on(
            "file",
            "key_usage",
            "The certificate's key usage allows neither digitalSignature nor nonRepudiation.",
        )
    if certificate.not_valid_after_utc <= now:
        raise InvalidInput.on(
            "file",
            "expired",
            f"The certificate expired on {certificate.not_valid_after_utc.isoformat()}.",
        )
    return Credentials(private_key=key, certificate=certificate, chain=tuple(others))


def subject_text(name: x509.Name) -> str:
    return name.rfc4514_string()


def common_name(certificate: x509.Certificate) -> str:
    names = certificate.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    value = names[0].value if names else certificate.subject.rfc4514_string()
    return value if isinstance(value, str) else value.decode("utf-8", "replace")
