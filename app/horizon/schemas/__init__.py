"""The horizon domain's shapes on the way in and out, one module per kind of record
(CONVENTIONS.md, Domain shape). Importers name the module; nothing is re-exported.
"""
