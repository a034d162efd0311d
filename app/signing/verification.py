"""Checking the signature of an uploaded certificate PDF or DCC: whether it is intact,
which of the lab's keys made it (by the certificates kept in the database for ever), and
whether that key was current when the certificate was issued.

A signature that does not hold up says what failed: the digest (the signed content was
changed), the signature value (the signature itself was changed, or made with another
key than the certificate's), an unknown signer (a sound signature, but by no key of this
lab), or the document was modified after signing (the PDF's signature no longer covers
the whole file, or the DCC's does not cover the whole document). The stored SHA-256 of
the file, which the verify page compares, is a separate check.

The PDF check runs pyHanko's validation, which runs an event loop of its own: call these
from a worker thread (a plain ``def`` route), never from the event loop.
"""

from __future__ import annotations

import base64
import datetime as dt
import enum
import io
from dataclasses import dataclass

from cryptography import x509
from lxml import etree
from pyhanko.pdf_utils.misc import PdfError
from pyhanko.pdf_utils.reader import PdfFileReader
from pyhanko.sign.validation import validate_pdf_signature
from pyhanko.sign.validation.status import SignatureCoverageLevel
from pyhanko_certvalidator import ValidationContext
from signxml.exceptions import InvalidDigest, InvalidSignature, SignXMLException
from signxml.verifier import XMLVerifier
from sqlalchemy.orm import Session

from app.signing.credentials import certificate_sha256, subject_text
from app.signing.dcc import DS_NS, SIGNATURE_TAG, one_reference_at, safe_parser
from app.signing.queries import KeyState, key_by_certificate, key_state
from app.signing.threads import outside_running_loop

ENVELOPED = "http://www.w3.org/2000/09/xmldsig#enveloped-signature"


class Failure(enum.StrEnum):
    UNSIGNED = "unsigned"
    UNREADABLE = "unreadable"
    DIGEST = "digest"
    SIGNATURE_VALUE = "signature_value"
    UNKNOWN_SIGNER = "unknown_signer"
    MODIFIED_AFTER_SIGNING = "modified_after_signing"


@dataclass(frozen=True)
class Problem:
    failure: Failure
    message: str


@dataclass(frozen=True)
class SignatureCheck:
    """What the check of one file found; ``valid`` when nothing failed."""

    form: str
    problems: tuple[Problem, ...]
    signer_subject: str | None = None
    certificate_sha256: str | None = None
    key_id: int | None = None
    key_name: str | None = None
    signed_at: dt.datetime | None = None
    key_state_at_issue: KeyState | None = None

    @property
    def valid(self) -> bool:
        return not self.problems

    @property
    def current_at_issue(self) -> bool | None:
        """Whether the signing key was current when the certificate was issued (None when
        the signer is unknown or the moment is)."""
        if self.key_state_at_issue is None:
            return None
        return self.key_state_at_issue is KeyState.CURRENT

    def failed(self, failure: Failure) -> bool:
        return any(p.failure is failure for p in self.problems)


def _check(
    db: Session,
    form: str,
    certificate: x509.Certificate,
    problems: list[Problem],
    *,
    signed_at: dt.datetime | None,
    issued_at: dt.datetime | None,
) -> SignatureCheck:
    """The check's answer, with the signer looked up among the lab's keys."""
    fingerprint = certificate_sha256(certificate)
    subject = subject_text(certificate.subject)
    key = key_by_certificate(db, fingerprint)
    if key is None:
        problems.append(
            Problem(
                Failure.UNKNOWN_SIGNER,
                f"The signature was made by {subject}, which is not a signing key of this "
                "laboratory.",
            )
        )
    moment = issued_at or signed_at
    return SignatureCheck(
        form=form,
        problems=tuple(problems),
        signer_subject=subject,
        certificate_sha256=fingerprint,
        key_id=key.id if key is not None else None,
        key_name=key.name if key is not None else None,
        signed_at=signed_at,
        key_state_at_issue=key_state(key, moment) if key is not None and moment else None,
    )


def _unreadable(form: str, what: str) -> SignatureCheck:
    return SignatureCheck(form, (Problem(Failure.UNREADABLE, what),))


def _unsigned(form: str) -> SignatureCheck:
    return SignatureCheck(form, (Problem(Failure.UNSIGNED, "The file carries no signature."),))


