"""The REST routes of the horizon records (CONVENTIONS.md, Domain shape): one module per
set of routes. Importers name the module; nothing is re-exported.
"""
