"""How the pages show numbers, dates and states; registered as Jinja filters.

Importing this module registers the filters on the one Jinja environment of app.web, so
every page module imports it (the templates would fail loudly on an unknown filter).
"""

from __future__ import annotations

import datetime as dt
import math

from app.auth.principal import Principal
from app.auth.roles import Role
from app.methods.help import METHOD_TOPIC, help_link
from app.reductions import number_text
from app.reductions.angles import MINUS, format_arcsec
from app.web import templates

VERDICT_TEXT = {
    "pass": "Pass — conforms",
    "fail": "Fail — does not conform",
    "conditional_pass": "Conditional pass — inside the tolerance, but within U of its limit",
    "conditional_fail": "Conditional fail — outside the tolerance, but within U of its limit",
}
RULE_TEXT = {
    "simple": "simple acceptance: pass when |ϑ| ≤ T (ILAC-G8 §4.2.1)",
    "guard_band": "guarded acceptance, guard band w = U: pass when |ϑ| ≤ T − U, fail when "
    "|ϑ| > T + U, otherwise conditional (ILAC-G8 §4.2.2)",
}
METHOD_TEXT = {
    "superposition": "Negative over positive plate (Barth)",
    "right_angle_master": "Against a right-angle master",
    "comparator": "Comparator coordinates",
}
STATUS_TEXT = {
    "draft": "Draft",
    "returned": "Returned for correction",
    "submitted": "Submitted, waiting for review",
    "changed": "Changed after submission, back with the technician",
    "approved": "Approved",
    "correcting": "Certified, being corrected (§7.8.8)",
    "valid": "In calibration",
    "due_soon": "Calibration due soon",
    "overdue": "Calibration overdue",
}


def arcsec(value: float | None, decimals: int = 1) -> str:
    """Signed seconds of arc with U+2212 for minus: ``+6.2″``, ``−1.0″``."""
    if value is None or not math.isfinite(value):
        return "—"
    return format_arcsec(value, decimals)


def arcsec_unsigned(value: float | None, decimals: int = 1) -> str:
    if value is None or not math.isfinite(value):
        return "—"
    return f"{abs(value):.{decimals}f}″"


def arcmin(value: float | None, decimals: int = 1) -> str:
    if value is None or not math.isfinite(value):
        return "—"
    text = f"{abs(value):.{decimals}f}"
    sign = "" if float(text) == 0 else (MINUS if value < 0 else "+")
    return f"{sign}{text}′"


def number(value: float | None, decimals: int = 2) -> str:
    """The value to ``decimals`` places, U+2212 for minus; a value that rounds to zero
    has no sign (−0.00001 is ``0.0000``, not ``−0.0000``)."""
    if value is None:
        return "—"
    text = f"{value:.{decimals}f}"
    if text.startswith("-") and float(text) == 0:
        text = text[1:]
    return text.replace("-", MINUS)


def plain(value: object) -> str:
    """A stated value as given, never ``5e-05``: numbers in fixed point with their digits
    grouped (``0.000 05``, app.number_text); anything else as text, None as "—"."""
    if value is None:
        return "—"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    return number_text.plain(value)


def signed(value: float | None, decimals: int = 2) -> str:
    if value is None:
        return "—"
    text = f"{abs(value):.{decimals}f}"
    return ("+" if value >= 0 else MINUS) + text


def when(value: dt.datetime | None) -> str:
    """UTC timestamps, said as UTC: the lab's records are in UTC."""
    if value is None:
        return "—"
    return value.astimezone(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")


def day(value: dt.date | None) -> str:
    return "—" if value is None else value.isoformat()


def _lookup(table: dict[str, str], value: object) -> str:
    key = str(getattr(value, "value", value))
    return table.get(key, key.replace("_", " "))


def verdict_text(value: object) -> str:
    return _lookup(VERDICT_TEXT, value)


def rule_text(value: object) -> str:
    return _lookup(RULE_TEXT, value)


def method_text(value: object) -> str:
    return _lookup(METHOD_TEXT, value)


def status_text(value: object) -> str:
    return _lookup(STATUS_TEXT, value)


def css_token(value: object) -> str:
    return str(getattr(value, "value", value)).replace("_", "-")


def may(principal: Principal | None, role: str) -> bool:
    """Whether to offer an action: the route still checks, this only hides what would
    be refused."""
    return principal is not None and principal.role.at_least(Role(role))


templates.env.globals["may"] = may
templates.env.globals["help_link"] = help_link
templates.env.globals["method_topic"] = METHOD_TOPIC
for _name, _filter in {
    "arcsec": arcsec,
    "arcsec_unsigned": arcsec_unsigned,
    "arcmin": arcmin,
    "number": number,
    "plain": plain,
    "signed": signed,
    "when": when,
    "day": day,
    "verdict_text": verdict_text,
    "rule_text": rule_text,
    "method_text": method_text,
    "status_text": status_text,
    "css_token": css_token,
}.items():
    templates.env.filters[_name] = _filter
