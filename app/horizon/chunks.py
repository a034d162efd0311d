"""A flight file cut into chunks of whole rows, each a CSV of its own with the file's
header, so that an import reads, checks, reduces and stores a file of any size in
bounded memory; and the chunks prepared a little ahead in a thread of their own
(``read_ahead``). No database, no web framework.

Cuts fall only between records: a line that leaves a quoted cell open (an odd number of
quote characters so far, since a quote inside a cell is written twice) never ends a
chunk.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Generator, Iterator
from dataclasses import dataclass
from queue import Full, Queue
from typing import BinaryIO, TypeVar

from app.horizon.flight_csv import Problem

BOM = b"\xef\xbb\xbf"
T = TypeVar("T")


@dataclass(frozen=True)
class Chunk:
    """``content``: the header line, then whole rows of the file. Its line 1 is the
    file's ``header_line``; its line j ≥ 2 is the file's ``first_line + j − 2``. The first
    chunk is the start of the file itself (``first_line`` None: its lines are the file's)."""

    content: bytes
    header_line: int
    first_line: int | None

    def file_line(self, line: int) -> int:
        if self.first_line is None:
            return line
        return self.header_line if line <= 1 else self.first_line + line - 2

    def locate(self, problem: Problem) -> Problem:
        if problem.line is None:
            return problem
        return dataclasses.replace(problem, line=self.file_line(problem.line))


def _is_row(line: bytes) -> bool:
    """What flight_csv reads as a row: not blank, not a comment (``#``)."""
    text = line.removeprefix(BOM).strip()
    return bool(text) and not text.startswith(b"#") and bool(text.strip(b",; \t"))


def chunks(stream: BinaryIO, rows: int) -> Iterator[Chunk]:
    """The file in chunks of about ``rows`` rows each (more only to close a quoted
    cell). The first chunk is the file's start, up to and with its first rows; a file
    without a header is one chunk, for the parser to say what is wrong with it."""
    header = b""
    header_line = 0
    buffer: list[bytes] = []
    start = 0
    count = quotes = 0
    first = True
    for number, line in enumerate(stream, 1):
        if not header_line:
            buffer.append(line)
            if _is_row(line):
                header = line if line.endswith(b"\n") else line + b"\n"
                header_line = number
            continue
        if not buffer:
            start = number
        buffer.append(line)
        quotes += line.count(b'"')
        count += _is_row(line)
        if count >= rows and quotes % 2 == 0:
            yield _chunk(first, header, header_line, buffer, start)
            first, buffer, count, quotes = False, [], 0, 0
    # After the first chunk, lines that hold no row (blank, comments) add nothing.
    if first or count:
        yield _chunk(first, header, header_line, buffer, start)


def _chunk(first: bool, header: bytes, header_line: int, buffer: list[bytes], start: int) -> Chunk:
    if first:
        return Chunk(b"".join(buffer), header_line, None)
    return Chunk(header + b"".join(buffer), header_line, start)


# How many chunks may be prepared ahead of the one being stored: the next chunk is
# parsed and reduced while the database stores this one (both drivers let go of the
# interpreter lock while they wait), and memory stays bounded.
AHEAD = 2
_DONE = object()


def read_ahead(items: Iterator[T], depth: int = AHEAD) -> Generator[T, None, None]:
    """``items``, made in a thread of their own up to ``depth`` ahead of the caller; an
    exception there is raised here. Closing the iterator stops the thread."""
    queue: Queue[tuple[object, BaseException | None]] = Queue(depth)
    stop = threading.Event()

    def put(entry: tuple[object, BaseException | None]) -> bool:
        while not stop.is_set():
            try:
                queue.put(entry, timeout=0.1)
                return True
            except Full:
                continue
        return False

    def produce() -> None:
        try:
            for item in items:
                if not put((item, None)):
                    return
            put((_DONE, None))
        except BaseException as exc:  # handed to the caller, who decides
            put((_DONE, exc))

    thread = threading.Thread(target=produce, name="horizon-import-reader", daemon=True)
    thread.start()
    try:
        while True:
            item, error = queue.get()
            if error is not None:
                raise error
            if item is _DONE:
                return
            yield item  # type: ignore[misc]
    finally:
        stop.set()
        thread.join()
