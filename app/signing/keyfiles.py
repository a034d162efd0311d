"""The key directory (``CAMCAL_KEY_DIR``): the lab's private keys as files, never in the
database.

Each key is an unencrypted PKCS#8 PEM file ending in ``.pem``, readable by its owner
alone: a file with any permission bit for its group or for others (``mode & 0o077``,
i.e. anything beyond ``0600``/``0400``) is refused, and so is a directory that its group
or others may write to (``mode & 0o022``), since they could put a key of their own there.
Files are paired with their database record by the SHA-256 of their public key, so the
name does not matter: a container can mount a secret file under any name ending in
``.pem``. Names starting with a dot are skipped (Kubernetes keeps its bookkeeping there).

The service reads the directory at start (:class:`KeyRing`), and again when a key it
should sign with is not among those it read, so a key created while it runs is used
without a restart and a file whose permissions were fixed is taken up.
"""

from __future__ import annotations

import os
import stat
import threading
from dataclasses import dataclass, field
from pathlib import Path

from cryptography.hazmat.primitives import serialization

from app.errors import InvalidInput
from app.signing.credentials import (
    SigningPrivateKey,
    private_key_pem,
    public_key_sha256,
    signing_key_problem,
)

KEY_SUFFIX = ".pem"
# Permission bits of the group and of everyone else: none may be set on a key file.
OTHERS_ANY = stat.S_IRWXG | stat.S_IRWXO
# Write bits of the group and of everyone else: none may be set on the directory.
OTHERS_WRITE = stat.S_IWGRP | stat.S_IWOTH


# A file's content as the file system tells it apart: device, inode, change time, size.
FileIdentity = tuple[int, int, int, int]


@dataclass(frozen=True)
class LoadedKey:
    path: Path
    private_key: SigningPrivateKey
    public_key_sha256: str
    identity: FileIdentity


@dataclass(frozen=True)
class RefusedKeyFile:
    path: Path
    reason: str


@dataclass(frozen=True)
class KeyDirectory:
    """What one reading of the directory found."""

    path: Path
    keys: dict[str, LoadedKey] = field(default_factory=dict)
    refused: tuple[RefusedKeyFile, ...] = ()
    problem: str | None = None


def key_file_name(public_key_hash: str) -> str:
    return f"{public_key_hash[:16]}.key{KEY_SUFFIX}"


def _mode(st_mode: int) -> str:
    return f"{stat.S_IMODE(st_mode):04o}"


def directory_problem(directory: Path) -> str | None:
    try:
        info = directory.stat()
    except FileNotFoundError:
        return f"the key directory {directory} does not exist"
    except OSError as exc:
        return f"the key directory {directory} cannot be read ({exc.strerror})"
    if not stat.S_ISDIR(info.st_mode):
        return f"{directory} is not a directory"
    if info.st_mode & OTHERS_WRITE:
        return (
            f"the key directory {directory} may be written by its group or others (mode "
            f"{_mode(info.st_mode)}), who could put a key of their own in it: chmod 700 it"
        )
    return None


