"""Customers in the browser, through the real app on both databases: search, add, edit
(audited), deactivate, and a customer's page with their cameras and certificates."""

from __future__ import annotations

from sqlalchemy import select

from app.audit.models import AuditEvent
from tests.api.conftest import Lab, page_csrf, signed_in_browser


def test_a_technician_adds_edits_and_deactivates_a_customer(lab: Lab) -> None:
    tech = signed_in_browser(lab, "technician@lab.test")
    assert "No customers yet" in tech.get("/customers").text
    bad = tech.post(
        "/customers",
        data={"csrf_token": page_csrf(tech, "/customers/new"), "name": "", "country": "Germany"},
    )
    assert bad.status_code == 422
    assert 'id="err-name"' in bad.text and 'id="err-country"' in bad.text
    made = tech.post(
        "/customers",
        data={
            "csrf_token": page_csrf(tech, "/customers/new"),
            "name": "Aerofoto GmbH",
            "address": "Bahnhofstr. 1\n80335 München",
            "country": "DE",
            "contact_name": "Jana Berg",
            "contact_email": "jana@aerofoto.test",
        },
        follow_redirects=False,
    )
    assert made.status_code == 303, made.text
    page = made.headers["location"].split("?")[0]
    shown = tech.get(page).text
    assert (
        "Aerofoto GmbH" in shown and "Jana Berg" in shown and "No cameras of this customer" in shown
    )
    assert "Aerofoto" in tech.get("/customers", params={"q": "jana"}).text, (
        "search finds the contact"
    )
    assert "No customer matches" in tech.get("/customers", params={"q": "nobody"}).text

    customer_id = int(page.rsplit("/", 1)[1])
    edited = tech.post(
        page,
        data={
            "csrf_token": page_csrf(tech, page + "/edit"),
            "name": "Aerofoto GmbH",
            "address": "Bahnhofstr. 1\n80335 München",
            "country": "DE",
            "contact_name": "Jonas Berg",
            "contact_email": "",
            "contact_phone": "",
        },
        follow_redirects=False,
    )
    assert edited.status_code == 303
    customer = lab.get(f"/api/v1/customers/{customer_id}").json()
    assert customer["contact_name"] == "Jonas Berg" and customer["active"] is False
    with lab.database.transaction(write=False) as db:
        update = db.scalars(
            select(AuditEvent).where(
                AuditEvent.entity_type == "customer", AuditEvent.action == "update"
            )
        ).one()
    assert (
        update.before["contact_name"] == "Jana Berg"
        and update.after["contact_name"] == "Jonas Berg"
    )
    form = tech.get("/cameras/new").text
    assert "Aerofoto GmbH" not in form, "a deactivated customer is not offered for new cameras"


def test_a_customers_page_lists_their_cameras(lab: Lab) -> None:
    made = lab.post("/api/v1/customers", {"name": "Skyline Survey", "contact_name": "A. Ng"})
    camera = lab.camera(serial="SKY-1", customer_id=made.json()["id"])
    viewer = signed_in_browser(lab, "viewer@lab.test")
    shown = viewer.get(f"/customers/{made.json()['id']}").text
    assert camera["serial"] in shown
    assert "Add a customer" not in viewer.get("/customers").text, "a viewer only reads"
    assert viewer.get("/customers/new").status_code == 403
