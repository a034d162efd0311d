"""Calibration sessions: their reading sets (append-only), submission and stored results."""
