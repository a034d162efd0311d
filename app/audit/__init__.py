"""The append-only audit trail: who did what, when, with the values before and after."""
