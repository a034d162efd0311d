"""The reads of a calibration session (CONVENTIONS.md, Domain shape): nothing here writes."""
