"""The version of fracpin, in one place (the package and the result files read it)."""

__version__ = "0.1.0"

__all__ = ["__version__"]
