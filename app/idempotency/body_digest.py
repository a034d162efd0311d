"""The digest that tells a retry (same body) from a different request under the same
Idempotency-Key, whatever the body's encoding.

A JSON or empty body is hashed as its bytes. A form or multipart body has by then been
parsed by FastAPI, which leaves the raw stream consumed, so it is hashed as its parsed
fields, files by their content: two encodings of the same form (another multipart
boundary) are the same request.
"""

from __future__ import annotations

import hashlib

from starlette.datastructures import UploadFile
from starlette.requests import Request

FORM_TYPES = ("application/x-www-form-urlencoded", "multipart/form-data")
CHUNK_BYTES = 1024 * 1024


async def body_sha256(request: Request) -> str:
    if not request.headers.get("content-type", "").startswith(FORM_TYPES):
        return hashlib.sha256(await request.body()).hexdigest()
    digest = hashlib.sha256(b"form\0")
    form = await request.form()  # parsed once per request, FastAPI's copy if it parsed it
    for name, value in form.multi_items():
        digest.update(name.encode() + b"\0")
        if isinstance(value, UploadFile):
            digest.update(b"file\0" + (value.filename or "").encode() + b"\0")
            while chunk := await value.read(CHUNK_BYTES):
                digest.update(hashlib.sha256(chunk).digest())
            await value.seek(0)  # the route reads it next
        else:
            digest.update(b"text\0" + value.encode() + b"\0")
    return digest.hexdigest()
