"""ddarm: a MuJoCo laboratory for the force control of the CMU DD Arm II (Volpe, 1990)."""

__version__ = "0.1.0"

__all__ = ["__version__"]
