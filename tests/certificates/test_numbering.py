"""Certificate numbers drawn by concurrent transactions are distinct and gapless, on both
databases: the counter is an atomic upsert, not max + 1."""

from __future__ import annotations

import threading
import time

from app.certificates import numbering
from tests.api.conftest import Lab

WRITERS = 6


def test_concurrent_issuers_draw_distinct_numbers(lab: Lab) -> None:
    drawn: list[int] = []
    errors: list[BaseException] = []
    start = threading.Barrier(WRITERS)

    def issue() -> None:
        try:
            start.wait()
            with lab.database.transaction() as db:
                sequence = numbering.next_sequence(db, 2031)
                time.sleep(0.05)  # hold the transaction open, as rendering the forms does
            drawn.append(sequence)
        except BaseException as exc:  # reported below, whatever it is
            errors.append(exc)

    threads = [threading.Thread(target=issue) for _ in range(WRITERS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert sorted(drawn) == list(range(1, WRITERS + 1))
    with lab.database.transaction() as db:
        assert numbering.next_sequence(db, 2032) == 1, "each year counts from one"
