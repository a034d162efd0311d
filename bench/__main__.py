"""`make bench`: every benchmark, as ratios against baselines measured in the same run;
the figures go to the terminal and to bench/RESULTS.md with the date and the machine.

    python -m bench [--only NAME ...] [--quick]

``BENCH_SCALE`` (an environment variable, e.g. ``BENCH_SCALE=0.05 make bench``) scales the
sizes of the benchmarks that have a size goal (the flight import, the scale of the records:
10⁶ sessions and 10⁷ exposures in `lists`), for a quick check; the default, 1, is the goals'
own sizes. ``BENCH_LISTS_SCALE`` scales `lists` alone. Both are written into RESULTS.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from app.migrate import upgrade
from bench import (
    certificate_benchmark,
    felt_latency,
    horizon_benchmark,
    http_benchmarks,
    import_benchmark,
    scale_benchmark,
    scale_seed,
)
from bench.harness import Row, machine, server, today
from bench.postgres import postgres_database

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"


def _sqlite_url(directory: Path, name: str) -> str:
    return f"sqlite:///{directory / name}"


def bench_fiducial(directory: Path, quick: bool) -> list[Row]:
    url = _sqlite_url(directory, "fiducial.db")
    upgrade(url)
    seeded = http_benchmarks.seed(url)
    with server(url) as running:
        rows = http_benchmarks.fiducial_endpoint(running, seeded, rounds=1 if quick else 2)
        return rows + http_benchmarks.live_preview(running, seeded)


def bench_submit(directory: Path, quick: bool) -> list[Row]:
    rows = []
    url = _sqlite_url(directory, "submit.db")
    upgrade(url)
    seeded = http_benchmarks.seed(url)
    with server(url) as running:
        rows += http_benchmarks.persisted_submit(running, seeded, "SQLite")
    with postgres_database("submit") as pg_url:
        upgrade(pg_url)
        seeded = http_benchmarks.seed(pg_url)
        with server(pg_url) as running:
            rows += http_benchmarks.persisted_submit(running, seeded, "PostgreSQL")
    return rows


def bench_lists(directory: Path, quick: bool) -> list[Row]:
    """Scale of the records: 10⁶ sessions and 10⁷ stored exposures at BENCH_SCALE=1
    (10⁴ and 10⁵ with --quick), on SQLite and PostgreSQL; each database is deleted after.
    ``BENCH_LISTS_SCALE`` sets this benchmark's scale alone: at full size the two databases
    take 13 and 17 GB and most of an hour to fill on two cores."""
    scale = float(os.environ.get("BENCH_LISTS_SCALE", _scale(quick))) * (0.1 if quick else 1)
    sessions = max(1000, round(1_000_000 * scale))
    exposures = max(10_000, round(10_000_000 * scale))
    rows = []
    sqlite_url = _sqlite_url(directory, "lists.db")
    with postgres_database("lists") as pg_url:
        for url, label in ((sqlite_url, "SQLite"), (pg_url, "PostgreSQL")):
            upgrade(url)
            seeded = http_benchmarks.seed(url)
            filled = scale_seed.fill(url, seeded, sessions, exposures)
            with server(url) as running:
                rows += scale_benchmark.scale_lists(running, seeded, filled, label, quick)
            if url == sqlite_url:
                for leftover in directory.glob("lists.db*"):
                    leftover.unlink()
    return rows


def bench_certificates(directory: Path, quick: bool) -> list[Row]:
    url = _sqlite_url(directory, "certificates.db")
    upgrade(url)
    seeded = http_benchmarks.seed(url)
    key_dir = certificate_benchmark.signing_key(url, directory / "keys")
    with server(url, env={"CAMCAL_KEY_DIR": str(key_dir)}) as running:
        number, reviewer = certificate_benchmark.issue_one(running, seeded)
        rows = certificate_benchmark.download(running, number, reviewer)
    return certificate_benchmark.render_time(url, number) + rows


def bench_horizon(directory: Path, quick: bool) -> list[Row]:
    return horizon_benchmark.horizon_batch(100_000 if quick else 1_000_000)


def _scale(quick: bool) -> float:
    return float(os.environ.get("BENCH_SCALE", "0.1" if quick else "1"))


def bench_import(directory: Path, quick: bool) -> list[Row]:
    """The flight import goal (#18), and re-reduction, on SQLite and PostgreSQL."""
    n = max(1000, round(1_000_000 * _scale(quick)))
    rows = []
    url = _sqlite_url(directory, "import.db")
    upgrade(url)
    seeded = http_benchmarks.seed(url)
    with server(url) as running:
        rows += import_benchmark.import_flight(running, seeded, n, "SQLite")
    with postgres_database("import") as pg_url:
        upgrade(pg_url)
        seeded = http_benchmarks.seed(pg_url)
        with server(pg_url) as running:
            rows += import_benchmark.import_flight(running, seeded, n, "PostgreSQL")
    return rows


def bench_felt(directory: Path, quick: bool) -> list[Row]:
    """Felt latency (#18): the wizard while a flight imports and a certificate is
    issued, on SQLite and PostgreSQL."""
    n = max(1000, round(200_000 * _scale(quick)))
    rows = []
    with postgres_database("felt") as pg_url:
        for url, label in ((_sqlite_url(directory, "felt.db"), "SQLite"), (pg_url, "PostgreSQL")):
            upgrade(url)
            seeded = http_benchmarks.seed(url)
            key_dir = certificate_benchmark.signing_key(url, directory / f"keys-{label}")
            with server(url, env={"CAMCAL_KEY_DIR": str(key_dir)}) as running:
                produced = felt_latency.felt_latency(running, seeded, n, seconds=20.0)
            rows += [dataclasses.replace(r, benchmark=f"{label}: {r.benchmark}") for r in produced]
    return rows


BENCHMARKS: dict[str, Callable[[Path, bool], list[Row]]] = {
    "fiducial": bench_fiducial,
    "submit": bench_submit,
    "lists": bench_lists,
    "certificates": bench_certificates,
    "horizon": bench_horizon,
    "import": bench_import,
    "felt": bench_felt,
}


SCALES = ("BENCH_SCALE", "BENCH_LISTS_SCALE")


def load_average() -> float:
    """The one-minute load average: how busy the machine was, beside every figure (tails
    and absolute times mean little on a shared machine)."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def render(rows: list[Row], quick: bool, loads: dict[str, tuple[float, float]]) -> str:
    lines = [
        "# Benchmark results",
        "",
        f"Measured {today()} on {machine()}, by `make bench`"
        + (" (--quick: smaller sizes, not the targets' own)." if quick else "."),
        "Each figure is compared with a baseline measured in the same run on the same "
        "server; the ratio is measured ÷ baseline.",
        "",
        "| benchmark | measured | baseline | ratio | target | met |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row.benchmark} | {row.measured} | {row.baseline} | {row.ratio:.2f} | "
            f"{row.target} | {'yes' if row.met else 'NO'} |"
        )
    scales = [f"{name}={os.environ[name]}" for name in SCALES if name in os.environ]
    lines += ["", "Sizes: " + (", ".join(scales) if scales else "the goals' own") + "."]
    if loads:
        spans = ", ".join(f"{name} {a:.1f} → {b:.1f}" for name, (a, b) in loads.items())
        lines += ["", f"Load average (one minute) before → after each benchmark: {spans}."]
    return "\n".join([*lines, "", HOW_TO_READ]) + "\n"


HOW_TO_READ = """## How to read these figures

- The HTTP baselines are `GET /bench/bare` (and `POST`): a plain `def` FastAPI endpoint
  returning a typed model, added to the real app after camcal's own routes and served by
  the same uvicorn with the same settings (two workers, `CAMCAL_WORKER_THREADS`). It pays
  the app's middleware and route matching like every camcal route.
- Server, database and load generator (wrk) share the machine's two cores; each wrk run
  is preceded by a two-second warm-up whose figures are dropped. Tails (p99) move with
  whatever else the machine is doing: compare ratios within one run.
- The persisted submit counts every request of the loop create, add a set, submit; a
  submission is three requests.
- The PDF baseline is a one-page plain document rendered by the same WeasyPrint."""


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m bench")
    parser.add_argument("--only", nargs="*", choices=sorted(BENCHMARKS))
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    args = parser.parse_args()
    rows: list[Row] = []
    loads: dict[str, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory(prefix="camcal-bench-") as tmp:
        for name in args.only or BENCHMARKS:
            print(f"== {name}", flush=True)
            before = load_average()
            produced = BENCHMARKS[name](Path(tmp), args.quick)
            loads[name] = (before, load_average())
            for row in produced:
                print(
                    f"  {row.benchmark}: {row.measured} vs {row.baseline} "
                    f"-> {row.ratio:.2f} (target {row.target}) {'ok' if row.met else 'NOT MET'}",
                    flush=True,
                )
            rows += produced
    text = render(rows, args.quick, loads)
    if not args.only:
        RESULTS.write_text(text)
        print(f"\nwritten to {RESULTS}")
    else:
        print("\n" + text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
