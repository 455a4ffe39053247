"""headopt.calibration."""
