"""The HTML side of calibration sessions (CONVENTIONS.md, Domain shape): routes, form
parsing, what a page shows and the drawings."""
