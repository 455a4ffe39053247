"""headopt.opt."""
