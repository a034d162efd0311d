"""An uploaded flight file spooled to disk as it is received (hashed on the way), so
that neither the request nor the import holds the whole file in memory."""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from app.errors import InvalidInput

SPOOL_BLOCK = 1 << 20


@dataclass(frozen=True)
class Upload:
    """An uploaded file spooled to disk, with its size and SHA-256."""

    path: Path
    size_bytes: int
    sha256: str

    def discard(self) -> None:
        self.path.unlink(missing_ok=True)


def spool(stream: IO[bytes], limit: int) -> Upload:
    """Copy ``stream`` to a file of its own, hashing it on the way; refused (and
    removed) past ``limit`` bytes without reading the rest."""
    digest = hashlib.sha256()
    size = 0
    handle, name = tempfile.mkstemp(prefix="camcal-flight-", suffix=".csv")
    with os.fdopen(handle, "wb") as out:
        while block := stream.read(SPOOL_BLOCK):
            size += len(block)
            if size > limit:
                out.close()
                Path(name).unlink()
                raise InvalidInput.on("file", "max_size", f"at most {limit // 2**20} MB")
            digest.update(block)
            out.write(block)
    return Upload(Path(name), size, digest.hexdigest())


def count_lines(path: Path) -> int:
    """Roughly how many exposures a file holds, for a progress bar, without parsing it."""
    lines = 0
    with path.open("rb") as source:
        while block := source.read(SPOOL_BLOCK):
            lines += block.count(b"\n")
    return max(lines - 1, 0)
