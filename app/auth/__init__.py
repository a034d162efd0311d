"""Users, roles, API tokens, browser sessions and sign-in."""