def verify_pdf(db: Session, data: bytes, *, issued_at: dt.datetime | None = None) -> SignatureCheck:
    """Check the PDF's signature (the first one: an issued certificate carries one)."""
    try:
        reader = PdfFileReader(io.BytesIO(data), strict=False)
        signatures = reader.embedded_signatures
    except (PdfError, ValueError, KeyError, TypeError) as exc:
        return _unreadable("pdf", f"The file cannot be read as a PDF ({exc}).")
    if not signatures:
        return _unsigned("pdf")
    signature = signatures[0]
    try:
        certificate = x509.load_der_x509_certificate(signature.signer_cert.dump())
        signed_at = signature.self_reported_timestamp
        status = outside_running_loop(
            validate_pdf_signature,
            signature,
            signer_validation_context=ValidationContext(
                trust_roots=[signature.signer_cert], moment=signed_at, allow_fetching=False
            ),
            skip_diff=True,
        )
    except (PdfError, ValueError, KeyError, TypeError) as exc:
        return _unreadable("pdf", f"The signature cannot be read ({exc}).")
    problems: list[Problem] = []
    if not status.intact:
        problems.append(
            Problem(
                Failure.DIGEST,
                "The signed bytes do not match the signature's digest: the document was "
                "changed after it was signed.",
            )
        )
    elif not status.valid:
        problems.append(
            Problem(
                Failure.SIGNATURE_VALUE,
                "The signature value does not verify with the signer's certificate.",
            )
        )
    if len(signatures) > 1 or status.coverage is not SignatureCoverageLevel.ENTIRE_FILE:
        problems.append(
            Problem(
                Failure.MODIFIED_AFTER_SIGNING,
                "The document was modified after signing: the signature does not cover "
                "the whole file.",
            )
        )
    return _check(db, "pdf", certificate, problems, signed_at=signed_at, issued_at=issued_at)


def _embedded_certificate(signature: etree._Element) -> x509.Certificate | None:
    text = signature.findtext(f".//{{{DS_NS}}}X509Certificate")
    if not text:
        return None
    try:
        return x509.load_der_x509_certificate(base64.b64decode("".join(text.split())))
    except ValueError:
        return None


def _covers_whole_document(signature: etree._Element) -> bool:
    references = signature.findall(f"{{{DS_NS}}}SignedInfo/{{{DS_NS}}}Reference")
    if len(references) != 1 or references[0].get("URI") != "":
        return False
    transforms = [t.get("Algorithm") for t in references[0].iter(f"{{{DS_NS}}}Transform")]
    return ENVELOPED in transforms and signature.getparent() is signature.getroottree().getroot()


def verify_dcc(db: Session, data: bytes, *, issued_at: dt.datetime | None = None) -> SignatureCheck:
    """Check the DCC's enveloped signature against the certificate it carries."""
    try:
        root = etree.fromstring(data, parser=safe_parser())
    except etree.XMLSyntaxError as exc:
        return _unreadable("dcc", f"The file is not well-formed XML ({exc}).")
    signatures = list(root.iter(SIGNATURE_TAG))
    if not signatures:
        return _unsigned("dcc")
    signature = signatures[0]
    certificate = _embedded_certificate(signature)
    if certificate is None:
        return _unreadable("dcc", "The signature carries no readable X.509 certificate.")
    problems: list[Problem] = []
    # The certificate's validity is not the signature's soundness: a DCC signed years ago
    # with a key whose certificate has expired since is still sound. So signxml checks
    # the certificate at the start of its validity, and whether the key was current at
    # issue is told apart (key_state_at_issue), from the lab's records.
    start = certificate.not_valid_before_utc
    try:
        XMLVerifier().verify(data, x509_cert=certificate, expect_config=one_reference_at(start))
    except InvalidDigest:
        problems.append(
            Problem(
                Failure.DIGEST,
                "The document does not match the signature's digest: it was changed after "
                "it was signed.",
            )
        )
    except InvalidSignature:
        problems.append(
            Problem(
                Failure.SIGNATURE_VALUE,
                "The signature value does not verify with the signer's certificate.",
            )
        )
    except SignXMLException as exc:
        return _unreadable("dcc", f"The signature cannot be read ({exc}).")
    if len(signatures) > 1 or not _covers_whole_document(signature):
        problems.append(
            Problem(
                Failure.MODIFIED_AFTER_SIGNING,
                "The signature does not cover the whole document as it stands: it is not "
                'the one enveloped signature of the root over URI="".',
            )
        )
    return _check(db, "dcc", certificate, problems, signed_at=None, issued_at=issued_at)