def read_key_file(path: Path, known: dict[FileIdentity, LoadedKey] | None = None) -> LoadedKey:
    """The key in one file, after checking that nobody but its owner may touch it; the
    check is made on the open file, so the file cannot be swapped in between. A file
    whose content is among ``known`` (the last reading) is not parsed again: parsing an
    RSA key costs about a second of CPU."""
    try:
        with path.open("rb") as handle:
            info = os.fstat(handle.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise InvalidInput.on("key_file", "regular_file", f"{path} is not a file")
            if info.st_mode & OTHERS_ANY:
                raise InvalidInput.on(
                    "key_file",
                    "owner_only",
                    f"{path} is open to its group or others (mode {_mode(info.st_mode)}): "
                    f"a private key must be readable by its owner alone; chmod 600 it",
                )
            identity = (info.st_dev, info.st_ino, info.st_ctime_ns, info.st_size)
            if known is not None and identity in known:
                return known[identity]
            data = handle.read()
    except OSError as exc:
        raise InvalidInput.on(
            "key_file", "readable", f"{path} cannot be read ({exc.strerror})"
        ) from exc
    try:
        key = serialization.load_pem_private_key(data, password=None)
    except TypeError:
        raise InvalidInput.on(
            "key_file",
            "unencrypted",
            f"{path} is encrypted; camcal reads keys unattended, so the file must hold the "
            "key without a passphrase (its permissions protect it)",
        ) from None
    except ValueError:
        raise InvalidInput.on(
            "key_file", "pem_private_key", f"{path} does not hold a PEM private key"
        ) from None
    problem = signing_key_problem(key)
    if problem:
        raise InvalidInput.on("key_file", "key_type", f"{path}: {problem}")
    assert isinstance(key, SigningPrivateKey)
    return LoadedKey(
        path=path,
        private_key=key,
        public_key_sha256=public_key_sha256(key.public_key()),
        identity=identity,
    )


def read_key_directory(directory: Path, previous: KeyDirectory | None = None) -> KeyDirectory:
    """Every key file of the directory, checked; unchanged files from ``previous``
    reused as they were read."""
    known = {k.identity: k for k in previous.keys.values()} if previous else None
    problem = directory_problem(directory)
    if problem:
        return KeyDirectory(path=directory, problem=problem)
    keys: dict[str, LoadedKey] = {}
    refused: list[RefusedKeyFile] = []
    for path in sorted(directory.iterdir()):
        if path.name.startswith(".") or path.suffix != KEY_SUFFIX:
            continue
        try:
            loaded = read_key_file(path, known)
        except InvalidInput as exc:
            refused.append(RefusedKeyFile(path, exc.errors[0].message))
            continue
        keys.setdefault(loaded.public_key_sha256, loaded)
    return KeyDirectory(path=directory, keys=keys, refused=tuple(refused))


def write_key_file(directory: Path, key: SigningPrivateKey) -> Path:
    """Store a new private key, readable by this user alone; never overwrites a file."""
    directory.mkdir(mode=0o700, parents=True, exist_ok=True)
    problem = directory_problem(directory)
    if problem:
        raise InvalidInput.on("key_dir", "owner_only", problem)
    path = directory / key_file_name(public_key_sha256(key.public_key()))
    # O_EXCL: a file of that name is a key already there (or planted); the mode is set at
    # creation, so the key is never readable by others, not even for a moment.
    try:
        descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise InvalidInput.on(
            "key_file", "new_file", f"{path} exists already: this key is in the directory"
        ) from None
    with os.fdopen(descriptor, "wb") as handle:
        handle.write(private_key_pem(key))
        handle.flush()
        os.fsync(handle.fileno())
    return path


class KeyRing:
    """The keys of the key directory, as read at start and again when one is missing.

    One per process; the private keys stay in its memory. Reading is guarded by a lock,
    and each reading replaces the whole snapshot, so readers never see half of one."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self._lock = threading.Lock()
        self._current = read_key_directory(directory)

    @property
    def snapshot(self) -> KeyDirectory:
        return self._current

    def reload(self) -> KeyDirectory:
        """Read the directory again: new and changed files are parsed, permissions of
        all are checked again."""
        with self._lock:
            self._current = read_key_directory(self.directory, self._current)
            return self._current

    def key_for(self, public_key_hash: str) -> LoadedKey | None:
        """The private key of that public key, reading the directory again once if the
        last reading did not have it."""
        found = self._current.keys.get(public_key_hash)
        if found is None:
            found = self.reload().keys.get(public_key_hash)
        return found

    def why_missing(self, public_key_hash: str) -> str:
        """Why there is no usable file for that key, as the last reading saw it."""
        snapshot = self._current
        if snapshot.problem:
            return snapshot.problem
        expected = key_file_name(public_key_hash)
        for refused in snapshot.refused:
            if refused.path.name == expected:
                return refused.reason
        names = ", ".join(r.path.name for r in snapshot.refused)
        return f"no file in {snapshot.path} holds its private key (camcal names it {expected})" + (
            f"; refused there: {names}" if names else ""
        )
