"""The issued PDF read back with pdftotext: the verification link under the QR code in
three whole pieces, a line each (the site, the certificate's path, its code), and every
word of every table heading whole, never broken inside."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import lxml.html

from tests.api.conftest import Lab
from tests.certificates.conftest import approve, pdf_text, submitted_session
from tests.certificates.test_fiducial_certificate import _certified


def _words(pdf: bytes, tmp_path: Path) -> list[str]:
    path = tmp_path / "words.pdf"
    path.write_bytes(pdf)
    done = subprocess.run(["pdftotext", "-bbox", str(path), "-"], check=True, capture_output=True)
    return [w.text_content() for w in lxml.html.fromstring(done.stdout).iter("word")]


def test_the_verification_link_prints_in_three_whole_lines(sqlite_lab: Lab, tmp_path: Path) -> None:
    number = approve(sqlite_lab, submitted_session(sqlite_lab)["id"])["number"]
    certificate = sqlite_lab.get(f"/api/v1/certificates/{number}").json()
    url = certificate["links"]["verify"]
    site, path_and_query = re.fullmatch(r"(https?://[^/]+)(/.*)", url).groups()  # type: ignore[union-attr]
    path, query = path_and_query.split("?")
    lines = [
        line.strip()
        for line in pdf_text(
            sqlite_lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path
        ).splitlines()
    ]
    at = lines.index("Verify at")
    assert lines[at + 1 : at + 4] == [site, path, "?" + query], lines[at : at + 5]
    assert lines[at + 4] == f"Verification code {query.removeprefix('code=')}"


def test_no_table_heading_breaks_inside_a_word(sqlite_lab: Lab, tmp_path: Path) -> None:
    """The certificate with the most tables: a fiducial calibration (the sets, the marks,
    the distances, the lines, the criteria) and its instruments."""
    number = _certified(sqlite_lab)[1]["number"]
    page = lxml.html.fromstring(sqlite_lab.get(f"/certificates/{number}").text)
    headings = [
        th.text_content() for th in page.xpath("//article[contains(@class, 'certificate')]//th")
    ]
    assert len(headings) >= 15, headings
    printed = set(_words(sqlite_lab.get(f"/api/v1/certificates/{number}/pdf").content, tmp_path))
    # A word of one letter cannot break (and pdftotext reads ϑ as another code point).
    broken = sorted({w for h in headings for w in h.split() if len(w) > 1 and w not in printed})
    assert not broken, f"heading words not printed whole: {broken}"
