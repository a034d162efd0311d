"""The writes of certificates and reviews, one module per use case (CONVENTIONS.md, Domain
shape). Services flush; the request commits, so an approval whose certificate cannot be
produced leaves the session submitted. An issued certificate is never changed: an
amendment is a new revision and a revocation a status row."""
