"""Cutting a flight file into chunks: whole records only, every chunk with the header,
and line numbers that are the file's."""

from __future__ import annotations

import io
from collections.abc import Iterator

import pytest

from app.horizon.chunks import chunks, read_ahead
from app.horizon.flight_csv import Problem


def _lines(chunk_content: bytes) -> list[bytes]:
    return chunk_content.splitlines()


def test_chunks_carry_the_header_and_the_files_line_numbers() -> None:
    data = b'# a note\nframe,a\n1,2\n\n2,3\n3,"x\n y"\n4,5\n# end\n'
    found = list(chunks(io.BytesIO(data), 2))
    assert [c.content for c in found] == [
        b"# a note\nframe,a\n1,2\n\n2,3\n",
        b'frame,a\n3,"x\n y"\n',
        b"frame,a\n4,5\n# end\n",
    ]
    # The first chunk is the file's start; later ones map their lines back to the file.
    assert [found[0].file_line(j) for j in (1, 2, 5)] == [1, 2, 5]
    assert [found[1].file_line(j) for j in (1, 2, 3)] == [2, 6, 7]
    assert found[2].file_line(2) == 8
    moved = found[2].locate(Problem(2, 1, "frame", "bad"))
    assert moved == Problem(8, 1, "frame", "bad")


def test_a_quoted_cell_across_lines_is_never_cut() -> None:
    data = b'frame,a\n1,"one\ntwo\nthree"\n2,3\n'
    found = list(chunks(io.BytesIO(data), 1))
    assert found[0].content == b'frame,a\n1,"one\ntwo\nthree"\n'
    assert found[1].content == b"frame,a\n2,3\n" and found[1].file_line(2) == 5


@pytest.mark.parametrize("data", [b"", b"# only a comment\n", b"frame,a"])
def test_a_file_without_rows_is_one_chunk_for_the_parser_to_judge(data: bytes) -> None:
    assert [c.content for c in chunks(io.BytesIO(data), 10)] == [data]


def test_reading_ahead_keeps_order_and_hands_on_errors() -> None:
    assert list(read_ahead(iter(range(50)), depth=2)) == list(range(50))

    def failing() -> Iterator[int]:
        yield 1
        raise ValueError("bad chunk")

    ahead = read_ahead(failing())
    assert next(ahead) == 1
    with pytest.raises(ValueError, match="bad chunk"):
        next(ahead)
