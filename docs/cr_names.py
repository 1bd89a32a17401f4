"""The curated names of ``import clrough as cr``, by their full module paths, for the pages'
code (the quick start, the tutorial, README) until ``clrough/__init__.py`` exports them.

:func:`install` sets each name on the ``clrough`` package where the package does not yet have
an ``__all__``; once it does, it changes nothing, and the pages run against the real API.
Delete this module when ``clrough.__all__`` lands (issue 25, part 1).
"""

from __future__ import annotations

import importlib

import clrough

NAMES = {"Model": "clrough.model:Model", "WhiteNoise": "clrough.model:WhiteNoise",
         "simulate": "clrough.simulate:simulate", "Simulation": "clrough.simulate:Simulation",
         "Case": "clrough.case:Case", "load_cases": "clrough.results:load_cases",
         "store_case": "clrough.results:store_case",
         "analyze_case": "clrough.results:analyze_case",
         "scan_measured": "clrough.measured:scan_measured", "evt": "clrough.evt:",
         "ParameterError": "clrough.errors:ParameterError"}
"""``cr.<name>`` -> ``module:attribute`` (an empty attribute: the module itself)."""


def install() -> list[str]:
    """Set the names on ``clrough`` if it has no ``__all__``; returns the names set."""
    if hasattr(clrough, "__all__"):
        return []
    for name, path in NAMES.items():
        module, _, attribute = path.partition(":")
        value = importlib.import_module(module)
        setattr(clrough, name, getattr(value, attribute) if attribute else value)
    return list(NAMES)
