"""The writes of a calibration session, one module per use case (CONVENTIONS.md, Domain
shape). Services flush; the request commits.

Creating a session, adding a set and submitting are what a lab does all day, so they
write with the prebuilt Core statements of ``app.sessions.statements`` instead of the unit
of work and read only the columns they use, in as few statements as the row lock allows:
that costs well under half the CPU time of loading and flushing ORM records. What they
return is built from what they wrote and is not attached to ``db``.
"""
