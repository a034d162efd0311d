"""The one place settings are read: environment variables prefixed CAMCAL_."""

from __future__ import annotations

import ipaddress
from functools import lru_cache
from pathlib import Path

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict


def proxy_list(value: str) -> str:
    """``value`` as uvicorn's comma-separated list of trusted proxies, refusing anything
    but IP addresses and networks: uvicorn would take a typo for a socket name and so
    silently trust no one, or take ``*`` and trust everyone."""
    entries = [entry.strip() for entry in value.split(",") if entry.strip()]
    for entry in entries:
        try:
            ipaddress.ip_network(entry, strict=False)
        except ValueError:
            raise ValueError(
                f"{entry!r} is not an IP address or network (e.g. 10.0.0.5, 10.0.0.0/24)"
            ) from None
    return ",".join(entries)


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="CAMCAL_", env_file=".env", extra="ignore")

    database_url: str = "sqlite:///./camcal.db"
    # The laboratory's identity as printed on certificates. These are the defaults of the
    # Laboratory page (app/laboratory), for deployments set up without a browser; empty
    # means "not set", and no certificate is issued until name, address and public base
    # URL are set here or there.
    lab_name: str = ""
    lab_address: str = ""
    # ISO 3166-1 alpha-2, for the DCC's core data; "ZZ" (user-assigned) until the lab says.
    lab_country: str = Field(default="ZZ", pattern=r"^[A-Z]{2}$")
    # Where certificates point their verification QR code and link.
    public_base_url: str = ""
    lab_accreditation_body: str = ""
    lab_accreditation_number: str = ""
    # Set behind TLS so the session cookie is only sent over HTTPS.
    secure_cookies: bool = False
    # The reverse proxies (comma-separated addresses or networks) whose X-Forwarded-For and
    # X-Forwarded-Proto are believed; from anyone else those headers are ignored. None by
    # default: uvicorn's own default, 127.0.0.1, would let anyone on the host forge the
    # client's address, and with it defeat the per-address sign-in throttle.
    trusted_proxies: str = ""
    # The largest request body of a JSON or form route; upload routes have their own
    # limits (CONVENTIONS.md, Limits). A larger body is refused with 413 before it is read.
    max_body_bytes: int = Field(default=1024 * 1024, ge=1024)
    session_lifetime_s: int = Field(default=8 * 3600, gt=0)
    # How long an Idempotency-Key's stored response replays; older records are deleted as
    # new keys are claimed. A day covers any client's retries.
    idempotency_retention_s: int = Field(default=24 * 3600, gt=0)
    # The stateless reduction endpoints need a token unless the lab opens them.
    open_reductions: bool = False
    # Sign-in throttling (app/auth/throttle.py): free failures per scope, then a delay
    # from login_base_delay_s doubling with each failure, up to the scope's ceiling. The
    # account-wide ceiling is short so that a stranger cannot lock the owner out.
    login_window_s: int = Field(default=3600, gt=0)
    login_base_delay_s: float = Field(default=1.0, gt=0)
    login_free_failures_per_account_address: int = Field(default=3, ge=0)
    login_free_failures_per_address: int = Field(default=20, ge=0)
    login_free_failures_per_account: int = Field(default=10, ge=0)
    login_max_delay_s: float = Field(default=900.0, gt=0)
    login_max_account_delay_s: float = Field(default=30.0, gt=0)
    instrument_due_soon_days: int = Field(default=30, ge=0)
    # Worker threads per server process for the plain routes' blocking work. Python runs
    # one thread at a time, so more threads mostly fight over the interpreter lock:
    # measured on two cores, 4 gave PostgreSQL writes 45 % more throughput than 40.
    worker_threads: int = Field(default=4, ge=1, le=64)
    # How often each worker process looks for flight imports whose worker stopped (their
    # lease ran out), marks them interrupted and removes what they staged; 0: never.
    import_sweep_s: float = Field(default=5.0, ge=0)
    # The lab's private signing keys live as files here, never in the database
    # (docs/signatures.md); relative to the working directory.
    key_dir: Path = Path("keys")
    # The dashboard warns this many days before the signing key's certificate expires.
    signing_key_warning_days: int = Field(default=60, ge=0)

    @field_validator("trusted_proxies")
    @classmethod
    def _addresses_or_networks(cls, value: str) -> str:
        return proxy_list(value)


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    return Settings()
