"""hospital-fleet: the command line that ties the fleet core, simulator and console together."""

from hospital_fleet._version import __version__

__all__ = ["__version__"]
