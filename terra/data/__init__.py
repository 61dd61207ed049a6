"""Bundled data: the paper's Tables 1 and 2, the estimates, the declared ranges and a
measured-data template (CSV)."""
