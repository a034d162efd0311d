"""pyHanko's synchronous calls run an event loop of their own (``asyncio.run``), which
Python refuses in a thread where a loop is already running. camcal signs and verifies in
worker threads, where none runs; a caller on a loop's thread (a coroutine, or a program
driving an event loop, such as a browser automation in the same process) gets the call in
a thread of its own instead of a RuntimeError."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import ParamSpec, TypeVar

P = ParamSpec("P")
R = TypeVar("R")


def outside_running_loop(call: Callable[P, R], *args: P.args, **kwargs: P.kwargs) -> R:
    """``call(*args, **kwargs)``, in another thread if this one runs an event loop."""
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return call(*args, **kwargs)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="camcal-signing") as pool:
        return pool.submit(call, *args, **kwargs).result()
