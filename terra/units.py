"""The unit registry shared by every edge of terra (data files, CLI, notebooks)."""

import pint

# Parsing pint's definitions costs ~0.6 s per process (every report kernel pays it);
# the on-disk cache brings that to ~0.02 s.
try:
    ureg = pint.UnitRegistry(cache_folder=":auto:")
except Exception:  # no usable cache folder (no HOME, read-only): parse every time
    ureg = pint.UnitRegistry()
Q_ = ureg.Quantity
