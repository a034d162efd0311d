"""The real Dockerfile, built and run: the image migrates and serves on its SQLite volume
with its own command and healthcheck, and runs docker-compose.yml's prestart and app
commands against PostgreSQL.

No Docker engine runs on the development and CI machines, and Docker Hub cannot be
reached from them, so the image is built with podman (Debian's package, with runc) on a
base made here from Debian's packages: debootstrap's bookworm with python3 and
python3-venv, passed to the Dockerfile as BASE_IMAGE in place of python:3.11-slim.
podman missing: the test skips on a developer's machine and fails in CI, where it must run.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import yaml
from sqlalchemy import make_url

from tests.conftest import PostgresServer
from tests.packaging.serving import (
    IN_CI,
    ROOT,
    assert_serves_the_login_page,
    free_port,
    wait_until_up,
)

pytestmark = pytest.mark.slow

BASE_IMAGE = "localhost/camcal-base:bookworm"
DEBIAN_MIRROR = os.environ.get("CAMCAL_TEST_DEBIAN_MIRROR", "http://deb.debian.org/debian")
# The machine's own certificate authorities (a TLS-inspecting proxy's, say) go into the
# base image, so that pip inside the build reaches PyPI as the host does.
LOCAL_CAS = Path("/usr/local/share/ca-certificates")
# podman's defaults ask for more open files and processes than a sandboxed root may
# grant, and crun refuses this host's hybrid cgroup layout; runc and modest limits work.
SECRET = "never-printed-password"
RUN_LIMITS = ["--ulimit", "nofile=4096:4096", "--ulimit", "nproc=4096:4096"]


def _podman_command() -> list[str]:
    podman = shutil.which("podman")
    if podman is None or shutil.which("debootstrap") is None:
        message = "podman or debootstrap is not installed (apt-get install podman runc debootstrap)"
        if IN_CI:
            pytest.fail(message + ": in CI the container test must run")
        pytest.skip(message)
    runc = shutil.which("runc")
    return [podman, *(["--runtime", runc] if runc else [])]


def _run(command: list[str], *, timeout: float = 1800, **kwargs: Any) -> str:
    done = subprocess.run(
        command, capture_output=True, text=True, timeout=timeout, check=False, **kwargs
    )
    assert done.returncode == 0, f"{command} failed:\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    return done.stdout


def _make_base_image(podman: list[str]) -> None:
    """Debian bookworm with python3, from Debian's packages, as a local image."""
    exists = subprocess.run([*podman, "image", "exists", BASE_IMAGE], check=False)
    if exists.returncode == 0:
        return
    with tempfile.TemporaryDirectory(prefix="camcal-rootfs-") as scratch:
        rootfs = Path(scratch) / "bookworm"
        _run(
            [
                "debootstrap",
                "--variant=minbase",
                "--include=python3,python3-venv,ca-certificates",
                "bookworm",
                str(rootfs),
                DEBIAN_MIRROR,
            ]
        )
        for authority in LOCAL_CAS.glob("*.crt"):
            shutil.copy(authority, rootfs / "usr/local/share/ca-certificates" / authority.name)
        _run(["chroot", str(rootfs), "update-ca-certificates"])
        _run(["chroot", str(rootfs), "apt-get", "clean"])
        shutil.rmtree(rootfs / "var/lib/apt/lists", ignore_errors=True)
        archive = subprocess.Popen(["tar", "-C", str(rootfs), "-c", "."], stdout=subprocess.PIPE)
        _run(
            [
                *podman,
                "import",
                "--change",
                "ENV PIP_CERT=/etc/ssl/certs/ca-certificates.crt",
                "--change",
                'CMD ["/bin/bash"]',
                "-",
                BASE_IMAGE,
            ],
            stdin=archive.stdout,
        )
        assert archive.wait() == 0


def _interpolated(value: str, variables: dict[str, str]) -> str:
    """Compose's ``${NAME:-default}`` and ``${NAME:?message}`` as compose reads them."""

    def substitute(match: re.Match[str]) -> str:
        name, operator, argument = match[1], match[2], match[3]
        if variables.get(name):
            return variables[name]
        assert operator != ":?", f"compose would refuse to start without {name}: {argument}"
        return argument or ""

    return re.sub(r"\$\{(\w+)(?:(:-|:\?)([^}]*))?\}", substitute, value).replace("$$", "$")


@pytest.fixture(scope="module")
def podman() -> list[str]:
    return _podman_command()


@pytest.fixture(scope="module")
def image(podman: list[str]) -> Iterator[str]:
    _make_base_image(podman)
    tag = f"localhost/camcal:test-{uuid.uuid4().hex[:8]}"
    _run(
        [
            *podman,
            "build",
            *RUN_LIMITS,
            "--network",
            "host",
            "--format",
            "docker",
            "--build-arg",
            f"BASE_IMAGE={BASE_IMAGE}",
            "--tag",
            tag,
            str(ROOT),
        ]
    )
    try:
        yield tag
    finally:
        subprocess.run([*podman, "rmi", "--force", tag], capture_output=True, check=False)


