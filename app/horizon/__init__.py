"""Horizon cameras, their mounts, flights and their results (issue #6).

The Domain shape's sub-packages (CONVENTIONS.md has the tree, a line a module):
``models/`` and ``schemas/`` (cameras, flights, imports, reviews), ``api/`` (REST),
``service/`` (writes, the import and its staging), ``queries/`` (reads), ``pages/``
(HTML and drawings); beside them the pure parts: the flight and mount files
(``flight_csv``, ``flight_dialect``, ``mount_csv``), ``chunks``, ``uploads`` and
``flight_series``.
"""
