"""The reads of certificates and reviews (CONVENTIONS.md, Domain shape): nothing here
writes."""
