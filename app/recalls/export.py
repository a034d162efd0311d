"""The recall list as CSV, for the office's spreadsheet: one row per camera, in the order
of the page (overdue first). Every cell passes app/spreadsheet_csv.py, since serials and
customers' names are typed by people and may start like a formula."""

from __future__ import annotations

import io
from collections.abc import Sequence

from app.recalls.service import Recall
from app.spreadsheet_csv import SpreadsheetWriter

HEADER = (
    "due_on",
    "days_left",
    "status",
    "camera_serial",
    "camera_make",
    "camera_model",
    "customer",
    "contact_name",
    "contact_email",
    "contact_phone",
    "last_certificate",
    "calibrated_on",
    "interval_months",
    "interval_source",
    "camera_url",
)


def recalls_csv(recalls: Sequence[Recall], base_url: str) -> str:
    """``base_url`` (ending in ``/``) makes each camera's link absolute, so it opens from
    the spreadsheet."""
    out = io.StringIO()
    writer = SpreadsheetWriter(out)
    writer.writerow(HEADER)
    for r in recalls:
        writer.writerow(
            (
                r.due_on.isoformat(),
                str(r.days_left),
                "overdue" if r.overdue else "due",
                r.camera_serial,
                r.camera_make,
                r.camera_model,
                r.customer_name or "the lab's own",
                r.contact_name,
                r.contact_email or "",
                r.contact_phone,
                r.certificate_number,
                r.calibrated_on.isoformat(),
                str(r.interval_months),
                r.interval_source.value,
                f"{base_url}cameras/{r.camera_id}",
            )
        )
    return out.getvalue()
