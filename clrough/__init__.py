"""clrough: sliding normal motion of a rough slider on a rough track, on any OpenCL device."""

from importlib.metadata import version as _version

__version__ = _version("clrough")
