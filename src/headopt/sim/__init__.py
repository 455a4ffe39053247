"""headopt.sim."""
