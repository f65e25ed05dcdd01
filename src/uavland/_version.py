"""The single source of uavland's version."""

__version__ = "0.1.0"
