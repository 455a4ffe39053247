"""headopt.uq."""
