"""The DCC's enveloped signature, checked with the customer's command (xmlsec1) and the
shipped schemas, on real DCCs rendered by app.certificates."""

from __future__ import annotations

import datetime as dt
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from app.signing.credentials import certificate_pem, make_self_signed
from app.signing.dcc import DS_NS, sign_dcc
from app.signing.errors import SigningFailed, SigningKeyRefused
from app.signing.signer import LabSigner
from tests.signing.conftest import NOW, CaIssued
from tests.signing.forms import (
    DCC_NS,
    dcc_schema,
    one_byte_changed,
    render_dcc,
    run,
    sample_content,
    validate_dcc,
    write,
)

XMLSEC_VERIFY = ["xmlsec1", "--verify", "--enabled-key-data", "x509"]
XMLSEC_VERIFY_SELF_SIGNED = [*XMLSEC_VERIFY, "--insecure"]
DS = f"{{{DS_NS}}}"
KINDS = {
    "first issue": {},
    "amendment with recalibration": {"amendment": True, "recalibration": True},
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_xmlsec1_accepts_the_signed_dcc_and_it_still_validates(
    kind: str, signer: LabSigner, tmp_path: Path
) -> None:

    unsigned = render_dcc(sample_content(**KINDS[kind]))
    signed = sign_dcc(unsigned, signer)

    done = run(XMLSEC_VERIFY_SELF_SIGNED, write(tmp_path, "dcc.xml", signed))
    assert done.returncode == 0, done.stderr
    assert done.stderr.startswith("OK")
    dcc_schema().validate(signed.decode("utf-8"))
    validate_dcc(signed)


def test_the_signature_fills_the_schemas_slot_over_the_whole_document(signer: LabSigner) -> None:

    unsigned = render_dcc(sample_content())
    signed = sign_dcc(unsigned, signer)
    root = ET.fromstring(signed)
    assert root.tag == f"{{{DCC_NS}}}digitalCalibrationCertificate"
    assert root[-1].tag == f"{DS}Signature"
    assert len(root.findall(f".//{DS}Signature")) == 1
    references = root[-1].findall(f"{DS}SignedInfo/{DS}Reference")
    assert [r.get("URI") for r in references] == [""]
    transforms = [t.get("Algorithm") for t in references[0].iter(f"{DS}Transform")]
    assert "http://www.w3.org/2000/09/xmldsig#enveloped-signature" in transforms
    assert root[-1].find(f"{DS}KeyInfo/{DS}X509Data/{DS}X509Certificate") is not None

    # The unsigned bytes are kept exactly: the signature is inserted, nothing re-serialised.
    start = signed.index(b"<ds:Signature")
    end = signed.index(b"</ds:Signature>") + len(b"</ds:Signature>")
    assert signed[:start] + signed[end:] == unsigned


@pytest.mark.parametrize(
    "where",
    ["in the results", "in the signature value", "in the digest value"],
)
def test_xmlsec1_refuses_the_dcc_after_a_one_byte_change(
    where: str, signer: LabSigner, tmp_path: Path
) -> None:

    signed = sign_dcc(render_dcc(sample_content()), signer)
    anchor = {
        "in the results": b"<si:value>",
        "in the signature value": b"<ds:SignatureValue>",
        "in the digest value": b"<ds:DigestValue>",
    }[where]
    tampered = one_byte_changed(signed, signed.index(anchor) + len(anchor) + 2)
    assert tampered != signed

    done = run(XMLSEC_VERIFY_SELF_SIGNED, write(tmp_path, "dcc.xml", tampered))
    assert done.returncode != 0
    assert "FAIL" in done.stderr


def test_a_ca_issued_key_verifies_against_the_ca_without_insecure(
    ca_issued: CaIssued, tmp_path: Path
) -> None:

    credentials = ca_issued.credentials
    signer = LabSigner(
        2, "CA-issued", credentials.private_key, credentials.certificate, credentials.chain
    )
    signed = sign_dcc(render_dcc(sample_content()), signer)
    ca = tmp_path / "ca.pem"
    ca.write_text(certificate_pem(ca_issued.ca))

    trusted = [*XMLSEC_VERIFY, "--trusted-pem", str(ca)]
    done = run(trusted, write(tmp_path, "dcc.xml", signed))
    assert done.returncode == 0, done.stderr
    # Without the CA (and without --insecure) the lab's certificate is not trusted.
    untrusted = run(XMLSEC_VERIFY, write(tmp_path, "dcc.xml", signed))
    assert untrusted.returncode != 0


def test_a_dcc_is_signed_once(signer: LabSigner) -> None:

    signed = sign_dcc(render_dcc(sample_content()), signer)
    with pytest.raises(SigningFailed, match="signed already"):
        sign_dcc(signed, signer)


def test_an_expired_key_does_not_sign_the_dcc(signer: LabSigner) -> None:

    later = signer.certificate.not_valid_after_utc
    with pytest.raises(SigningKeyRefused, match="expired"):
        sign_dcc(render_dcc(sample_content()), signer, at=later)
    assert later > NOW


def test_xmlsec1_trusting_the_labs_certificate_names_the_signer(
    signer: LabSigner, ca_issued: CaIssued, tmp_path: Path
) -> None:
    # The stronger check of docs/signatures.md: --insecure proves the document is intact,
    # trusting the lab's published certificate proves the lab signed it.
    signed = write(tmp_path, "dcc.xml", sign_dcc(render_dcc(sample_content()), signer))
    lab = tmp_path / "lab-signing-key.pem"
    lab.write_text(certificate_pem(signer.certificate))
    done = run([*XMLSEC_VERIFY, "--trusted-pem", str(lab)], signed)
    assert done.returncode == 0, done.stderr
    other = tmp_path / "someone-else.pem"
    other.write_text(certificate_pem(ca_issued.ca))
    assert run([*XMLSEC_VERIFY, "--trusted-pem", str(other)], signed).returncode != 0


def test_years_later_xmlsec1_checks_at_the_issue_time(tmp_path: Path) -> None:
    # A certificate outlives the lab's key: once the key's certificate has expired,
    # xmlsec1 checks it at the issue time the DCC states (docs/signatures.md).
    issued_at = NOW - dt.timedelta(days=8)
    credentials = make_self_signed(
        "Old lab key", "Lab", "DE", valid_from=NOW - dt.timedelta(days=10), valid_days=5
    )
    old = LabSigner(3, "Old lab key", credentials.private_key, credentials.certificate)
    signed = write(tmp_path, "dcc.xml", sign_dcc(render_dcc(sample_content()), old, at=issued_at))
    lab = tmp_path / "lab-signing-key.pem"
    lab.write_text(certificate_pem(old.certificate))
    trusted = [*XMLSEC_VERIFY, "--trusted-pem", str(lab)]
    assert run(trusted, signed).returncode != 0  # expired today
    at_issue = [*trusted, "--verification-gmt-time", f"{issued_at:%Y-%m-%d %H:%M:%S}"]
    done = run(at_issue, signed)
    assert done.returncode == 0, done.stderr
