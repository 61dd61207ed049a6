"""Computing only: validation against measured data, Fujimoto against the cone-index models,
and calibration of the constants the paper omits."""