class Containers:
    """Containers and volumes of one test, removed at its end."""

    def __init__(self, podman: list[str], image: str) -> None:
        self.podman, self.image = podman, image
        self.names: list[str] = []
        self.volumes: list[str] = []

    def volume(self) -> str:
        name = f"camcal-test-{uuid.uuid4().hex[:8]}"
        _run([*self.podman, "volume", "create", name])
        self.volumes.append(name)
        return name

    def run(self, *options: str, command: list[str] | None = None) -> str:
        return _run(
            [*self.podman, "run", "--rm", *RUN_LIMITS, *options, self.image, *(command or [])]
        )

    def start(self, *options: str, command: list[str] | None = None) -> str:
        name = f"camcal-test-{uuid.uuid4().hex[:8]}"
        _run(
            [*self.podman, "run", "--detach", "--name", name, *RUN_LIMITS, *options, self.image]
            + (command or [])
        )
        self.names.append(name)
        return name

    def logs(self, name: str) -> str:
        done = subprocess.run([*self.podman, "logs", name], capture_output=True, text=True)
        return done.stdout + done.stderr

    def wait_until_up(self, name: str, url: str) -> None:
        try:
            wait_until_up(url)
        except AssertionError as error:
            raise AssertionError(f"{error}; the container's log:\n{self.logs(name)}") from None

    def close(self) -> None:
        for name in self.names:
            subprocess.run([*self.podman, "rm", "--force", name], capture_output=True)
        for volume in self.volumes:
            subprocess.run([*self.podman, "volume", "rm", "--force", volume], capture_output=True)


@pytest.fixture
def containers(podman: list[str], image: str) -> Iterator[Containers]:
    made = Containers(podman, image)
    try:
        yield made
    finally:
        made.close()


def test_the_image_migrates_and_serves_from_its_volume(containers: Containers) -> None:
    data = containers.volume()
    migrated = containers.run("--volume", f"{data}:/var/lib/camcal", command=["camcal", "migrate"])
    assert "sqlite:////var/lib/camcal/camcal.db" in migrated

    port = free_port()
    url = f"http://127.0.0.1:{port}"
    name = containers.start(
        "--publish", f"127.0.0.1:{port}:8000", "--volume", f"{data}:/var/lib/camcal"
    )
    containers.wait_until_up(name, url)
    health = httpx.get(url + "/health", timeout=10).json()
    assert health["status"] == "ok" and health["database"] == "sqlite"
    assert_serves_the_login_page(url)

    podman = containers.podman
    # The image's own HEALTHCHECK passes, and the service runs as a user without privileges.
    _run([*podman, "healthcheck", "run", name])
    assert _run([*podman, "exec", name, "id", "-u"]).strip() != "0"
    listing = _run([*podman, "exec", name, "ls", "-A", "/var/lib/camcal"]).split()
    assert "camcal.db" in listing and "keys" in listing
    # The code came from the wheel: the run-time files are found in site-packages, and
    # neither the source tree nor the developers' tools are in the image.
    where = _run(
        [
            *podman,
            "exec",
            name,
            "python3",
            "-c",
            "from app import resources; print(resources.TEMPLATES_DIR)",
        ]
    )
    assert where.startswith("/opt/camcal/lib/python3.11/site-packages/app/templates"), where
    installed = _run([*podman, "exec", name, "pip", "list", "--format", "freeze"]).lower()
    assert "camcal==0.1.0" in installed and "pytest" not in installed
    assert subprocess.run([*podman, "exec", name, "test", "-e", "/src"]).returncode != 0


@pytest.mark.postgres
def test_the_compose_prestart_and_app_run_against_postgresql(
    containers: Containers, postgres: PostgresServer
) -> None:
    compose = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    database_url = postgres.create(f"{postgres.prefix}_container")
    variables = {"CAMCAL_DB_PASSWORD": "unused: the test's own database URL replaces it"}
    environment = {
        key: _interpolated(str(value), variables)
        for key, value in compose["services"]["app"]["environment"].items()
    }
    # The local server trusts its clients, so the password is never asked for: it is there
    # to show that the prestart's log does not print it.
    environment["CAMCAL_DATABASE_URL"] = (
        make_url(database_url).set(password=SECRET).render_as_string(hide_password=False)
    )
    env_options = [
        option for key, value in environment.items() for option in ("--env", f"{key}={value}")
    ]
    # The host's network, where the test's PostgreSQL listens, known as "db" as in compose.
    network = ["--network", "host", "--add-host", "db:127.0.0.1"]
    data = containers.volume()
    volume = ["--volume", f"{data}:/var/lib/camcal"]

    prestart = [
        _interpolated(part, variables) for part in compose["services"]["prestart"]["command"]
    ]
    migrated = containers.run(*network, *env_options, *volume, command=prestart)
    assert "Migrated postgresql" in migrated
    assert SECRET not in migrated

    # The app's command as compose runs it, on a free port of the host's network.
    command = list(compose["services"]["app"]["command"])
    port = free_port()
    command[command.index("--port") + 1] = str(port)
    command[command.index("--host") + 1] = "127.0.0.1"
    name = containers.start(*network, *env_options, *volume, command=command)
    url = f"http://127.0.0.1:{port}"
    containers.wait_until_up(name, url)
    assert httpx.get(url + "/health", timeout=10).json()["database"] == "postgresql"
    assert_serves_the_login_page(url)
