"""clrough: sliding normal motion of a rough slider on a rough track, on any OpenCL device.

``import clrough as cr`` gives the public API below; each name is imported when first used
(PEP 562), so that importing clrough loads no OpenCL::

    model = cr.Model.from_dimensionless(alpha=3.2, b=0.46, L_tilde=44)
    run = cr.simulate(model, draws=15, seed=0)        # a Run: run.case, run.summary
    result = cr.analyze_case(run.case)                # its statistics against the theories
    cr.evt.predictions(N=run.case.N)                  # the theories alone (no OpenCL)

- :class:`Model` (the paper's PSD), :class:`WhiteNoise`: what the surfaces are drawn from;
- :func:`simulate`, :class:`Simulation`, :class:`Run`: draws of a model on a device;
- :class:`Case` (``Case.read(folder)``), :func:`load_cases`, :func:`store_case`: runs and
  campaign stores read back;
- :func:`analyze_case`: a case's statistics, spectra and theories;
- :func:`scan_measured`: the sliding separation of measured surfaces;
- :mod:`evt`: the extreme-value theory;
- :class:`ParameterError`: every refusal of bad input, naming the parameter.
"""

from __future__ import annotations

import importlib
import sys
import types
from importlib.metadata import version as _version
from typing import TYPE_CHECKING

__version__ = _version("clrough")

_HOMES = {
    "Model": "model",
    "WhiteNoise": "model",
    "simulate": "simulate",
    "Simulation": "simulate",
    "Run": "simulate",
    "Case": "case",
    "load_cases": "results",
    "store_case": "results",
    "analyze_case": "results",
    "scan_measured": "measured",
    "ParameterError": "errors",
}
"""Each public name (but the modules) and the module of clrough it comes from."""
_MODULES = ("evt",)

__all__ = [
    "Case",
    "Model",
    "ParameterError",
    "Run",
    "Simulation",
    "WhiteNoise",
    "__version__",
    "analyze_case",
    "evt",
    "load_cases",
    "scan_measured",
    "simulate",
    "store_case",
]

if TYPE_CHECKING:  # what the lazy names are, for type checkers and editors
    from . import evt
    from .case import Case
    from .errors import ParameterError
    from .measured import scan_measured
    from .model import Model, WhiteNoise
    from .results import analyze_case, load_cases, store_case
    from .simulate import Run, Simulation, simulate


def __getattr__(name: str) -> object:
    """The public name ``name``, imported from its module on first use (then cached)."""
    if name in _MODULES:
        value: object = importlib.import_module(f".{name}", __name__)
    elif name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """clrough itself: importing its submodule ``clrough.simulate`` leaves ``clrough.simulate``
    the function (the import system would bind the submodule there; ``from clrough.simulate
    import X`` and ``sys.modules`` still give the module)."""

    def __setattr__(self, name: str, value: object) -> None:
        if not (name in _HOMES and isinstance(value, types.ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
