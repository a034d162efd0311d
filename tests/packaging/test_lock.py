"""The lock files pin what pyproject.toml asks for: every dependency (and the dev extra's)
has a pinned version, with hashes, inside the declared range; the runtime lock is the
development lock's runtime part, version for version. `make lock` refreshes both."""

from __future__ import annotations

import re
import tomllib

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from tests.packaging.serving import ROOT

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
PIN = re.compile(r"^([A-Za-z0-9_.-]+)==([^\s;\\]+)", re.MULTILINE)


def _pins(lock: str) -> dict[str, str]:
    text = (ROOT / lock).read_text()
    return {canonicalize_name(name): version for name, version in PIN.findall(text)}


@pytest.mark.parametrize(
    ("lock", "requirements"),
    [
        ("requirements.lock", PROJECT["dependencies"]),
        (
            "requirements-dev.lock",
            PROJECT["dependencies"] + PROJECT["optional-dependencies"]["dev"],
        ),
    ],
)
def test_the_lock_pins_every_declared_dependency_in_range(
    lock: str, requirements: list[str]
) -> None:
    pins = _pins(lock)
    for line in requirements:
        requirement = Requirement(line)
        name = canonicalize_name(requirement.name)
        assert name in pins, f"{lock} has no pin for {name}: run `make lock`"
        assert requirement.specifier.contains(pins[name], prereleases=True), (
            f"{lock} pins {name}=={pins[name]}, outside {requirement}: run `make lock`"
        )


def test_every_pin_has_hashes() -> None:
    for lock in ("requirements.lock", "requirements-dev.lock"):
        blocks = re.split(r"\n(?=[A-Za-z0-9_.-]+==)", (ROOT / lock).read_text())
        for block in blocks[1:]:
            assert "--hash=sha256:" in block, block.splitlines()[0]


def test_the_runtime_lock_is_part_of_the_development_lock() -> None:
    runtime, development = _pins("requirements.lock"), _pins("requirements-dev.lock")
    differing = {n: (v, development.get(n)) for n, v in runtime.items() if development.get(n) != v}
    assert not differing, differing


def test_the_lock_files_come_from_this_pyproject() -> None:
    """`make lock` records the command; a hand-edited lock would not say so."""
    for lock in ("requirements.lock", "requirements-dev.lock"):
        head = (ROOT / lock).read_text().splitlines()[1]
        assert "uv pip compile --universal --generate-hashes" in head, head
        assert "pyproject.toml" in head
