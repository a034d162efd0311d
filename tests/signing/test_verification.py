"""Verifying uploaded PDFs and DCCs against the lab's stored certificates, on a real
database: who signed, whether the key was current at issue, and what failed when a file
was tampered with."""

from __future__ import annotations

import datetime as dt
import io
from collections.abc import Iterator
from pathlib import Path

import pytest
from pyhanko.pdf_utils import generic
from pyhanko.pdf_utils.incremental_writer import IncrementalPdfFileWriter

from app.db import Database
from app.signing.dcc import sign_dcc
from app.signing.keyfiles import KeyRing
from app.signing.queries import KeyState
from app.signing.service import create_key, retire_key
from app.signing.signer import LabSigner, lab_signer
from app.signing.verification import Failure, SignatureCheck, verify_dcc, verify_pdf
from tests.conftest import DatabaseUnderTest
from tests.signing.forms import (
    hex_digit_changed,
    one_byte_changed,
    render_dcc,
    sample_content,
    signature_value_offset,
    signed_forms,
)


@pytest.fixture
def registered(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[tuple[Database, LabSigner]]:
    """A database with one lab key, and that key's signer."""
    handle = Database(database.url)
    key_dir = tmp_path / "keys"
    with handle.transaction() as db:
        create_key(
            db,
            None,
            name="Lab key",
            organisation="Lab",
            country="ZZ",
            key_dir=key_dir,
            valid_days=90,
        )
    with handle.transaction(write=False) as db:
        signer = lab_signer(db, KeyRing(key_dir), dt.datetime.now(dt.UTC))
    yield handle, signer
    handle.dispose()


def test_a_signed_certificate_names_its_key_and_verifies(
    registered: tuple[Database, LabSigner],
) -> None:
    handle, signer = registered
    forms = signed_forms(signer)
    issued_at = dt.datetime.now(dt.UTC)
    with handle.transaction(write=False) as db:
        for check in (
            verify_pdf(db, forms.pdf, issued_at=issued_at),
            verify_dcc(db, forms.xml, issued_at=issued_at),
        ):
            assert check.valid, check.problems
            assert check.key_id == signer.key_id and check.key_name == "Lab key"
            assert check.current_at_issue is True
            assert check.signer_subject == "O=Lab,CN=Lab key"
        pdf = verify_pdf(db, forms.pdf)
    # Without the issue's time the PDF's own signing time is used.
    assert pdf.signed_at is not None and pdf.current_at_issue is True


def test_a_retired_keys_signatures_still_verify_and_say_when_it_was_current(
    registered: tuple[Database, LabSigner],
) -> None:
    handle, signer = registered
    forms = signed_forms(signer)
    issued_at = dt.datetime.now(dt.UTC)
    with handle.transaction() as db:
        retire_key(db, None, signer.key_id, "replaced")
    later = dt.datetime.now(dt.UTC) + dt.timedelta(seconds=1)
    with handle.transaction(write=False) as db:
        at_issue = verify_dcc(db, forms.xml, issued_at=issued_at)
        after = verify_dcc(db, forms.xml, issued_at=later)
    assert at_issue.valid and at_issue.current_at_issue is True
    assert after.valid and after.key_state_at_issue is KeyState.RETIRED


def _failures(check: SignatureCheck) -> list[Failure]:
    return [p.failure for p in check.problems]


def test_a_changed_byte_is_reported_as_what_failed(registered: tuple[Database, LabSigner]) -> None:
    handle, signer = registered
    forms = signed_forms(signer)
    pdf_content = one_byte_changed(forms.pdf, len(forms.pdf) // 3)
    pdf_signature = hex_digit_changed(forms.pdf, signature_value_offset(forms.pdf))
    value = forms.xml.index(b"<si:value>") + len(b"<si:value>")
    dcc_content = one_byte_changed(forms.xml, value)
    signature_value = forms.xml.index(b"<ds:SignatureValue>") + 30
    dcc_signature = one_byte_changed(forms.xml, signature_value)

    with handle.transaction(write=False) as db:
        assert _failures(verify_pdf(db, pdf_content)) == [Failure.DIGEST]
        assert _failures(verify_pdf(db, pdf_signature)) == [Failure.SIGNATURE_VALUE]
        assert _failures(verify_dcc(db, dcc_content)) == [Failure.DIGEST]
        assert _failures(verify_dcc(db, dcc_signature)) == [Failure.SIGNATURE_VALUE]


def test_a_signature_by_another_key_is_an_unknown_signer(
    registered: tuple[Database, LabSigner], signer: LabSigner
) -> None:
    handle, _ = registered
    forms = signed_forms(signer)  # the session's test key, not registered in this database
    with handle.transaction(write=False) as db:
        for check in (verify_pdf(db, forms.pdf), verify_dcc(db, forms.xml)):
            assert _failures(check) == [Failure.UNKNOWN_SIGNER]
            assert check.key_id is None and check.current_at_issue is None
            assert "Aerial Camera Calibration Lab signing key" in (check.signer_subject or "")


def test_an_update_after_signing_is_reported(registered: tuple[Database, LabSigner]) -> None:
    handle, signer = registered
    forms = signed_forms(signer)
    writer = IncrementalPdfFileWriter(io.BytesIO(forms.pdf))
    writer.root["/Lang"] = generic.TextStringObject("fr")
    writer.update_root()
    out = io.BytesIO()
    writer.write(out)
    assert out.getvalue().startswith(forms.pdf) and len(out.getvalue()) > len(forms.pdf)
    with handle.transaction(write=False) as db:
        check = verify_pdf(db, out.getvalue())
    assert _failures(check) == [Failure.MODIFIED_AFTER_SIGNING]
    assert check.key_id == signer.key_id


def test_unsigned_and_unreadable_files(registered: tuple[Database, LabSigner]) -> None:
    handle, signer = registered
    forms = signed_forms(signer)
    with handle.transaction(write=False) as db:
        assert _failures(verify_pdf(db, forms.unsigned_pdf)) == [Failure.UNSIGNED]
        assert _failures(verify_dcc(db, forms.unsigned_xml)) == [Failure.UNSIGNED]
        assert _failures(verify_pdf(db, b"%PDF-1.7 not really")) == [Failure.UNREADABLE]
        assert _failures(verify_dcc(db, b"<not xml")) == [Failure.UNREADABLE]
        # A DCC signature moved off the root no longer covers the document as issued.
        signed = sign_dcc(render_dcc(sample_content()), signer)
        moved = signed.replace(b"<ds:Signature", b"<dcc:x><ds:Signature", 1).replace(
            b"</ds:Signature>", b"</ds:Signature></dcc:x>", 1
        )
        assert Failure.MODIFIED_AFTER_SIGNING in _failures(verify_dcc(db, moved))


def test_a_dcc_signed_with_a_key_expired_since_still_verifies(
    database: DatabaseUnderTest, tmp_path: Path
) -> None:
    handle = Database(database.url)
    key_dir = tmp_path / "keys"
    long_ago = dt.datetime.now(dt.UTC) - dt.timedelta(days=10)
    issued_at = long_ago + dt.timedelta(days=2)
    with handle.transaction() as db:
        create_key(
            db,
            None,
            name="Old key",
            organisation="Lab",
            country="ZZ",
            key_dir=key_dir,
            valid_days=5,
            now=long_ago,
        )
    with handle.transaction(write=False) as db:
        old = lab_signer(db, KeyRing(key_dir), issued_at)
        signed = sign_dcc(render_dcc(sample_content()), old, at=issued_at)
        at_issue = verify_dcc(db, signed, issued_at=issued_at)
        undated = verify_dcc(db, signed)
        later = verify_dcc(db, signed, issued_at=dt.datetime.now(dt.UTC))
    handle.dispose()
    assert at_issue.valid and at_issue.current_at_issue is True
    assert undated.valid and undated.key_id == old.key_id
    # Sound, but the key had expired by then: a certificate "issued" now was not its to sign.
    assert later.valid and later.key_state_at_issue is KeyState.EXPIRED
