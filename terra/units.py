"""The unit registry shared by every edge of terra (data files, CLI, notebooks)."""

import pint

ureg = pint.UnitRegistry()
Q_ = ureg.Quantity
