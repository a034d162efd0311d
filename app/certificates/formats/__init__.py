"""The forms a certificate is issued in — PDF/A-3b, CSV and the DCC XML — rendered from its
content, and the three made together, signed, for an issue. Nothing here reads or writes
the database."""
