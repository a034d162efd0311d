"""What a reading set is for (a domain rule): the kinds of set a method takes, the
orientations each kind may have, and the kind of a stored set. The wizard's forms have one
step per kind; the session's views count its sets by kind."""

from __future__ import annotations

from enum import StrEnum

from app.reductions.fiducial import Method, Orientation


class SetKind(StrEnum):
    """What a reading-set form is for; each kind has its own step in the wizard."""

    CONTROL = "control"
    MEASURING = "measuring"
    MASTER = "master"
    COORDINATES = "coordinates"


ORIENTATIONS: dict[SetKind, tuple[Orientation, ...]] = {
    # The first is the one the spec's procedure describes; it is preselected.
    SetKind.CONTROL: (Orientation.N, Orientation.S),
    SetKind.MEASURING: (Orientation.E, Orientation.W),
    SetKind.MASTER: (Orientation.N,),
    SetKind.COORDINATES: (),
}


def kinds_for(method: Method) -> tuple[SetKind, ...]:
    if method is Method.SUPERPOSITION:
        return (SetKind.CONTROL, SetKind.MEASURING)
    if method is Method.RIGHT_ANGLE_MASTER:
        return (SetKind.MASTER,)
    return (SetKind.COORDINATES,)


def kind_of(method: Method, orientation: Orientation | None) -> SetKind:
    """The kind of a stored set: what it was entered as."""
    if method is Method.COMPARATOR:
        return SetKind.COORDINATES
    if method is Method.RIGHT_ANGLE_MASTER:
        return SetKind.MASTER
    return SetKind.CONTROL if orientation in ORIENTATIONS[SetKind.CONTROL] else SetKind.MEASURING
