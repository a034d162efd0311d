"""A lock file that queues SQLite's writers, across threads and worker processes.

SQLite lets one writer in at a time; the others wait in its busy handler, which sleeps
and retries with growing pauses (up to 100 ms). Under a web server that turns contention
into long, uneven waits: with 16 writing clients, two-second tails and timeouts. Taking
an exclusive ``flock`` on a file beside the database before ``BEGIN IMMEDIATE`` makes the
writers queue in the kernel, which wakes the next one the moment the lock is released.
The kernel also releases the lock of a process that dies, so a killed worker never
leaves it held.

Within one process the writers first queue on a ``threading.Lock``: a thread waiting on
it is woken the moment it is released, where the file lock (tried without blocking, see
``_acquire``) is only noticed at the next try. Only the worker processes' front writers
meet at the file lock.
"""

from __future__ import annotations

import fcntl
import os
import threading
import time
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, event
from sqlalchemy.exc import OperationalError

WAIT_LIMIT_S = 30.0
_FD = "camcal_write_lock_fd"
_HELD = "camcal_write_lock_held"

_process_locks: dict[Path, threading.Lock] = {}
_process_locks_guard = threading.Lock()


def _process_lock(path: Path) -> threading.Lock:
    with _process_locks_guard:
        return _process_locks.setdefault(path.resolve(), threading.Lock())


def _locked() -> OperationalError:
    return OperationalError("BEGIN IMMEDIATE", None, Exception("database is locked"))


def lock_path_for(database_file: str) -> Path:
    return Path(f"{database_file}.writelock")


def _acquire(fd: int) -> None:
    # Non-blocking attempts with short pauses rather than one blocking call: a bounded
    # wait turns a bug (a thread waiting on its own lock) into an error, not a hang.
    deadline = time.monotonic() + WAIT_LIMIT_S
    pause = 0.0002
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() > deadline:
                raise _locked() from None
            time.sleep(pause)
            pause = min(pause * 2, 0.002)


def install(engine: Engine, path: Path) -> None:
    """Queue ``engine``'s transactions on the lock file at ``path``."""
    in_process = _process_lock(path)

    def release(record: Any) -> None:
        if record.info.pop(_HELD, False):
            fcntl.flock(record.info[_FD], fcntl.LOCK_UN)
            in_process.release()

    @event.listens_for(engine, "connect")
    def _open(_dbapi_connection: Any, record: Any) -> None:
        record.info[_FD] = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)

    @event.listens_for(engine, "close")
    def _close(_dbapi_connection: Any, record: Any) -> None:
        release(record)
        fd = record.info.pop(_FD, None)
        if fd is not None:
            os.close(fd)

    @event.listens_for(engine, "begin")
    def _take(conn: Any) -> None:
        info = conn.connection.info
        if info.get(_HELD):
            return  # a second transaction in the same checkout already holds both locks
        if not in_process.acquire(timeout=WAIT_LIMIT_S):
            raise _locked()
        try:
            _acquire(info[_FD])
        except BaseException:
            in_process.release()
            raise
        info[_HELD] = True

    @event.listens_for(engine, "checkin")
    def _release(_dbapi_connection: Any, record: Any) -> None:
        # Check-in follows the commit or rollback that ends the transaction.
        release(record)
