"""The one source of truth for the program's version."""

__version__ = "0.1.0"
