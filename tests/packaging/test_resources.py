"""In a checkout, camcal reads its run-time files from the repository's top-level
folders, the only copy (the wheel's copies are tested in test_wheel.py)."""

from __future__ import annotations

from app import resources
from tests.packaging.serving import ROOT


def test_a_checkout_reads_the_top_level_folders() -> None:
    assert resources.TEMPLATES_DIR == ROOT / "templates"
    assert resources.STATIC_DIR == ROOT / "static"
    assert resources.MIGRATIONS_DIR == ROOT / "migrations"
    assert resources.METHOD_DOCS_DIR == ROOT / "docs" / "methods"
    assert (resources.DCC_XSD_DIR / "dcc_3_2_0.xsd").is_file()


def test_no_copy_of_them_is_kept_in_the_package() -> None:
    for name in ("templates", "static", "migrations", "docs"):
        assert not (ROOT / "app" / name).exists(), name
