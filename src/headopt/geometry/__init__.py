"""headopt.geometry."""
