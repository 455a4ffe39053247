"""headopt.study."""
