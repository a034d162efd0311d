"""The wheel stands alone: built from the tree, installed with its locked dependencies into
a fresh virtualenv in an empty folder outside the tree, it migrates a database and serves
the sign-in page with its stylesheet and scripts, finding every run-time file inside the
installed package."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import httpx
import pytest

from tests.packaging.serving import (
    ROOT,
    assert_serves_the_login_page,
    clean_environment,
    free_port,
    running,
)

pytestmark = pytest.mark.slow

RUN_TIME_FILES = [
    "app/templates/base.html",
    "app/templates/auth/login.html",
    "app/templates/certificates/print.html",
    "app/static/css/camcal.css",
    "app/static/js/htmx-2.0.11.min.js",
    "app/static/js/api-docs-swagger.js",
    "app/static/vendor/swagger-ui-5.36.0/swagger-ui-bundle.js",
    "app/static/vendor/redoc-2.5.4/redoc.standalone.js",
    "app/migrations/env.py",
    "app/migrations/script.py.mako",
    "app/migrations/versions/0001_initial_schema.py",
    "app/docs/methods/fiducial.md",
    "app/docs/methods/horizon.md",
    "app/certificates/xsd/dcc_3_2_0.xsd",
    "app/py.typed",
]


def _run(
    command: list[str], *, cwd: Path = ROOT, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(
        command, cwd=cwd, env=env, capture_output=True, text=True, timeout=900, check=False
    )
    assert done.returncode == 0, f"{command} failed:\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    built = _run([sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "-w", str(out)])
    # The build backend has nothing to warn about in pyproject.toml (pip's own notes on
    # this machine's index configuration are not the project's).
    output = (built.stdout + built.stderr).lower()
    assert "deprecat" not in output and "backendwarning" not in output, output
    (wheel,) = out.glob("camcal-*.whl")
    return wheel


def test_the_wheel_carries_every_run_time_file_and_no_warning_of_ours(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [name for name in RUN_TIME_FILES if name not in names]
    assert not missing, missing
    # Every migration of the tree, every template and static file, and every method
    # document (camcal serves them as pages) made it in.
    for folder, packaged in (
        ("migrations/versions", "app/migrations/versions"),
        ("templates", "app/templates"),
        ("static", "app/static"),
        ("docs/methods", "app/docs/methods"),
    ):
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts:
                relative = path.relative_to(ROOT / folder).as_posix()
                assert f"{packaged}/{relative}" in names, path
    # Nothing of the developers' own: tests, benchmarks, databases.
    assert not [n for n in names if n.startswith(("tests/", "bench/")) or n.endswith(".db")]
    metadata = zipfile.ZipFile(wheel).read(
        next(n for n in names if n.endswith(".dist-info/METADATA"))
    )
    assert b"License-Expression: LicenseRef-Proprietary" in metadata


def test_the_wheel_installs_migrates_and_serves_outside_the_tree(
    wheel: Path, tmp_path: Path
) -> None:
    venv, work = tmp_path / "venv", tmp_path / "empty"
    work.mkdir()
    env = clean_environment(CAMCAL_DATABASE_URL=f"sqlite:///{work / 'camcal.db'}")
    _run([sys.executable, "-m", "venv", str(venv)], env=env)
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet"]
    _run([*pip, "--require-hashes", "-r", str(ROOT / "requirements.lock")], cwd=work, env=env)
    _run([*pip, "--no-deps", str(wheel)], cwd=work, env=env)
    _run([str(venv / "bin" / "python"), "-m", "pip", "check"], cwd=work, env=env)

    where = _run(
        [
            str(venv / "bin" / "python"),
            "-c",
            "from app import resources as r; print(r.TEMPLATES_DIR, r.STATIC_DIR, "
            "r.MIGRATIONS_DIR, r.METHOD_DOCS_DIR, r.DCC_XSD_DIR)",
        ],
        cwd=work,
        env=env,
    ).stdout.split()
    site_packages = next((venv / "lib").glob("python3*/site-packages"))
    assert all(Path(p).is_relative_to(site_packages) for p in where), where

    camcal = str(venv / "bin" / "camcal")
    migrated = _run([camcal, "migrate"], cwd=work, env=env)
    assert "latest schema" in migrated.stdout
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    with running(
        [camcal, "serve", "--port", str(port)],
        cwd=work,
        env=env,
        log=tmp_path / "server.log",
        url=url,
    ):
        assert_serves_the_login_page(url)
        docs = httpx.get(url + "/docs", timeout=10)
        assert docs.status_code == 200
        bundle = httpx.get(url + "/static/vendor/swagger-ui-5.36.0/swagger-ui-bundle.js")
        assert bundle.status_code == 200 and len(bundle.content) > 100_000
    # The server wrote nothing but its database (and SQLite's side files) where it ran.
    assert all(p.name.startswith("camcal.db") for p in work.iterdir()), list(work.iterdir())
