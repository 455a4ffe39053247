"""headopt.report."""
