"""The one exception type for bad input: it names the parameter and what is allowed."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping

import numpy as np

_REFERENCE = re.compile(r"\{([A-Za-z_]\w*)\}")
"""A parameter named inside a ParameterError's text: ``{slider_dof}``."""


class ParameterError(ValueError):
    """A parameter outside its allowed range.

    The message names the parameter as the Python API spells it (``scan``, ``max_memory``);
    the command line shows the same message with each name spelt as its flag (``--scan``,
    ``--max-memory``) through :meth:`message`.

    Parameters
    ----------
    name : str
        The parameter, as the Python caller spells it (``alpha``, ``scan``, ``out``...), or
        a text naming it (``track grid step ({dx})``, ``d0.npy``).
    allowed : str
        What is allowed, in words (``"> 2"``, ``"in (0, 1]"``); another parameter it names
        is written ``{name}`` (``"pruned with {slider_dof} tilt"``).
    value : object, optional
        The offending value.
    """

    def __init__(self, name: str, allowed: str, value: object = None) -> None:
        self.name = name
        self.allowed = allowed
        self.value = value
        super().__init__(self.message())

    def message(self, spelling: Mapping[str, str] | None = None) -> str:
        """``invalid NAME=VALUE: must be ALLOWED``, each parameter spelt as ``spelling``
        maps its Python name (default: the Python names themselves)."""
        value = self.value.item() if isinstance(self.value, np.generic) else self.value
        shown = "" if value is None else f"={_shorten(repr(value))}"  # np.float64(2.5): 2.5
        return (
            f"invalid {_spell(self.name, spelling or {})}{shown}: must be "
            f"{_spell(self.allowed, spelling or {}, whole=False)}"
        )

    def __reduce__(self):  # pickled whole (Dask returns a worker's exceptions)
        return ParameterError, (self.name, self.allowed, self.value)


def _spell(text: str, spelling: Mapping[str, str], whole: bool = True) -> str:
    """``text`` with each ``{name}`` in it, and (``whole``) the whole text if it is a name,
    spelt as ``spelling`` maps it (names it does not map stay as they are)."""
    if whole and text.isidentifier():
        return spelling.get(text, text)
    return _REFERENCE.sub(lambda m: spelling.get(m[1], m[1]), text)


SHOWN_CHARS = 120
"""The longest value a message shows whole; a longer one is cut, with its length."""


def _shorten(text: str) -> str:
    if len(text) <= SHOWN_CHARS:
        return text
    return f"{text[: SHOWN_CHARS - 40]}... ({len(text)} characters)"


def real(
    value: object, name: str, allowed: str, ok: Callable[[float], bool] = lambda v: True
) -> float:
    """``value`` as a float if it is a finite real number (not a bool, not text) for which
    ``ok(value)`` holds; else a ParameterError naming ``name``, its value and ``allowed``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise ParameterError(name, allowed, value)
    try:
        number = float(value)
    except OverflowError:  # an int past the float range
        raise ParameterError(name, allowed, value) from None
    if not (np.isfinite(number) and ok(number)):
        raise ParameterError(name, allowed, value)
    return number
