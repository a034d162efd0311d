"""Where the pages send a technician or a reviewer for the method behind a step: each topic
names a method document and a section of it (its anchor, app/methods/markdown.slug).

Templates link with ``help_link("topic")``; a test renders every page that links and
follows each link to its section, so a renamed heading fails the tests, not the reader.
"""

from __future__ import annotations

from dataclasses import dataclass

from markupsafe import Markup, escape


@dataclass(frozen=True)
class Topic:
    document: str
    anchor: str
    text: str

    @property
    def href(self) -> str:
        return f"/methods/{self.document}#{self.anchor}"


TOPICS = {
    "sign_convention": Topic(
        "fiducial", "the-quantity-and-its-sign", "How ϑ and its sign are defined"
    ),
    "tolerance": Topic(
        "fiducial", "tolerance-and-where-it-comes-from", "Where the tolerance comes from"
    ),
    "method_superposition": Topic(
        "fiducial",
        "method-a-negative-over-positive-superposition-barth",
        "Method A: negative over positive, step by step",
    ),
    "method_right_angle_master": Topic(
        "fiducial",
        "method-b-against-a-right-angle-master-washer-case-nbs",
        "Method B: against a right-angle master",
    ),
    "method_comparator": Topic(
        "fiducial-calibration", "entry-in-a-comparator-session", "Entering comparator coordinates"
    ),
    "marks_and_frame": Topic(
        "fiducial-calibration", "marks-names-and-the-frame", "The marks' names and the frame"
    ),
    "plate_positions": Topic(
        "fiducial-calibration",
        "plate-positions-what-turned-through-90-means",
        "What the plate positions mean",
    ),
    "input_checks": Topic("fiducial", "input-checks", "What camcal checks in the readings"),
    "uncertainty": Topic(
        "fiducial", "uncertainty-gum-jcgm-100-2008", "How the uncertainty is evaluated"
    ),
    "decision_rules": Topic(
        "fiducial",
        "decision-rules-iso-iec-17025-2017-7-8-6-ilac-g8-2019",
        "How the verdict follows from the decision rule",
    ),
    "warnings": Topic("fiducial", "warnings", "What the warnings mean"),
    "comparator_figures": Topic(
        "fiducial-calibration", "the-figures-of-one-set", "The fiducial figures of a set"
    ),
    "comparator_uncertainty": Topic(
        "fiducial-calibration",
        "uncertainty-gum-jcgm-100-2008",
        "How the fiducial calibration's uncertainty is evaluated",
    ),
    "comparator_conformity": Topic(
        "fiducial-calibration",
        "conformity-iso-iec-17025-2017-7-8-6-ilac-g8-2019",
        "How the fiducial calibration is judged",
    ),
    "horizon_frames": Topic(
        "horizon", "frames-and-sign-conventions", "The frames and sign conventions of the mount"
    ),
    "horizon_film": Topic(
        "horizon",
        "film-coordinates-and-film-orientation",
        "Film coordinates and how the film lies",
    ),
    "horizon_checks": Topic(
        "horizon", "input-checks-and-warnings", "What camcal checks in a flight, and its warnings"
    ),
    "horizon_mount_calibration": Topic("horizon", "calibrating-the-mount", "Calibrating the mount"),
}
"""Every topic a page links to; the method a session uses is ``method_<method>``."""

METHOD_TOPIC = {
    "superposition": "method_superposition",
    "right_angle_master": "method_right_angle_master",
    "comparator": "method_comparator",
}


def help_link(topic: str, text: str | None = None) -> Markup:
    """A link to the topic's section, marked as help (a template's unknown topic fails
    loudly: KeyError while rendering, caught by the tests).

    It opens in a new tab, and says so: the links sit beside half-filled forms, and
    following one in the same tab would leave the readings typed so far behind.
    """
    found = TOPICS[topic]
    return Markup(
        '<a class="help-link" href="{}" target="_blank" rel="noopener">{}'
        '<span class="visually-hidden"> (opens in a new tab)</span></a>'
    ).format(found.href, escape(text or found.text))
