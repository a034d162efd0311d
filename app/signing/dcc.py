"""Signing the DCC: an enveloped XML-DSig signature (signxml) over the whole document
(``Reference URI=""``, the enveloped-signature transform, C14N 1.1, SHA-256), with the
lab's certificate chain in ``ds:KeyInfo/ds:X509Data``, in the slot the DCC 3.2 schema
provides for it: ``ds:Signature``, the last child of the root.

The signed document is the unsigned one, byte for byte, with the signature inserted
before the root's end tag; nothing else is re-serialised. Those bytes are final: they are
what the PDF carries as its attachment and what is stored and hashed. Re-indenting or
re-encoding them afterwards breaks the digest. Checking the result against the DCC
schema is the caller's (``app.certificates.formats.dcc.validation``), since the schemas
live there.
"""

from __future__ import annotations

import datetime as dt

from lxml import etree
from signxml.algorithms import DigestAlgorithm, SignatureConstructionMethod, SignatureMethod
from signxml.exceptions import InvalidInput, InvalidSignature
from signxml.signer import XMLSigner
from signxml.verifier import SignatureConfiguration, XMLVerifier

from app.signing.credentials import certificate_pem
from app.signing.errors import SigningFailed
from app.signing.signer import LabSigner

DS_NS = "http://www.w3.org/2000/09/xmldsig#"
SIGNATURE_TAG = f"{{{DS_NS}}}Signature"


def safe_parser() -> etree.XMLParser:
    """No entities expanded, no DTD or network fetched, no billion laughs."""
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)


def _end_tag(root: etree._Element) -> bytes:
    local = etree.QName(root).localname
    return (f"</{root.prefix}:{local}>" if root.prefix else f"</{local}>").encode("utf-8")


def one_reference_at(moment: dt.datetime) -> SignatureConfiguration:
    """One reference expected; the certificate's validity checked at ``moment``."""
    return SignatureConfiguration(expect_references=1, verification_time=moment)


def sign_dcc(xml: bytes, signer: LabSigner, *, at: dt.datetime | None = None) -> bytes:
    """The DCC with the lab's enveloped signature as the root's last child."""
    at = at or dt.datetime.now(dt.UTC)
    signer.refuse_unless_valid_at(at)
    try:
        root = etree.fromstring(xml, parser=safe_parser())
    except etree.XMLSyntaxError as exc:
        raise SigningFailed(f"The DCC to sign is not well-formed XML ({exc}).") from exc
    if any(True for _ in root.iter(SIGNATURE_TAG)):
        raise SigningFailed("The DCC is signed already; a certificate is signed once.")
    signed_root = XMLSigner(
        method=SignatureConstructionMethod.enveloped,
        signature_algorithm=SignatureMethod.RSA_SHA256,
        digest_algorithm=DigestAlgorithm.SHA256,
    ).sign(
        root,
        key=signer.private_key,
        cert=[certificate_pem(c) for c in (signer.certificate, *signer.chain)],
    )
    signature = signed_root[-1]
    assert signature.tag == SIGNATURE_TAG, "signxml puts an enveloped signature last"
    end_tag = _end_tag(root)
    insert_at = xml.rindex(end_tag)
    signature_xml: bytes = etree.tostring(signature, with_tail=False)
    signed = xml[:insert_at] + signature_xml + xml[insert_at:]
    try:
        XMLVerifier().verify(
            signed, x509_cert=signer.certificate, expect_config=one_reference_at(at)
        )
    except (InvalidSignature, InvalidInput) as exc:
        raise SigningFailed(f"The signed DCC does not verify ({exc}); nothing was issued.") from exc
    return signed
