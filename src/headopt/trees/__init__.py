"""headopt.trees."""
