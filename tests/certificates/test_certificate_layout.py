"""The issued PDF read back with pdftotext's word boxes: every word inside the text width
(the instrument table too, with a long name, serial and certificate number), the sets
table's "U" clear of the drawing's "S", the exaggeration as the result page states it,
and an uncertainty nobody stated printed as "not stated", not 0.00″."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import lxml.html

from app.auth.roles import Role
from app.reductions.number_text import GROUP_SPACE
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session

A4_WIDTH_PT = 595.28
RIGHT_MARGIN_PT = 15 / 25.4 * 72
MM_PT = 72 / 25.4


def _words(pdf: bytes, tmp_path: Path) -> list[tuple[str, float, float, float, float]]:
    """(text, xMin, yMin, xMax, yMax) of each word of page 1, in points."""
    path = tmp_path / "certificate.pdf"
    path.write_bytes(pdf)
    done = subprocess.run(
        ["pdftotext", "-bbox", "-f", "1", "-l", "1", str(path), "-"],
        check=True,
        capture_output=True,
    )
    tree = lxml.html.fromstring(done.stdout)
    return [
        (
            w.text_content(),
            *(float(w.get(k)) for k in ("xmin", "ymin", "xmax", "ymax")),
        )
        for w in tree.iter("word")
    ]


def _text(pdf: bytes, tmp_path: Path) -> str:
    path = tmp_path / "certificate-text.pdf"
    path.write_bytes(pdf)
    done = subprocess.run(["pdftotext", "-raw", str(path), "-"], check=True, capture_output=True)
    return done.stdout.decode()


def test_the_certificate_stays_inside_its_margins(sqlite_lab: Lab, tmp_path: Path) -> None:
    lab = sqlite_lab
    microscope = lab.microscope(
        name="Measuring microscope M-20260314 with the long objective",
        manufacturer="Carl Zeiss Jena",
        serial="ZJ-2026-000123456",
        certificate_number="DKD-K-12345-2026-0001234",
        division_u_mm=0.00005,
    )
    session = submitted_session(lab, instrument_id=microscope["id"])
    number = approve(lab, session["id"])["number"]
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    words = _words(pdf, tmp_path)
    right = A4_WIDTH_PT - RIGHT_MARGIN_PT + 0.5
    outside = [(w[0], round(w[3], 1)) for w in words if w[3] > right]
    assert not outside, f"beyond the right margin at {right:.1f} pt: {outside}"
    serials = [w for w in words if "ZJ-2026" in w[0]]
    assert serials, "the instrument's serial is printed"
    # The header "U" of the sets table and the drawing's "S" stand on one line, apart.
    s_label = next(
        w for w in words if w[0] == "S" and any(v[0] == "N" and abs(v[2] - w[2]) < 2 for v in words)
    )
    u_head = next(w for w in words if w[0] == "U" and abs(w[2] - s_label[2]) < 4)
    assert s_label[1] - u_head[3] >= 3 * MM_PT, (u_head, s_label)

    text = _text(pdf, tmp_path)
    assert re.search(f"u\\(k\\) = 0\\.000[{GROUP_SPACE} ]05", text), text
    assert "5e-05" not in text
    flowing = " ".join(text.split())
    assert "distance between opposite marks not stated (type B)" in flowing
    assert "distance between opposite marks 0.00″" not in flowing
    factor = re.search(r"deviation exaggerated ×(\d+),", flowing)
    assert factor is not None
    page = lab.client.get(
        f"/sessions/{session['id']}/result",
        headers={**lab.auth(Role.VIEWER), "Accept": "text/html"},
    ).text
    assert f"deviation drawn ×{factor[1]}:" in page
    assert factor[1] == "5000"
