"""The writes of the horizon domain, one module per use case (CONVENTIONS.md, Domain
shape). Services flush; the request commits. Importers name the module; nothing is
re-exported.
"""
