"""The method pages' link walk issues a real certificate, with the certificate tests' helpers."""

from __future__ import annotations

from tests.certificates.conftest import lab, sqlite_lab

__all__ = ["lab", "sqlite_lab"]
