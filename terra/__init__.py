"""terra: pneumatic tires on yielding cohesive soil, after Fujimoto (1977)."""

__version__ = "0.1.0"

from .model import STATES, Problem, Result, Soil, Tire, check_inputs, predict  # noqa: E402

__all__ = ["STATES", "Problem", "Result", "Soil", "Tire", "check_inputs", "predict",
           "__version__"]
