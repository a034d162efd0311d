"""Idempotency-Key for POST requests: a retry with the same key and body replays the
first response; the same key with another body is refused."""
