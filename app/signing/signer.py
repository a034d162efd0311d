"""The lab's signer at a moment: the newest current key, with its private key from the key
directory. The issuing path asks for it before it renders anything, so a lab without a
usable key is told why instead of getting half a certificate."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

from cryptography import x509
from sqlalchemy.orm import Session

from app.signing.credentials import SigningPrivateKey, load_certificate, load_chain
from app.signing.errors import NoSigningKey, SigningKeyRefused
from app.signing.keyfiles import KeyRing
from app.signing.queries import list_keys, signing_key_at, state_text


@dataclass(frozen=True)
class LabSigner:
    key_id: int
    name: str
    private_key: SigningPrivateKey
    certificate: x509.Certificate
    chain: tuple[x509.Certificate, ...] = ()

    def refuse_unless_valid_at(self, at: dt.datetime) -> None:
        """A signature must fall inside the certificate's validity: an expired key (or
        one not valid yet) does not sign, however long this signer was held."""
        if at < self.certificate.not_valid_before_utc:
            raise SigningKeyRefused(
                f"Signing key {self.key_id} ({self.name}) is valid only from "
                f"{self.certificate.not_valid_before_utc:%Y-%m-%d %H:%M} UTC."
            )
        if at >= self.certificate.not_valid_after_utc:
            raise SigningKeyRefused(
                f"Signing key {self.key_id} ({self.name}) expired on "
                f"{self.certificate.not_valid_after_utc:%Y-%m-%d}; it signs nothing more."
            )


def _none_current(db: Session, at: dt.datetime) -> NoSigningKey:
    keys = list_keys(db)
    if not keys:
        return NoSigningKey(
            "The laboratory has no signing key, so no certificate can be issued. An admin "
            "makes one on the Signing keys page (/signing-keys), or with `camcal keys create "
            "--name NAME`, or imports the lab's own (`camcal keys import FILE.p12`)."
        )
    states = "; ".join(f"key {k.id} ({k.name}) {state_text(k, at)}" for k in keys)
    return NoSigningKey(
        f"No signing key is current, so no certificate can be issued ({states}). An admin "
        "creates or imports a new one with `camcal keys`."
    )


def lab_signer(db: Session, ring: KeyRing, at: dt.datetime) -> LabSigner:
    """The signer for a certificate issued at ``at``: the newest key current then, whose
    private key file is in the key directory. Raises :class:`NoSigningKey` (409) saying
    why when there is none; it never falls back to an older key."""
    key = signing_key_at(db, at)
    if key is None:
        raise _none_current(db, at)
    loaded = ring.key_for(key.public_key_sha256)
    if loaded is None:
        raise NoSigningKey(
            f"Signing key {key.id} ({key.name}) is the one to sign with, but "
            f"{ring.why_missing(key.public_key_sha256)}; no certificate can be issued until "
            "its file is back or the key is retired."
        )
    return LabSigner(
        key_id=key.id,
        name=key.name,
        private_key=loaded.private_key,
        certificate=load_certificate(key.certificate_pem),
        chain=load_chain(key.chain_pem),
    )
