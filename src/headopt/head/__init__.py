"""headopt.head."""
