"""The horizon domain's HTML side: browser routes, forms, what a page shows and its
drawings (CONVENTIONS.md, Domain shape). Importers name the module; nothing is
re-exported.
"""
