"""OpenCL C sources of clrough, installed as package data and built by name by ``clrough.device``."""
