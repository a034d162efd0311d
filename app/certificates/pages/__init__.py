"""The HTML side of certificates (CONVENTIONS.md, Domain shape): the reviewer's pages, the
certificate pages and the public verification page."""
