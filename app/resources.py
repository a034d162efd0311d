"""Where camcal finds the files it reads at run time: page templates, static files, the
Alembic migrations, the method documents and the DCC's XML schemas.

The repository's top-level folders (templates/, static/, migrations/, docs/methods/) are
the only copy. A wheel carries them inside the package (pyproject.toml maps templates/ to
app/templates/ and so on), so an installed camcal finds them next to its own code. A
checkout (an editable install, the tests, ``make run``) has them beside the package
instead; it is recognised by its pyproject.toml, so that an installed camcal never picks up
a stray folder of the same name in site-packages.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def _package_root() -> Path:
    root = files("app")
    # Jinja2's loader, StaticFiles, Alembic and xmlschema all want real paths: camcal is
    # installed as files on disk, never imported from a zip archive.
    if not isinstance(root, Path):
        raise RuntimeError(f"camcal must be installed as files on disk, not in {root!r}")
    return root


PACKAGE_ROOT = _package_root()
CHECKOUT_ROOT = PACKAGE_ROOT.parent


def _folder(relative: str) -> Path:
    packaged = PACKAGE_ROOT / relative
    if packaged.is_dir():
        return packaged
    in_checkout = CHECKOUT_ROOT / relative
    if (CHECKOUT_ROOT / "pyproject.toml").is_file() and in_checkout.is_dir():
        return in_checkout
    raise RuntimeError(
        f"camcal's {relative}/ folder is missing: not in {packaged} (an installed wheel) "
        f"nor in {in_checkout} (a checkout). Reinstall camcal from its wheel."
    )


TEMPLATES_DIR = _folder("templates")
STATIC_DIR = _folder("static")
MIGRATIONS_DIR = _folder("migrations")
METHOD_DOCS_DIR = _folder("docs/methods")
# Inside the package in every layout: the schemas belong to the certificate code.
DCC_XSD_DIR = PACKAGE_ROOT / "certificates" / "xsd"
