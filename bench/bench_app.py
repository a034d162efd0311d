"""The real app plus the baseline the speed targets are stated against: a bare FastAPI
endpoint returning a typed model, served by the same server with the same settings."""

from __future__ import annotations

from fastapi import FastAPI
from pydantic import BaseModel

from app.main import create_app


class Bare(BaseModel):
    status: str
    value: float


def create_bench_app() -> FastAPI:
    app = create_app()

    @app.get("/bench/bare", include_in_schema=False)
    def bare() -> Bare:
        return Bare(status="ok", value=1.0)

    @app.post("/bench/bare", include_in_schema=False)
    def bare_post(body: Bare) -> Bare:
        return body

    return app
