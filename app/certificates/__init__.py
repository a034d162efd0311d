"""Certificates: review of submitted sessions, issue, amendment, revocation and the public
verification of what was issued (CONVENTIONS.md, Domain shape)."""
