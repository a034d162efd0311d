"""Certificates: the PDF's render time a page, against a one-page document rendered by the
same WeasyPrint in the same process, and downloads of the stored bytes under wrk."""

from __future__ import annotations

import io
import statistics
import time
from pathlib import Path

import httpx
from pypdf import PdfReader
from weasyprint import HTML

from app.auth.passwords import hash_password
from app.auth.roles import Role
from app.calculations.fiducial_schemas import PAPER_CONTROL_SET, PAPER_MEASURING_SET
from app.certificates.formats.pdf import render_pdf
from app.certificates.formats.rendering import associated_files
from app.certificates.queries.records import content_of, form_bytes
from app.certificates.schemas import CertificateForm
from app.db import Database
from app.signing.service import create_key
from bench.harness import LUA, Row, Server, run_wrk
from bench.http_benchmarks import SECONDS, _bare
from bench.seed import Seeded, add_user

ROUNDS = 15


def signing_key(database_url: str, key_dir: Path) -> Path:
    """The lab's signing key, as `camcal keys create` makes it: issuing needs one."""
    database = Database(database_url)
    try:
        with database.transaction() as db:
            create_key(
                db,
                None,
                name="Bench signing key",
                organisation="Bench laboratory",
                country="ZZ",
                key_dir=key_dir,
                valid_days=30,
            )
    finally:
        database.dispose()
    return key_dir


def issue_one(server: Server, seeded: Seeded) -> tuple[str, str]:
    """A certificate issued through the API as the lab would: returns (number, reviewer token)."""
    reviewer = add_user(
        server.database_url, Role.REVIEWER, hash_password("bench password, not secret"),
        "reviewer@lab.test",
    )  # fmt: skip
    tech = {"Authorization": f"Bearer {seeded.token}"}
    with httpx.Client(base_url=server.url, timeout=60) as client:
        customer = client.post("/api/v1/customers", json={"name": "Bench Survey Ltd"}, headers=tech)
        # A camera body of its own: the seeded one may have sessions waiting for review
        # (the felt-latency technicians'), and a camera is not edited while one does.
        camera = client.post(
            "/api/v1/cameras",
            json={
                "make": "Wild",
                "model": "RC10",
                "serial": "CERTIFIED-1",
                "format_width_mm": 230.0,
                "format_height_mm": 230.0,
                "fiducial_layout": "side",
                "fiducial_distance_mm": 226.0,
                "customer_id": customer.json()["id"],
            },
            headers=tech,
        )
        camera.raise_for_status()
        session = client.post(
            "/api/v1/sessions",
            json={
                "camera_id": camera.json()["id"],
                "method": "superposition",
                "instrument_id": seeded.instrument_id,
                "specification_id": seeded.specification_id,
                "temperature_c": 20.0,
                "humidity_pct": 45.0,
            },
            headers=tech,
        ).json()
        for reading_set in (PAPER_CONTROL_SET, PAPER_MEASURING_SET):
            client.post(
                f"/api/v1/sessions/{session['id']}/reading-sets", json=reading_set, headers=tech
            ).raise_for_status()
        submitted = client.post(f"/api/v1/sessions/{session['id']}/submit", headers=tech)
        submitted.raise_for_status()
        approved = client.post(
            f"/api/v1/sessions/{session['id']}/approve",
            json={"result_id": submitted.json()["id"]},
            headers={"Authorization": f"Bearer {reviewer}"},
        )
        approved.raise_for_status()
        return str(approved.json()["number"]), reviewer


def _median_s(action: object) -> float:
    times = []
    for _ in range(ROUNDS):
        started = time.perf_counter()
        action()  # type: ignore[operator]
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def render_time(database_url: str, number: str) -> list[Row]:
    database = Database(database_url)
    with database.transaction(write=False) as db:
        _, content = content_of(db, number)
        csv, _ = form_bytes(db, number, CertificateForm.CSV)
        xml, _ = form_bytes(db, number, CertificateForm.XML)
    database.dispose()
    # As issued: with the CSV and the DCC XML inside it.
    attached = associated_files(number, csv, xml)
    rendered = render_pdf(content, attached)
    pages = len(PdfReader(io.BytesIO(rendered.data)).pages)
    certificate_s = _median_s(lambda: render_pdf(content, attached))
    plain = HTML(string="<h1>Baseline</h1><p>One plain page of text.</p>")
    plain.write_pdf()
    plain_s = _median_s(plain.write_pdf)
    per_page_ms = certificate_s / pages * 1e3
    return [
        Row(f"certificate PDF/A render, median of {ROUNDS} ({pages} pages)",
            f"{per_page_ms:.0f} ms a page", f"{plain_s * 1e3:.0f} ms for one plain page",
            per_page_ms / (plain_s * 1e3), "≤ 60 ms a page", per_page_ms <= 60),
    ]  # fmt: skip


def download(server: Server, number: str, token: str) -> list[Row]:
    b = _bare(server, 32, 2)
    load = run_wrk(
        f"{server.url}/api/v1/certificates/{number}/pdf", connections=32, threads=2,
        seconds=SECONDS, script=LUA / "get_auth.lua", env={"BENCH_TOKEN": token},
    )  # fmt: skip
    ratio = load.requests_per_s / b.requests_per_s
    return [
        Row("download an issued certificate PDF, 32 connections",
            f"{load.requests_per_s:.0f} req/s ({load.errors} errors)",
            f"{b.requests_per_s:.0f} req/s", ratio, "≥ 0.50", ratio >= 0.5 and load.errors == 0),
    ]  # fmt: skip
