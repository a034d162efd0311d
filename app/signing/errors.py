"""What goes wrong with signing, as domain errors: each says why, and what to do."""

from __future__ import annotations

from app.errors import Conflict, DomainError


class NoSigningKey(Conflict):
    """Nothing may sign now: no key, or only retired, expired or unreadable ones. The
    issuing path raises it, so an approval is refused with a reason instead of a 500."""

    slug = "no-signing-key"
    title = "The laboratory has no signing key that may sign now"


class SigningKeyRefused(Conflict):
    """A key was offered for signing that must not sign (expired, or not yet valid)."""

    slug = "signing-key-refused"
    title = "This signing key may not sign"


class SigningFailed(DomainError):
    """The signature came out wrong or the stamp's font is missing: a fault of this
    installation, never of the request; nothing is issued."""

    status = 500
    slug = "signing-failed"
    title = "The certificate could not be signed"
