"""Validation against measured data and calibration of the constants the paper omits."""
