"""Horizon cameras, their mounts, flights and their results (issue #6).

models (tables) · schemas (API shapes) · service (horizon cameras) · mounts (mount
calibration) · flight_csv / mount_csv (reading files, problems by line and column) ·
jobs (import rows: lease, progress, staleness) · importer (the import's thread) · store +
bulk (one transaction, bulk inserts) · flights / export (reading back, CSV) · plots (SVG)
· forms / pages (browser) · api / reductions_api (REST).
"""
