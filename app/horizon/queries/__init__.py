"""The reads of the horizon domain: whatever only selects (CONVENTIONS.md, Domain
shape). Importers name the module; nothing is re-exported.
"""
