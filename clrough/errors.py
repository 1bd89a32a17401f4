"""The one exception type for bad input: it names the parameter and what is allowed."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


class ParameterError(ValueError):
    """A parameter outside its allowed range.

    Parameters
    ----------
    name : str
        The parameter, as the user spells it (``alpha``, ``--device``...).
    allowed : str
        What is allowed, in words (``"> 2"``, ``"in (0, 1]"``).
    value : object, optional
        The offending value.
    """

    def __init__(self, name: str, allowed: str, value: object = None) -> None:
        self.name = name
        self.allowed = allowed
        self.value = value
        if isinstance(value, np.generic):  # np.float64(2.5) is shown as 2.5
            value = value.item()
        shown = "" if value is None else f"={_shorten(repr(value))}"
        super().__init__(f"invalid {name}{shown}: must be {allowed}")

    def __reduce__(self):  # pickled whole (Dask returns a worker's exceptions)
        return ParameterError, (self.name, self.allowed, self.value)


SHOWN_CHARS = 120
"""The longest value a message shows whole; a longer one is cut, with its length."""


def _shorten(text: str) -> str:
    if len(text) <= SHOWN_CHARS:
        return text
    return f"{text[:SHOWN_CHARS - 40]}... ({len(text)} characters)"


def real(value: object, name: str, allowed: str,
         ok: Callable[[float], bool] = lambda v: True) -> float:
    """``value`` as a float if it is a finite real number (not a bool, not text) for which
    ``ok(value)`` holds; else a ParameterError naming ``name``, its value and ``allowed``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                      np.floating)):
        raise ParameterError(name, allowed, value)
    try:
        number = float(value)
    except OverflowError:  # an int past the float range
        raise ParameterError(name, allowed, value) from None
    if not (np.isfinite(number) and ok(number)):
        raise ParameterError(name, allowed, value)
    return number
