"""The recall tests issue real certificates, with the certificate tests' helpers."""

from __future__ import annotations

from tests.certificates.conftest import lab, sqlite_lab

__all__ = ["lab", "sqlite_lab"]
