"""Running a real server and a load generator (wrk) against it, and reading wrk's figures.

Absolute numbers drift between machines and with whatever else the machine is doing, so
every benchmark compares against a baseline measured in the same run, on the same server.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from bench.live_server import ServerProcess

LUA = Path(__file__).resolve().parent / "lua"


@dataclass(frozen=True)
class Load:
    requests_per_s: float
    p50_ms: float
    p99_ms: float
    errors: int


@dataclass(frozen=True)
class Row:
    benchmark: str
    measured: str
    baseline: str
    ratio: float
    target: str
    met: bool


def wrk_path() -> str:
    found = shutil.which("wrk")
    if found is None:
        raise SystemExit("wrk is not installed: apt-get install wrk")
    return found


# The first seconds of load on a new server pay for worker threads being started, pools
# filling and caches warming: a tail of several hundred milliseconds that says nothing of
# the steady state. Each measurement is preceded by a run this long whose figures are
# dropped.
WARMUP_S = 2

_UNITS = {"us": 1e-3, "ms": 1.0, "s": 1e3, "m": 60e3}


def _ms(text: str) -> float:
    match = re.fullmatch(r"([\d.]+)(us|ms|s|m)", text)
    if match is None:
        raise ValueError(f"cannot read a wrk duration: {text!r}")
    return float(match.group(1)) * _UNITS[match.group(2)]


def run_wrk(
    url: str,
    *,
    connections: int,
    threads: int,
    seconds: int,
    script: Path | None = None,
    env: dict[str, str] | None = None,
    warmup_s: int = WARMUP_S,
) -> Load:
    """wrk's figures for ``url``, after a warm-up run whose figures are dropped."""

    def wrk(duration_s: int) -> str:
        command = [wrk_path(), f"-t{threads}", f"-c{connections}", f"-d{duration_s}s"]
        if script is not None:
            command += ["-s", str(script)]
        return subprocess.run(
            [*command, "--latency", url],
            capture_output=True,
            text=True,
            env={**os.environ, **(env or {})},
            check=True,
        ).stdout

    if warmup_s > 0:
        wrk(warmup_s)
    out = wrk(seconds)
    rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))  # type: ignore[union-attr]
    p50 = _ms(re.search(r"^\s+50%\s+(\S+)", out, re.M).group(1))  # type: ignore[union-attr]
    p99 = _ms(re.search(r"^\s+99%\s+(\S+)", out, re.M).group(1))  # type: ignore[union-attr]
    errors = 0
    for pattern in (r"Non-2xx or 3xx responses:\s+(\d+)", r"Socket errors:.*?(\d+)"):
        found = re.search(pattern, out)
        if found:
            errors += int(found.group(1))
    timeouts = re.search(r"timeout (\d+)", out)
    if timeouts:
        errors += int(timeouts.group(1))
    return Load(rps, p50, p99, errors)


# No certificate is issued without a laboratory (app.laboratory): the benchmark's server
# has one from the environment's defaults.
BENCH_LABORATORY = {
    "CAMCAL_LAB_NAME": "Benchmark calibration laboratory",
    "CAMCAL_LAB_ADDRESS": "1 Bench Street, Benchville",
    "CAMCAL_PUBLIC_BASE_URL": "https://calibration.bench.example",
}


@dataclass
class Server:
    url: str
    database_url: str
    process: ServerProcess


@contextmanager
def server(
    database_url: str, *, workers: int = 2, env: dict[str, str] | None = None
) -> Iterator[Server]:
    """camcal with the bench baseline routes, under uvicorn as deployed (two workers)."""
    log = Path(tempfile.mkstemp(prefix="camcal-bench-", suffix=".log")[1])
    running = ServerProcess(
        {"CAMCAL_DATABASE_URL": database_url, **BENCH_LABORATORY, **(env or {})},
        log,
        app="bench.bench_app:create_bench_app",
        workers=workers,
    )
    with running:
        yield Server(running.url, database_url, running)


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{os.cpu_count()} cores ({cpu}), Python {platform.python_version()}, "
        f"{platform.system()} {platform.release()}"
    )


def today() -> str:
    return dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
