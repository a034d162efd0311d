"""The horizon domain's tables, one module per kind of record (CONVENTIONS.md, Domain
shape). Importers name the module; nothing is re-exported.
"""
